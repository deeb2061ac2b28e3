//! PNG pictures, drawn with plotters on an RGB buffer, their text in DejaVu Sans (embedded
//! from assets/fonts), encoded with `image`:
//!
//! - the fields of a run (`pressure_NNNN.png`, `salinity_NNNN.png`): the particles'
//!   values interpolated onto the pixels (Shepard's kernel-weighted mean, `raster`), so
//!   that water is continuous and air blank; axes in metres, the simulated time in the
//!   title, a colour bar with the quantity and its unit, the outline of each porous
//!   medium (grey), each sink ringed and its well screen outlined (black), the inflow
//!   zones' water faded, and on salinity the C = 0.5 contour;
//! - line plots (`eisph plot`, `eisph sweep`): labelled axes, tick labels that fit, a
//!   legend naming each series.

pub mod raster;
pub mod text;

use super::write_atomic;
use crate::error::{Error, Result};
use crate::scene::{Scene, FLUID, INFLOW};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use raster::{Grid, Sample};
use std::path::Path;

/// Viridis, sampled at 9 points.
const MAP: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// The colour of t in [0, 1] on the map (NaN reads 0).
pub fn colour(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (MAP.len() - 1) as f64;
    let k = (x.floor() as usize).min(MAP.len() - 2);
    let f = x - k as f64;
    let mut c = [0u8; 3];
    for (ch, out) in c.iter_mut().enumerate() {
        *out = (MAP[k][ch] as f64 * (1.0 - f) + MAP[k + 1][ch] as f64 * f).round() as u8;
    }
    c
}

/// The sizes (px, the font's line height) of the pictures' text.
const TITLE: f64 = 22.0;
const SUBTITLE: f64 = 16.0;
const DESC: f64 = 18.0;
const TICKS: f64 = 16.0;

/// The kernel sum (of about 1 under water) below which a pixel is air.
pub const AIR_BELOW: f64 = 0.5;

/// What a field picture shows: the name and symbol ("salinity C"), the unit ("Pa", or
/// "" for a fraction), a fixed colour range (else the particles' range), and a level
/// whose contour is drawn.
#[derive(Debug, Clone)]
pub struct Field<'a> {
    pub name: &'a str,
    pub unit: &'a str,
    pub range: Option<(f64, f64)>,
    pub contour: Option<f64>,
}

impl Field<'_> {
    pub const PRESSURE: Field<'static> = Field {
        name: "pressure p",
        unit: "Pa",
        range: None,
        contour: None,
    };
    pub const SALINITY: Field<'static> = Field {
        name: "salinity C",
        unit: "",
        range: Some((0.0, 1.0)),
        contour: Some(0.5),
    };
}

type Draw<T> = std::result::Result<T, String>;

fn de(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn encode(path: &Path, buf: &[u8], w: u32, h: u32) -> Result<()> {
    let mut png = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut png);
    use image::ImageEncoder;
    enc.write_image(buf, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Io {
            what: format!("cannot encode {}", path.display()),
            source: std::io::Error::other(e.to_string()),
        })?;
    write_atomic(path, &png)
}

fn drawing_error(path: &Path, e: String) -> Error {
    Error::Io {
        what: format!("cannot draw {}", path.display()),
        source: std::io::Error::other(e),
    }
}

/// The size (px) of a field's plotting area: `width` wide for a domain wider than tall,
/// the domain's aspect kept, and no taller than `width` (a tall domain gives a narrower
/// picture), 16 px at the least each way.
pub fn field_size(scene: &Scene, width: u32) -> (usize, usize) {
    let p = &scene.params;
    let (lx, ly) = (
        p.domain_max[0] - p.domain_min[0],
        p.domain_max[1] - p.domain_min[1],
    );
    let w = width.max(16) as f64;
    let (pw, ph) = if ly > lx {
        (w * lx / ly, w)
    } else {
        (w, w * ly / lx)
    };
    (pw.round().max(16.0) as usize, ph.round().max(16.0) as usize)
}

