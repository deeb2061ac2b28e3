//! The line plots: their axes (ranges, ticks, margins), the curves, and the legend in
//! the corner that hides the fewest points.

use super::{
    axis_range, de, frame_top_right, text, tick_labels, ticks, widest, Chart, Draw, Series, DESC,
    TICKS, TITLE,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;

/// The size (px) of a plot.
const SIZE: (u32, u32) = (860, 540);

/// The axes of a plot: their ranges and the powers of ten their ticks are given in, the
/// ticks asked and drawn with their decimals, and the room their labels need.
struct Axes {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    ex: i32,
    ey: i32,
    /// 10^ex and 10^ey.
    sx: f64,
    sy: f64,
    nx: usize,
    ny: usize,
    xt: Vec<f64>,
    xd: usize,
    yt: Vec<f64>,
    yd: usize,
    /// The widest y tick label (px).
    y_w: u32,
    /// The width (px) of the last x tick label.
    x_last: f64,
}

/// The series' points whose coordinates are both finite.
fn finite_points<'a>(series: &'a [Series]) -> impl Iterator<Item = &'a (f64, f64)> + 'a {
    series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
}

/// The axes of a plot of `series`: the points' ranges padded, 8 ticks asked each way.
fn axes(series: &[Series]) -> Axes {
    // markers at the ends of the x range would be cut in half: pad it where there are any
    let x_pad = if series.iter().any(|s| s.markers) {
        0.03
    } else {
        0.0
    };
    let (x0, x1) = axis_range(finite_points(series).map(|p| p.0), x_pad);
    let (y0, y1) = axis_range(finite_points(series).map(|p| p.1), 0.05);
    let (ex, ey) = (text::exponent(x0, x1), text::exponent(y0, y1));
    let (sx, sy) = (10f64.powi(ex), 10f64.powi(ey));
    let (nx, ny) = (8usize, 8usize);
    let (xt, xd) = ticks(x0, x1, nx, ex);
    let (yt, yd) = ticks(y0, y1, ny, ey);
    let y_w = widest(yt.iter().map(|&v| text::tick(v / sy, yd)), TICKS).ceil() as u32;
    // the last x tick label may reach past the plot's right edge by half its width
    let x_last = xt
        .last()
        .map(|&v| text::width(&text::tick(v / sx, xd), TICKS))
        .unwrap_or(0.0);
    Axes {
        x0,
        x1,
        y0,
        y1,
        ex,
        ey,
        sx,
        sy,
        nx,
        ny,
        xt,
        xd,
        yt,
        yd,
        y_w,
        x_last,
    }
}

/// Draws the line plot of `series` with its axes named `x_label` and `y_label` and
/// `title` over it (none when empty): the buffer and its size.
pub(super) fn draw_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Draw<(Vec<u8>, u32, u32)> {
    let (w, h) = SIZE;
    let ax = axes(series);
    let top = if title.is_empty() {
        16
    } else {
        (14.0 + TITLE + 14.0) as u32
    };
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut labels = Vec::new();
    text::register_with_plotters();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .margin_top(top)
            .margin_right((ax.x_last / 2.0).ceil() as u32 + 14)
            .margin_left(10)
            .margin_bottom(10)
            .x_label_area_size((8.0 + TICKS + 10.0 + DESC) as u32)
            .y_label_area_size(DESC as u32 + 10 + ax.y_w + 10)
            .build_cartesian_2d(ax.x0..ax.x1, ax.y0..ax.y1)
            .map_err(de)?;
        draw_axes(&mut chart, &ax, &mut labels)?;
        let (pr_x, pr_y) = chart.plotting_area().get_pixel_range();
        axis_names(&ax, (x_label, y_label), (&pr_x, &pr_y), h, &mut labels);
        draw_curves(&mut chart, series)?;
        frame_top_right(&mut chart, (ax.x0, ax.y0, ax.x1, ax.y1))?;
        if !series.is_empty() {
            draw_legend(&root, series, &ax, (&pr_x, &pr_y), &mut labels)?;
        }
        root.present().map_err(de)?;
    }
    if !title.is_empty() {
        labels.push(text::Label::new(
            title,
            TITLE,
            w as f64 / 2.0,
            14.0,
            0.5,
            text::VAlign::Top,
        ));
    }
    for l in &labels {
        text::draw(&mut buf, w, h, l);
    }
    Ok((buf, w, h))
}

/// The plot's grid and axes with their tick marks, and (in `labels`) the tick labels.
fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    ax: &Axes,
    labels: &mut Vec<text::Label>,
) -> Draw<()> {
    let none = |_: &f64| String::new();
    chart
        .configure_mesh()
        .x_labels(ax.nx)
        .y_labels(ax.ny)
        .x_label_formatter(&none)
        .y_label_formatter(&none)
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(246, 246, 246))
        .max_light_lines(4)
        .axis_style(BLACK)
        .set_all_tick_mark_size(5)
        .draw()
        .map_err(de)?;
    tick_labels(
        labels,
        (&ax.xt, &ax.yt),
        (ax.sx, ax.sy),
        (ax.xd, ax.yd),
        |x, y| chart.backend_coord(&(x, y)),
        (ax.x0, ax.y0),
    );
    Ok(())
}

