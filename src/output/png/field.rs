//! The field pictures: their layout (ticks, margins, title), the field's pixels, the
//! porous media's outlines, the wells, the contour, the axes and the colour bar.

use super::raster::{self, Grid};
use super::{
    colour, de, frame_top_right, text, tick_labels, ticks, widest, Chart, Draw, Field, DESC,
    SUBTITLE, TICKS, TITLE,
};
use crate::scene::Scene;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The grey of the porous media's outlines and of the case's name under the title.
const GREY: [u8; 3] = [85, 85, 85];

/// How far the inflow zones' water is washed towards white: it is drawn, but reads as
/// the boundary's reservoir rather than the aquifer.
const FADE: f64 = 0.5;

/// The gap (px) between the field and its colour bar, and the bar's width.
const BAR_GAP: u32 = 24;
const BAR: u32 = 20;

/// Where the parts of a field picture go and what its text says.
struct Layout {
    /// The ticks asked of the x and y axes, the ticks drawn and their decimals.
    nx: usize,
    ny: usize,
    xt: Vec<f64>,
    xd: usize,
    yt: Vec<f64>,
    yd: usize,
    /// The colour bar's ticks, their decimals and the power of ten they are given in.
    bt: Vec<f64>,
    bd: usize,
    eb: i32,
    /// The margins (px) around the field's plotting area.
    top: u32,
    bottom: u32,
    left: u32,
    right: u32,
    /// The width (px) added on the right to hold a title wider than the picture.
    extra: u32,
    /// The field's plotting area's width (px) and the picture's size.
    pw: u32,
    w: u32,
    h: u32,
    /// The quantity and the time, the case's name, and the colour bar's description.
    title: String,
    subtitle: String,
    bar_desc: String,
}

/// The label of the colour bar's tick `v`: in units of 10^eb, with `bd` decimals.
fn bar_label(v: f64, eb: i32, bd: usize) -> String {
    text::tick(v / 10f64.powi(eb), bd)
}

/// The layout of the field picture of `grid` with the colour range [lo, hi]: the title
/// lines, the field with its axes, the colour bar and its labels.
fn layout(scene: &Scene, field: &Field, grid: &Grid, lo: f64, hi: f64) -> Layout {
    let (pw, ph) = (grid.w as u32, grid.h as u32);
    let nx = (pw / 90).clamp(2, 10) as usize;
    let ny = (ph / 50).clamp(2, 10) as usize;
    let (xt, xd) = ticks(grid.x0, grid.x1, nx, 0);
    let (yt, yd) = ticks(grid.y0, grid.y1, ny, 0);
    let eb = text::exponent(lo, hi);
    let (bt, bd) = ticks(lo, hi, (ph / 45).clamp(2, 8) as usize, eb);
    let y_w = widest(yt.iter().map(|&v| text::tick(v, yd)), TICKS).ceil() as u32;
    let bar_w = widest(bt.iter().map(|&v| bar_label(v, eb, bd)), TICKS).ceil() as u32;
    let unit = if field.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", field.unit)
    };
    let bar_desc = text::scaled_label(&format!("{}{unit}", field.name), eb);
    let title = format!("{} at t = {}", field.name, text::time(scene.state.time));
    let top = (10.0 + TITLE + 2.0 + SUBTITLE + 12.0) as u32;
    let bottom = (8.0 + TICKS + 8.0 + DESC + 8.0) as u32;
    let left = 10 + DESC as u32 + 8 + y_w + 10;
    let mut right = BAR_GAP + BAR + 8 + bar_w + 10 + DESC as u32 + 10;
    // a narrow picture (a tall domain) is widened on the right to hold its title; the
    // case's name under it is cut to the width
    let title_w = text::width(&title, TITLE).ceil() as u32 + 12;
    let extra = (left + title_w).saturating_sub(left + pw + right);
    right += extra;
    let (w, h) = (left + pw + right, top + ph + bottom);
    let subtitle = text::fit(&scene.name, SUBTITLE, (w - left - 10) as f64);
    Layout {
        nx,
        ny,
        xt,
        xd,
        yt,
        yd,
        bt,
        bd,
        eb,
        top,
        bottom,
        left,
        right,
        extra,
        pw,
        w,
        h,
        title,
        subtitle,
        bar_desc,
    }
}