/// `value(i)` of the fluid and inflow particles interpolated onto a `w` x `h` grid over
/// the domain (raster::interpolate), mirrored across its closed walls; the inflow zones'
/// particles are marked to be drawn faded.
pub fn field_grid(scene: &Scene, w: usize, h: usize, value: impl Fn(usize) -> f64) -> Grid {
    let p = &scene.params;
    let pt = &scene.particles;
    let samples: Vec<Sample> = (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID || pt.kind[i] == INFLOW)
        .map(|i| {
            let eps = if pt.eps[i] > 0.0 { pt.eps[i] } else { 1.0 };
            Sample {
                x: pt.x[i],
                y: pt.y[i],
                h: if pt.h[i] > 0.0 {
                    pt.h[i]
                } else {
                    scene.materials.h(eps)
                },
                vol: pt.vp[i] / eps,
                value: value(i),
                faded: pt.kind[i] == INFLOW,
            }
        })
        .collect();
    let mut mirror = [false; 4];
    for (k, m) in mirror.iter_mut().enumerate() {
        *m = p.walls[k] != crate::case::WallKind::Open;
    }
    // the walls are indexed left, right, bottom, top, as raster's mirror sides
    raster::interpolate(
        &samples,
        p.kernel,
        [
            p.domain_min[0],
            p.domain_min[1],
            p.domain_max[0],
            p.domain_max[1],
        ],
        w,
        h,
        mirror,
        AIR_BELOW,
    )
}

/// The pressure picture.
pub fn write_pressure(path: &Path, scene: &Scene, width: u32) -> Result<()> {
    write_field_as(path, scene, width, &Field::PRESSURE, |i| {
        scene.particles.p[i]
    })
}

/// The salinity picture, with its C = 0.5 contour.
pub fn write_salinity(path: &Path, scene: &Scene, width: u32) -> Result<()> {
    write_field_as(path, scene, width, &Field::SALINITY, |i| {
        scene.particles.c[i]
    })
}

/// Renders `value(i)` of the fluid and inflow particles to a PNG at `path`, as a field
/// named "value" without a unit.
pub fn write_field(
    path: &Path,
    scene: &Scene,
    width: u32,
    value: impl Fn(usize) -> f64,
) -> Result<()> {
    let f = Field {
        name: "value",
        unit: "",
        range: None,
        contour: None,
    };
    write_field_as(path, scene, width, &f, value)
}

/// The ticks of [lo, hi], at most `n` of them (plotters' own choice, the ones its mesh
/// marks), and the decimals that tell them apart in units of 10^e.
fn ticks(lo: f64, hi: f64, n: usize, e: i32) -> (Vec<f64>, usize) {
    let r: RangedCoordf64 = (lo..hi).into();
    let kp = r.key_points(n.max(2));
    let step = if kp.len() > 1 {
        kp[1] - kp[0]
    } else {
        (hi - lo).abs()
    };
    (kp, text::decimals(step / 10f64.powi(e)))
}

/// The widest of the labels' widths (px) at `size`.
fn widest(labels: impl Iterator<Item = String>, size: f64) -> f64 {
    labels.map(|s| text::width(&s, size)).fold(0.0, f64::max)
}

/// The colour range of a field: its fixed range, else the finite values' min and max
/// (a flat or empty range widened as a plot's axis is).
fn value_range(field: &Field, values: impl Iterator<Item = f64>) -> (f64, f64) {
    field.range.unwrap_or_else(|| axis_range(values, 0.0))
}

/// Renders a field (`value(i)` of the fluid and inflow particles) to a PNG at `path`.
pub fn write_field_as(
    path: &Path,
    scene: &Scene,
    width: u32,
    field: &Field,
    value: impl Fn(usize) -> f64,
) -> Result<()> {
    let (pw, ph) = field_size(scene, width);
    let grid = field_grid(scene, pw, ph, &value);
    let pt = &scene.particles;
    let (lo, hi) = value_range(
        field,
        (0..pt.len())
            .filter(|&i| pt.kind[i] == FLUID || pt.kind[i] == INFLOW)
            .map(&value),
    );
    let (buf, w, h) =
        draw_field(scene, field, &grid, lo, hi).map_err(|e| drawing_error(path, e))?;
    encode(path, &buf, w, h)
}

