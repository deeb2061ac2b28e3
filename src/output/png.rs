//! PNG pictures of a particle field (pressure, salinity): each particle a filled square of
//! its lattice spacing, coloured by value on a viridis-like map, with a colour bar whose
//! ends are labelled with the range.

use super::write_atomic;
use crate::error::{Error, Result};
use crate::scene::{Scene, FLUID, INFLOW};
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

/// 3x5 glyphs for the labels.
fn glyph(ch: char) -> [u8; 5] {
    match ch {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        'e' => [0, 7, 7, 4, 7],
        'a' => [0, 7, 1, 7, 7],
        'b' => [4, 4, 7, 5, 7],
        'c' => [0, 7, 4, 4, 7],
        'd' => [1, 1, 7, 5, 7],
        'f' => [3, 4, 6, 4, 4],
        'g' => [0, 7, 5, 7, 1],
        'h' => [4, 4, 7, 5, 5],
        'i' => [2, 0, 2, 2, 2],
        'k' => [4, 5, 6, 5, 5],
        'l' => [2, 2, 2, 2, 2],
        'm' => [0, 7, 7, 5, 5],
        'n' => [0, 6, 5, 5, 5],
        'o' => [0, 7, 5, 5, 7],
        'p' => [0, 7, 5, 7, 4],
        'r' => [0, 7, 4, 4, 4],
        's' => [0, 7, 6, 1, 7],
        't' => [2, 7, 2, 2, 3],
        'u' => [0, 5, 5, 5, 7],
        'v' => [0, 5, 5, 5, 2],
        'w' => [0, 5, 7, 7, 7],
        'x' => [0, 5, 2, 2, 5],
        'y' => [0, 5, 7, 1, 7],
        'z' => [0, 7, 2, 4, 7],
        '/' => [1, 1, 2, 4, 4],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '=' => [0, 7, 0, 7, 0],
        ':' => [0, 2, 0, 2, 0],
        _ => [0, 0, 0, 0, 0],
    }
}