/// Draws the field picture of `grid` with the colour range [lo, hi]: the buffer and its
/// size.
pub(super) fn draw_field(
    scene: &Scene,
    field: &Field,
    grid: &Grid,
    lo: f64,
    hi: f64,
) -> Draw<(Vec<u8>, u32, u32)> {
    let lay = layout(scene, field, grid, lo, hi);
    let (w, h) = (lay.w, lay.h);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut labels = Vec::new();
    text::register_with_plotters();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let (field_area, bar_area) = root.split_horizontally(lay.left + lay.pw);
        let mut chart = ChartBuilder::on(&field_area)
            .margin_top(lay.top)
            .x_label_area_size(lay.bottom)
            .y_label_area_size(lay.left)
            .build_cartesian_2d(grid.x0..grid.x1, grid.y0..grid.y1)
            .map_err(de)?;
        draw_pixels(&chart, grid, lo, hi)?;
        draw_media(&mut chart, scene)?;
        draw_wells(&mut chart, scene)?;
        if let Some(level) = field.contour {
            draw_contour(&mut chart, grid, level)?;
        }
        frame_top_right(&mut chart, (grid.x0, grid.y0, grid.x1, grid.y1))?;
        let mid_y = draw_axes(&mut chart, &lay, grid, &mut labels)?;
        draw_colour_bar(&bar_area, &lay, field, (lo, hi), mid_y, &mut labels)?;
        root.present().map_err(de)?;
    }
    title_labels(&lay, &mut labels);
    for l in &labels {
        text::draw(&mut buf, w, h, l);
    }
    Ok((buf, w, h))
}

/// The field, pixel by pixel: each finite value of `grid` in its colour on the range
/// [lo, hi], the inflow zones' water washed towards white; air left blank.
fn draw_pixels<DB: DrawingBackend>(chart: &Chart<DB>, grid: &Grid, lo: f64, hi: f64) -> Draw<()> {
    let area = chart.plotting_area().strip_coord_spec();
    let (aw, ah) = area.dim_in_pixel();
    for j in 0..(ah as usize).min(grid.h) {
        for i in 0..(aw as usize).min(grid.w) {
            let v = grid.at(i, j);
            if v.is_finite() {
                let mut c = colour((v - lo) / (hi - lo));
                let f = FADE * grid.faded[j * grid.w + i];
                for ch in c.iter_mut() {
                    *ch = (*ch as f64 * (1.0 - f) + 255.0 * f).round() as u8;
                }
                area.draw_pixel((i as i32, j as i32), &RGBColor(c[0], c[1], c[2]))
                    .map_err(de)?;
            }
        }
    }
    Ok(())
}

/// The closed outline of a medium's polygon: its corners, the first repeated at the end.
fn closed_outline(polygon: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = polygon.iter().map(|q| (q[0], q[1])).collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    pts
}

/// The porous media's outlines (grey), the wells' screens left to `draw_wells`.
fn draw_media<DB: DrawingBackend>(chart: &mut Chart<DB>, scene: &Scene) -> Draw<()> {
    let outline = RGBColor(GREY[0], GREY[1], GREY[2]).stroke_width(1);
    for m in scene.materials.media.iter().filter(|m| m.screen.is_none()) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed_outline(&m.polygon),
                outline,
            )))
            .map_err(de)?;
    }
    Ok(())
}

/// The wells: each well screen's outline (black), then each sink's point ringed, black
/// on white.
fn draw_wells<DB: DrawingBackend>(chart: &mut Chart<DB>, scene: &Scene) -> Draw<()> {
    for m in scene.materials.media.iter().filter(|m| m.screen.is_some()) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed_outline(&m.polygon),
                BLACK.stroke_width(1),
            )))
            .map_err(de)?;
    }
    chart
        .draw_series(scene.sink_specs.iter().flat_map(|sk| {
            let at = (sk.point[0], sk.point[1]);
            [
                Circle::new(at, 5, WHITE.stroke_width(3)),
                Circle::new(at, 5, BLACK.stroke_width(1)),
            ]
        }))
        .map_err(de)?;
    Ok(())
}

/// The contour of `grid` at `level` (black).
fn draw_contour<DB: DrawingBackend>(chart: &mut Chart<DB>, grid: &Grid, level: f64) -> Draw<()> {
    let segs = raster::contour(grid, level);
    chart
        .draw_series(segs.iter().map(|s| {
            PathElement::new(
                vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])],
                BLACK.stroke_width(2),
            )
        }))
        .map_err(de)?;
    Ok(())
}

