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
//!
//! This module holds the public calls and what the two share (the colour map, the text
//! sizes, ticks, ranges, encoding); `field` draws the fields' pictures, `plot` the plots.

mod field;
mod plot;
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

/// What drawing gives: the value, or plotters' error as text.
type Draw<T> = std::result::Result<T, String>;

/// A chart on a picture, its coordinates f64 each way.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A drawing error as text.
fn de(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Encodes the RGB buffer `buf` (`w` x `h`) as a PNG and writes it to `path`.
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

/// The error of a picture at `path` that could not be drawn.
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
        field::draw_field(scene, field, &grid, lo, hi).map_err(|e| drawing_error(path, e))?;
    encode(path, &buf, w, h)
}

/// The top and right edges of a plotting area (its axes draw the other two).
fn frame_top_right<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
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
        plot::draw_plot(title, x_label, y_label, series).map_err(|e| drawing_error(path, e))?;
    encode(path, &buf, w, h)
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