struct Canvas {
    w: u32,
    h: u32,
    px: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.w && (y as u32) < self.h {
            let k = ((y as u32 * self.w + x as u32) * 3) as usize;
            self.px[k..k + 3].copy_from_slice(&c);
        }
    }
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64) {
        for (n, ch) in s.to_lowercase().chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for a in 0..scale {
                            for b in 0..scale {
                                self.set(
                                    x + (n as i64 * 4 + col) * scale + a,
                                    y + row as i64 * scale + b,
                                    [0, 0, 0],
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

fn save(path: &Path, cv: &Canvas) -> Result<()> {
    let mut png = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut png);
    use image::ImageEncoder;
    enc.write_image(&cv.px, cv.w, cv.h, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Io {
            what: format!("cannot encode {}", path.display()),
            source: std::io::Error::other(e.to_string()),
        })?;
    write_atomic(path, &png)
}

/// Renders `value(i)` of the fluid and inflow particles to a PNG at `path`.
pub fn write_field(
    path: &Path,
    scene: &Scene,
    width: u32,
    value: impl Fn(usize) -> f64,
) -> Result<()> {
    let p = &scene.params;
    let (lx, ly) = (
        p.domain_max[0] - p.domain_min[0],
        p.domain_max[1] - p.domain_min[1],
    );
    let plot_w = width;
    let plot_h = ((width as f64) * ly / lx).round().clamp(16.0, 8192.0) as u32;
    let bar = 110u32;
    let mut cv = Canvas {
        w: plot_w + bar,
        h: plot_h,
        px: vec![255; ((plot_w + bar) * plot_h * 3) as usize],
    };
    let pt = &scene.particles;
    let idx: Vec<usize> = (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID || pt.kind[i] == INFLOW)
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &i in &idx {
        let v = value(i);
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        lo = 0.0;
        hi = 1.0;
    }
    if hi - lo < 1e-12 * (1.0 + hi.abs()) {
        hi = lo + 1.0;
    }
    let scale = plot_w as f64 / lx;
    for &i in &idx {
        let c = colour((value(i) - lo) / (hi - lo));
        let s = (pt.vp[i] / pt.eps[i]).sqrt() * scale;
        let half = (0.6 * s).max(0.5);
        let cx = (pt.x[i] - p.domain_min[0]) * scale;
        let cy = plot_h as f64 - (pt.y[i] - p.domain_min[1]) * scale;
        for x in (cx - half).floor() as i64..(cx + half).ceil() as i64 {
            for y in (cy - half).floor() as i64..(cy + half).ceil() as i64 {
                if x < plot_w as i64 {
                    cv.set(x, y, c);
                }
            }
        }
    }
    // colour bar with the range at its ends
    let top = 14i64;
    let bottom = plot_h as i64 - 14;
    for y in top..bottom.max(top + 1) {
        let t = 1.0 - (y - top) as f64 / ((bottom - top).max(1)) as f64;
        for x in 0..14 {
            cv.set(plot_w as i64 + 6 + x, y, colour(t));
        }
    }
    cv.text(plot_w as i64 + 24, top, &format!("{hi:.3e}"), 2);
    cv.text(plot_w as i64 + 24, bottom - 10, &format!("{lo:.3e}"), 2);
    save(path, &cv)
}

/// One series of a line plot: its label, points, colour, and whether to mark the points.
pub struct Series<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    pub colour: [u8; 3],
    pub markers: bool,
}

/// A line plot of (x, y) series with axes, tick labels and a legend.
pub fn write_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let (w, h) = (720u32, 480u32);
    let mut cv = Canvas {
        w,
        h,
        px: vec![255; (w * h * 3) as usize],
    };
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, f64::NEG_INFINITY);
    for p in pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if !x0.is_finite() || x1 <= x0 {
        x0 = 0.0;
        x1 = 1.0;
    }
    if !y1.is_finite() || y1 <= y0 {
        y1 = y0 + 1.0;
    }
    y1 *= 1.1;
    let (left, right, top, bottom) = (90i64, w as i64 - 20, 40i64, h as i64 - 60);
    let px = |x: f64| left + ((x - x0) / (x1 - x0) * (right - left) as f64).round() as i64;
    let py = |y: f64| bottom - ((y - y0) / (y1 - y0) * (bottom - top) as f64).round() as i64;
    let black = [0, 0, 0];
    for x in left..=right {
        cv.set(x, bottom, black);
    }
    for y in top..=bottom {
        cv.set(left, y, black);
    }
    for k in 0..=4 {
        let xv = x0 + (x1 - x0) * k as f64 / 4.0;
        let yv = y0 + (y1 - y0) * k as f64 / 4.0;
        for d in 0..6 {
            cv.set(px(xv), bottom + d, black);
            cv.set(left - d, py(yv), black);
        }
        cv.text(px(xv) - 28, bottom + 10, &format!("{xv:.2e}"), 2);
        // three decimals cannot tell small ticks apart: scientific below a range of 0.1
        let ylabel = if y1 - y0 < 0.1 {
            format!("{yv:.2e}")
        } else {
            format!("{yv:.3}")
        };
        cv.text(4, py(yv) - 5, &ylabel, 2);
    }
    cv.text(left + 150, h as i64 - 22, x_label, 2);
    cv.text(left, 8, &format!("{title}  ({y_label})"), 2);
    for (
        k,
        Series {
            label,
            points,
            colour,
            markers,
        },
    ) in series.iter().enumerate()
    {
        let mut prev: Option<(i64, i64)> = None;
        for &(x, y) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            let (a, b) = (px(x), py(y));
            if let Some((pa, pb)) = prev {
                let n = (a - pa).abs().max((b - pb).abs()).max(1);
                for t in 0..=n {
                    let (xx, yy) = (pa + (a - pa) * t / n, pb + (b - pb) * t / n);
                    cv.set(xx, yy, *colour);
                    cv.set(xx, yy + 1, *colour);
                }
            }
            if *markers {
                for dx in -3..=3 {
                    for dy in -3..=3 {
                        cv.set(a + dx, b + dy, *colour);
                    }
                }
            }
            prev = Some((a, b));
        }
        let ly = top + 10 + 18 * k as i64;
        for dx in 0..20 {
            cv.set(left + 20 + dx, ly + 4, *colour);
            cv.set(left + 20 + dx, ly + 5, *colour);
        }
        cv.text(left + 46, ly, label, 2);
    }
    save(path, &cv)
}