const GREY: [u8; 3] = [85, 85, 85];

/// How far the inflow zones' water is washed towards white: it is drawn, but reads as
/// the boundary's reservoir rather than the aquifer.
const FADE: f64 = 0.5;

/// The top and right edges of a plotting area (its axes draw the other two).
fn frame_top_right<DB: DrawingBackend>(
    chart: &mut ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> Draw<()> {
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(x0, y1), (x1, y1), (x1, y0)],
            BLACK.stroke_width(1),
        )))
        .map_err(de)?;
    Ok(())
}

/// Draws the field picture of `grid` with the colour range [lo, hi]: the buffer and its
/// size.
fn draw_field(
    scene: &Scene,
    field: &Field,
    grid: &Grid,
    lo: f64,
    hi: f64,
) -> Draw<(Vec<u8>, u32, u32)> {
    let (x0, y0, x1, y1) = (grid.x0, grid.y0, grid.x1, grid.y1);
    let (pw, ph) = (grid.w as u32, grid.h as u32);
    let nx = (pw / 90).clamp(2, 10) as usize;
    let ny = (ph / 50).clamp(2, 10) as usize;
    let (xt, xd) = ticks(x0, x1, nx, 0);
    let (yt, yd) = ticks(y0, y1, ny, 0);
    let eb = text::exponent(lo, hi);
    let (bt, bd) = ticks(lo, hi, (ph / 45).clamp(2, 8) as usize, eb);
    let bar_label = |v: f64| text::tick(v / 10f64.powi(eb), bd);
    let y_w = widest(yt.iter().map(|&v| text::tick(v, yd)), TICKS).ceil() as u32;
    let bar_w = widest(bt.iter().map(|&v| bar_label(v)), TICKS).ceil() as u32;
    let unit = if field.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", field.unit)
    };
    let bar_desc = text::scaled_label(&format!("{}{unit}", field.name), eb);
    let title = format!("{} at t = {}", field.name, text::time(scene.state.time));
    // the layout: title lines, the field with its axes, the colour bar and its labels
    let top = (10.0 + TITLE + 2.0 + SUBTITLE + 12.0) as u32;
    let bottom = (8.0 + TICKS + 8.0 + DESC + 8.0) as u32;
    let left = 10 + DESC as u32 + 8 + y_w + 10;
    let (bar_gap, bar) = (24u32, 20u32);
    let mut right = bar_gap + bar + 8 + bar_w + 10 + DESC as u32 + 10;
    // a narrow picture (a tall domain) is widened on the right to hold its title; the
    // case's name under it is cut to the width
    let title_w = text::width(&title, TITLE).ceil() as u32 + 12;
    let extra = (left + title_w).saturating_sub(left + pw + right);
    right += extra;
    let (w, h) = (left + pw + right, top + ph + bottom);
    let subtitle = text::fit(&scene.name, SUBTITLE, (w - left - 10) as f64);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut labels = Vec::new();
    text::register_with_plotters();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let (field_area, bar_area) = root.split_horizontally(left + pw);
        let mut chart = ChartBuilder::on(&field_area)
            .margin_top(top)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(de)?;
        // the field, pixel by pixel
        {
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
        }
        // the porous media's outlines
        let outline = RGBColor(GREY[0], GREY[1], GREY[2]).stroke_width(1);
        for m in scene.materials.media.iter().filter(|m| m.screen.is_none()) {
            let mut pts: Vec<(f64, f64)> = m.polygon.iter().map(|q| (q[0], q[1])).collect();
            if let Some(&first) = pts.first() {
                pts.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(pts, outline)))
                .map_err(de)?;
        }
        // the wells: each sink's point ringed, its screen (if any) outlined
        for m in scene.materials.media.iter().filter(|m| m.screen.is_some()) {
            let mut pts: Vec<(f64, f64)> = m.polygon.iter().map(|q| (q[0], q[1])).collect();
            if let Some(&first) = pts.first() {
                pts.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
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
        // the contour
        if let Some(level) = field.contour {
            let segs = raster::contour(grid, level);
            chart
                .draw_series(segs.iter().map(|s| {
                    PathElement::new(
                        vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])],
                        BLACK.stroke_width(2),
                    )
                }))
                .map_err(de)?;
        }
        frame_top_right(&mut chart, (x0, y0, x1, y1))?;
        let none = |_: &f64| String::new();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&none)
            .y_label_formatter(&none)
            .axis_style(BLACK)
            .set_all_tick_mark_size(5)
            .draw()
            .map_err(de)?;
        tick_labels(
            &mut labels,
            (&xt, &yt),
            (1.0, 1.0),
            (xd, yd),
            |x, y| chart.backend_coord(&(x, y)),
            (x0, y0),
        );
        let (fx, fy) = chart.plotting_area().get_pixel_range();
        let mid_x = (fx.start + fx.end) as f64 / 2.0;
        let mid_y = (fy.start + fy.end) as f64 / 2.0;
        labels.push(text::Label::new(
            "x (m)",
            DESC,
            mid_x,
            (h - 8) as f64,
            0.5,
            text::VAlign::Bottom,
        ));
        labels.push(text::Label::new("y (m)", DESC, 10.0, mid_y, 0.5, text::VAlign::Top).up());
        // the colour bar
        let mut bar_chart = ChartBuilder::on(&bar_area)
            .margin_top(top)
            .margin_bottom(bottom)
            .margin_left(bar_gap)
            .margin_right(extra)
            .right_y_label_area_size(right - extra - bar_gap - bar)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(de)?;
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
        bar_chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(bt.len().max(2))
            .y_label_formatter(&none)
            .axis_style(BLACK)
            .set_all_tick_mark_size(4)
            .draw()
            .map_err(de)?;
        for &v in &bt {
            let (px, py) = bar_chart.backend_coord(&(1.0, v));
            labels.push(text::Label::new(
                bar_label(v),
                TICKS,
                px as f64 + 8.0,
                py as f64 + 0.5,
                0.0,
                text::VAlign::Middle,
            ));
        }
        labels.push(
            text::Label::new(
                bar_desc,
                DESC,
                (w - extra - 10 - DESC as u32) as f64,
                mid_y,
                0.5,
                text::VAlign::Top,
            )
            .up(),
        );
        root.present().map_err(de)?;
    }
    // the title: the quantity and the time, the case's name under it
    labels.push(text::Label::new(
        title,
        TITLE,
        left as f64,
        10.0,
        0.0,
        text::VAlign::Top,
    ));
    if !subtitle.is_empty() {
        labels.push(
            text::Label::new(
                subtitle,
                SUBTITLE,
                left as f64,
                10.0 + TITLE + 2.0,
                0.0,
                text::VAlign::Top,
            )
            .colour(GREY),
        );
    }
    for l in &labels {
        text::draw(&mut buf, w, h, l);
    }
    Ok((buf, w, h))
}