/// The field's axes with their tick marks, and (in `labels`) their tick labels and
/// names; the height (px) of the field's middle, where the names beside it go.
fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    lay: &Layout,
    grid: &Grid,
    labels: &mut Vec<text::Label>,
) -> Draw<f64> {
    let none = |_: &f64| String::new();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(lay.nx)
        .y_labels(lay.ny)
        .x_label_formatter(&none)
        .y_label_formatter(&none)
        .axis_style(BLACK)
        .set_all_tick_mark_size(5)
        .draw()
        .map_err(de)?;
    tick_labels(
        labels,
        (&lay.xt, &lay.yt),
        (1.0, 1.0),
        (lay.xd, lay.yd),
        |x, y| chart.backend_coord(&(x, y)),
        (grid.x0, grid.y0),
    );
    let (fx, fy) = chart.plotting_area().get_pixel_range();
    let mid_x = (fx.start + fx.end) as f64 / 2.0;
    let mid_y = (fy.start + fy.end) as f64 / 2.0;
    labels.push(text::Label::new(
        "x (m)",
        DESC,
        mid_x,
        (lay.h - 8) as f64,
        0.5,
        text::VAlign::Bottom,
    ));
    labels.push(text::Label::new("y (m)", DESC, 10.0, mid_y, 0.5, text::VAlign::Top).up());
    Ok(mid_y)
}

/// The colour bar on `area` (right of the field): the map over [lo, hi], the contour's
/// level marked, its ticks and (in `labels`) their labels and the quantity's name at the
/// height `mid_y`.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lay: &Layout,
    field: &Field,
    (lo, hi): (f64, f64),
    mid_y: f64,
    labels: &mut Vec<text::Label>,
) -> Draw<()> {
    let mut bar_chart = ChartBuilder::on(area)
        .margin_top(lay.top)
        .margin_bottom(lay.bottom)
        .margin_left(BAR_GAP)
        .margin_right(lay.extra)
        .right_y_label_area_size(lay.right - lay.extra - BAR_GAP - BAR)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(de)?;
    draw_bar_bands(&mut bar_chart, field, lo, hi)?;
    let none = |_: &f64| String::new();
    bar_chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(lay.bt.len().max(2))
        .y_label_formatter(&none)
        .axis_style(BLACK)
        .set_all_tick_mark_size(4)
        .draw()
        .map_err(de)?;
    for &v in &lay.bt {
        let (px, py) = bar_chart.backend_coord(&(1.0, v));
        labels.push(text::Label::new(
            bar_label(v, lay.eb, lay.bd),
            TICKS,
            px as f64 + 8.0,
            py as f64 + 0.5,
            0.0,
            text::VAlign::Middle,
        ));
    }
    labels.push(
        text::Label::new(
            lay.bar_desc.as_str(),
            DESC,
            (lay.w - lay.extra - 10 - DESC as u32) as f64,
            mid_y,
            0.5,
            text::VAlign::Top,
        )
        .up(),
    );
    Ok(())
}

/// The colour bar's body: the map over [lo, hi] in 256 bands, a line at the field's
/// contour level (if any), and its frame.
fn draw_bar_bands<DB: DrawingBackend>(
    bar_chart: &mut Chart<DB>,
    field: &Field,
    lo: f64,
    hi: f64,
) -> Draw<()> {
    let n = 256;
    bar_chart
        .draw_series((0..n).map(|k| {
            let a = lo + (hi - lo) * k as f64 / n as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
            let c = colour((k as f64 + 0.5) / n as f64);
            Rectangle::new([(0.0, a), (1.0, b)], RGBColor(c[0], c[1], c[2]).filled())
        }))
        .map_err(de)?;
    if let Some(level) = field.contour {
        bar_chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, level), (1.0, level)],
                BLACK.stroke_width(2),
            )))
            .map_err(de)?;
    }
    bar_chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            BLACK.stroke_width(1),
        )))
        .map_err(de)?;
    Ok(())
}

/// The title (in `labels`): the quantity and the time, the case's name under it (grey,
/// none when empty).
fn title_labels(lay: &Layout, labels: &mut Vec<text::Label>) {
    labels.push(text::Label::new(
        lay.title.as_str(),
        TITLE,
        lay.left as f64,
        10.0,
        0.0,
        text::VAlign::Top,
    ));
    if !lay.subtitle.is_empty() {
        labels.push(
            text::Label::new(
                lay.subtitle.as_str(),
                SUBTITLE,
                lay.left as f64,
                10.0 + TITLE + 2.0,
                0.0,
                text::VAlign::Top,
            )
            .colour(GREY),
        );
    }
}