/// The axes' names (in `labels`), with their powers of ten: the x axis's at the foot of
/// the picture (`h` px tall) under the plotting area's pixel range `pr_x`, the y axis's
/// upright at its left beside `pr_y`.
fn axis_names(
    ax: &Axes,
    (x_label, y_label): (&str, &str),
    (pr_x, pr_y): (&Range<i32>, &Range<i32>),
    h: u32,
    labels: &mut Vec<text::Label>,
) {
    labels.push(text::Label::new(
        text::scaled_label(x_label, ax.ex),
        DESC,
        (pr_x.start + pr_x.end) as f64 / 2.0,
        (h - 10) as f64,
        0.5,
        text::VAlign::Bottom,
    ));
    labels.push(
        text::Label::new(
            text::scaled_label(y_label, ax.ey),
            DESC,
            10.0,
            (pr_y.start + pr_y.end) as f64 / 2.0,
            0.5,
            text::VAlign::Top,
        )
        .up(),
    );
}

/// The runs of consecutive finite points, the curve broken where a point is not finite.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for p in points {
        if p.0.is_finite() && p.1.is_finite() {
            runs.last_mut().expect("a run").push(*p);
        } else if !runs.last().expect("a run").is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.into_iter().filter(|r| !r.is_empty()).collect()
}

/// Each series' curve in its colour, broken where a point is not finite, its points
/// marked where it has markers.
fn draw_curves<DB: DrawingBackend>(chart: &mut Chart<DB>, series: &[Series]) -> Draw<()> {
    for s in series {
        let c = RGBColor(s.colour[0], s.colour[1], s.colour[2]);
        for run in finite_runs(&s.points) {
            if s.markers {
                chart
                    .draw_series(run.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(de)?;
            }
            chart
                .draw_series(LineSeries::new(run, c.stroke_width(2)))
                .map_err(de)?;
        }
    }
    Ok(())
}

/// The corner (right?, upper?) of the plot whose `fx` by `fy` share of the axes'
/// ranges hides the fewest points; the upper left on a tie, then the upper right, the
/// lower right and the lower left.
fn legend_corner(series: &[Series], ax: &Axes, fx: f64, fy: f64) -> (bool, bool) {
    let hidden = |right: bool, upper: bool| {
        finite_points(series)
            .filter(|p| {
                let u = (p.0 - ax.x0) / (ax.x1 - ax.x0);
                let v = (p.1 - ax.y0) / (ax.y1 - ax.y0);
                let in_x = if right { u > 1.0 - fx } else { u < fx };
                let in_y = if upper { v > 1.0 - fy } else { v < fy };
                in_x && in_y
            })
            .count()
    };
    [(false, true), (true, true), (true, false), (false, false)]
        .into_iter()
        .min_by_key(|&(r, u)| hidden(r, u))
        .unwrap_or((false, true))
}

/// The legend on `root`, in the corner of the plotting area (its pixel ranges `pr_x`,
/// `pr_y`) that hides the fewest points: a white box with each series' line (and
/// marker) and (in `labels`) its name.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Series],
    ax: &Axes,
    (pr_x, pr_y): (&Range<i32>, &Range<i32>),
    labels: &mut Vec<text::Label>,
) -> Draw<()> {
    let row = (TICKS + 6.0).round() as i32;
    let names = widest(series.iter().map(|s| s.label.to_string()), TICKS);
    let (bw, bh) = (names.ceil() as i32 + 56, row * series.len() as i32 + 12);
    let (pw, ph) = (pr_x.end - pr_x.start, pr_y.end - pr_y.start);
    let fx = (bw + 12) as f64 / pw.max(1) as f64;
    let fy = (bh + 12) as f64 / ph.max(1) as f64;
    let (right, upper) = legend_corner(series, ax, fx, fy);
    let bx = if right {
        pr_x.end - 12 - bw
    } else {
        pr_x.start + 12
    };
    let by = if upper {
        pr_y.start + 12
    } else {
        pr_y.end - 12 - bh
    };
    root.draw(&Rectangle::new(
        [(bx, by), (bx + bw, by + bh)],
        WHITE.mix(0.92).filled(),
    ))
    .map_err(de)?;
    root.draw(&Rectangle::new(
        [(bx, by), (bx + bw, by + bh)],
        RGBColor(160, 160, 160).stroke_width(1),
    ))
    .map_err(de)?;
    for (k, s) in series.iter().enumerate() {
        let c = RGBColor(s.colour[0], s.colour[1], s.colour[2]);
        let cy = by + 6 + row * k as i32 + row / 2;
        root.draw(&PathElement::new(
            vec![(bx + 10, cy), (bx + 38, cy)],
            c.stroke_width(2),
        ))
        .map_err(de)?;
        if s.markers {
            root.draw(&Circle::new((bx + 24, cy), 4, c.filled()))
                .map_err(de)?;
        }
        labels.push(text::Label::new(
            s.label,
            TICKS,
            (bx + 46) as f64,
            cy as f64 + 0.5,
            0.0,
            text::VAlign::Middle,
        ));
    }
    Ok(())
}