/// One series of a line plot: its label, points, colour, and whether to mark the points.
pub struct Series<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    pub colour: [u8; 3],
    pub markers: bool,
}

/// The points' range, padded by `pad` of it on each side; a flat or empty range widened.
fn axis_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + hi.abs().max(lo.abs())) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

/// A line plot of (x, y) series with labelled axes, tick labels, a legend and `title`
/// over it (none when empty).
pub fn write_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let (buf, w, h) =
        draw_plot(title, x_label, y_label, series).map_err(|e| drawing_error(path, e))?;
    encode(path, &buf, w, h)
}

fn draw_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Draw<(Vec<u8>, u32, u32)> {
    let (w, h) = (860u32, 540u32);
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all = || series.iter().flat_map(|s| s.points.iter()).filter(finite);
    // markers at the ends of the x range would be cut in half: pad it where there are any
    let x_pad = if series.iter().any(|s| s.markers) {
        0.03
    } else {
        0.0
    };
    let (x0, x1) = axis_range(all().map(|p| p.0), x_pad);
    let (y0, y1) = axis_range(all().map(|p| p.1), 0.05);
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
            .margin_right((x_last / 2.0).ceil() as u32 + 14)
            .margin_left(10)
            .margin_bottom(10)
            .x_label_area_size((8.0 + TICKS + 10.0 + DESC) as u32)
            .y_label_area_size(DESC as u32 + 10 + y_w + 10)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(de)?;
        let none = |_: &f64| String::new();
        chart
            .configure_mesh()
            .x_labels(nx)
            .y_labels(ny)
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
            &mut labels,
            (&xt, &yt),
            (sx, sy),
            (xd, yd),
            |x, y| chart.backend_coord(&(x, y)),
            (x0, y0),
        );
        let (pr_x, pr_y) = chart.plotting_area().get_pixel_range();
        labels.push(text::Label::new(
            text::scaled_label(x_label, ex),
            DESC,
            (pr_x.start + pr_x.end) as f64 / 2.0,
            (h - 10) as f64,
            0.5,
            text::VAlign::Bottom,
        ));
        labels.push(
            text::Label::new(
                text::scaled_label(y_label, ey),
                DESC,
                10.0,
                (pr_y.start + pr_y.end) as f64 / 2.0,
                0.5,
                text::VAlign::Top,
            )
            .up(),
        );
        for s in series {
            let c = RGBColor(s.colour[0], s.colour[1], s.colour[2]);
            // the curve, broken where a point is not finite
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for p in &s.points {
                if p.0.is_finite() && p.1.is_finite() {
                    runs.last_mut().expect("a run").push(*p);
                } else if !runs.last().expect("a run").is_empty() {
                    runs.push(Vec::new());
                }
            }
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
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
        frame_top_right(&mut chart, (x0, y0, x1, y1))?;
        // the legend, in the corner of the plot that hides the fewest points
        if !series.is_empty() {
            let row = (TICKS + 6.0).round() as i32;
            let names = widest(series.iter().map(|s| s.label.to_string()), TICKS);
            let (bw, bh) = (names.ceil() as i32 + 56, row * series.len() as i32 + 12);
            let (pw, ph) = (pr_x.end - pr_x.start, pr_y.end - pr_y.start);
            let fx = (bw + 12) as f64 / pw.max(1) as f64;
            let fy = (bh + 12) as f64 / ph.max(1) as f64;
            let hidden = |right: bool, upper: bool| {
                all()
                    .filter(|p| {
                        let u = (p.0 - x0) / (x1 - x0);
                        let v = (p.1 - y0) / (y1 - y0);
                        let in_x = if right { u > 1.0 - fx } else { u < fx };
                        let in_y = if upper { v > 1.0 - fy } else { v < fy };
                        in_x && in_y
                    })
                    .count()
            };
            let (right, upper) = [(false, true), (true, true), (true, false), (false, false)]
                .into_iter()
                .min_by_key(|&(r, u)| hidden(r, u))
                .unwrap_or((false, true));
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

/// The tick labels of both axes, under the x ticks and left of the y ticks: each tick value
/// divided by its axis's scale, with `digits` decimals, at the pixel `coord` gives the
/// tick on the axis lines x = x0 and y = y0.
fn tick_labels(
    labels: &mut Vec<text::Label>,
    (xt, yt): (&[f64], &[f64]),
    (sx, sy): (f64, f64),
    (xd, yd): (usize, usize),
    coord: impl Fn(f64, f64) -> (i32, i32),
    (x0, y0): (f64, f64),
) {
    for &v in xt {
        let (px, py) = coord(v, y0);
        labels.push(text::Label::new(
            text::tick(v / sx, xd),
            TICKS,
            px as f64 + 0.5,
            py as f64 + 8.0,
            0.5,
            text::VAlign::Top,
        ));
    }
    for &v in yt {
        let (px, py) = coord(x0, v);
        labels.push(text::Label::new(
            text::tick(v / sy, yd),
            TICKS,
            px as f64 - 8.0,
            py as f64 + 0.5,
            1.0,
            text::VAlign::Middle,
        ));
    }
}
