//! The pictures' text: DejaVu Sans (assets/fonts, embedded), laid out and rasterised
//! with ab_glyph onto the RGB buffer (each glyph at its own sub-pixel position, with its
//! side bearing and the pair's kerning), and the formatting of tick labels, scale factors
//! and times.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: std::sync::OnceLock<FontRef<'static>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses"))
}

/// Registers the font with plotters too, as its default family (once): its mesh asks
/// for a font even for the empty tick labels it is given (the labels are drawn here).
pub fn register_with_plotters() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            FONT_BYTES,
        );
    });
}

/// Where a label's anchor is on its box, vertically.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VAlign {
    Top,
    Middle,
    Bottom,
}

/// A line of text: `size` is the height (px) of the font's line (ascent to descent);
/// (x, y) the anchor, `ha` where it is along the text (0 left, 0.5 centre, 1 right),
/// `va` across it. `up` turns the text a quarter anticlockwise, to read upwards.
#[derive(Debug, Clone)]
pub struct Label {
    pub s: String,
    pub size: f32,
    pub x: f32,
    pub y: f32,
    pub ha: f32,
    pub va: VAlign,
    pub colour: [u8; 3],
    pub up: bool,
}

impl Label {
    pub fn new(s: impl Into<String>, size: f64, x: f64, y: f64, ha: f32, va: VAlign) -> Label {
        Label {
            s: s.into(),
            size: size as f32,
            x: x as f32,
            y: y as f32,
            ha,
            va,
            colour: [0, 0, 0],
            up: false,
        }
    }

    pub fn colour(mut self, c: [u8; 3]) -> Label {
        self.colour = c;
        self
    }

    pub fn up(mut self) -> Label {
        self.up = true;
        self
    }
}

/// The advance width (px) of `s` at `size`.
pub fn width(s: &str, size: f64) -> f64 {
    let f = font().as_scaled(PxScale::from(size as f32));
    let mut x = 0.0f32;
    let mut prev = None;
    for c in s.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, id);
        }
        x += f.h_advance(id);
        prev = Some(id);
    }
    x as f64
}

/// `s`, cut at a word and ended with "…" where it is wider than `max` px at `size`.
pub fn fit(s: &str, size: f64, max: f64) -> String {
    if width(s, size) <= max {
        return s.to_string();
    }
    let mut out = String::new();
    for word in s.split(' ') {
        let next = if out.is_empty() {
            word.to_string()
        } else {
            format!("{out} {word}")
        };
        if width(&format!("{next} \u{2026}"), size) > max {
            break;
        }
        out = next;
    }
    format!("{} \u{2026}", out.trim_end_matches(','))
}

/// Draws `l` onto the `w` x `h` RGB buffer, blending by the glyphs' coverage.
pub fn draw(buf: &mut [u8], w: u32, h: u32, l: &Label) {
    let f = font().as_scaled(PxScale::from(l.size));
    let (asc, desc) = (f.ascent(), f.descent());
    let tw = width(&l.s, l.size as f64) as f32;
    // the box's top left in the text's own frame, relative to the anchor
    let ox = -l.ha * tw;
    let oy = match l.va {
        VAlign::Top => 0.0,
        VAlign::Middle => -0.5 * (asc - desc),
        VAlign::Bottom => -(asc - desc),
    };
    // the anchor's whole pixel, and the fraction carried into the glyphs' positions
    let (ax, ay) = if l.up {
        (l.x + oy, l.y - ox)
    } else {
        (l.x + ox, l.y + oy)
    };
    let (bx, by) = (ax.floor(), ay.floor());
    let (fx, fy) = if l.up {
        (by - ay, ax - bx)
    } else {
        (ax - bx, ay - by)
    };
    let mut blend = |tx: i64, ty: i64, c: f32| {
        let (px, py) = if l.up {
            (bx as i64 + ty, by as i64 - tx)
        } else {
            (bx as i64 + tx, by as i64 + ty)
        };
        if px < 0 || py < 0 || px >= w as i64 || py >= h as i64 {
            return;
        }
        let k = ((py as u64 * w as u64 + px as u64) * 3) as usize;
        let c = c.clamp(0.0, 1.0);
        for ch in 0..3 {
            let old = buf[k + ch] as f32;
            buf[k + ch] = (old * (1.0 - c) + l.colour[ch] as f32 * c).round() as u8;
        }
    };
    let mut pen = fx;
    let mut prev = None;
    for ch in l.s.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            pen += f.kern(p, id);
        }
        let glyph = id.with_scale_and_position(l.size, point(pen, asc + fy));
        if let Some(q) = font().outline_glyph(glyph) {
            let b = q.px_bounds();
            q.draw(|gx, gy, c| blend(b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64, c));
        }
        pen += f.h_advance(id);
        prev = Some(id);
    }
}

/// The number of decimals that tell ticks `step` apart (steps are 1, 2 or 5 times a
/// power of ten).
pub fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 3;
    }
    (-step.log10() - 1e-9).ceil().clamp(0.0, 15.0) as usize
}

/// A tick value with `d` decimals, "-0" written "0".
pub fn tick(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "\u{2212}")
    }
}

/// The power of ten the tick labels of [lo, hi] are written in units of: 0 when plain
/// decimals read well (magnitudes from 1e-3 to 1e6), else that of the largest magnitude.
pub fn exponent(lo: f64, hi: f64) -> i32 {
    let m = lo.abs().max(hi.abs());
    if !(m.is_finite() && m > 0.0) || (1e-3..1e6).contains(&m) {
        0
    } else {
        m.log10().floor() as i32
    }
}

/// "×10⁻³" for -3.
pub fn times_ten_to(e: i32) -> String {
    let sup = |c: char| match c {
        '-' => '\u{207b}',
        '0' => '\u{2070}',
        '1' => '\u{00b9}',
        '2' => '\u{00b2}',
        '3' => '\u{00b3}',
        d => char::from_u32(0x2070 + d.to_digit(10).unwrap_or(0)).unwrap_or(d),
    };
    format!(
        "\u{d7}10{}",
        e.to_string().chars().map(sup).collect::<String>()
    )
}

/// An axis label with the scale factor 10^e put inside its unit's parentheses:
/// "recharge (m/s)" and -6 give "recharge (×10⁻⁶ m/s)".
pub fn scaled_label(label: &str, e: i32) -> String {
    if e == 0 {
        return label.to_string();
    }
    match label.rfind(" (") {
        Some(k) if label.ends_with(')') => {
            format!("{} ({} {}", &label[..k], times_ten_to(e), &label[k + 2..])
        }
        _ => format!("{label} ({})", times_ten_to(e)),
    }
}

/// A number with at most `sig` significant digits, trailing zeros dropped.
pub fn short(v: f64, sig: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let d = (sig as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.d$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A simulated time: "600 s (10 min)", "12 000 s (200 min)", "0.25 s".
pub fn time(t: f64) -> String {
    if !t.is_finite() {
        return format!("{t} s");
    }
    if t < 100.0 {
        return format!("{} s", short(t, 3));
    }
    let secs = t.round();
    let mut s = String::new();
    let digits = format!("{}", secs as i64);
    for (k, ch) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k) % 3 == 0 {
            s.push('\u{2009}');
        }
        s.push(ch);
    }
    if t >= 7200.0 * 3.0 {
        format!("{s} s ({} h)", short(t / 3600.0, 3))
    } else if t >= 600.0 {
        format!("{s} s ({} min)", short(t / 60.0, 3))
    } else {
        format!("{s} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_scales_and_times_read_well() {
        assert_eq!(decimals(0.5), 1);
        assert_eq!(decimals(0.02), 2);
        assert_eq!(decimals(1.0), 0);
        assert_eq!(decimals(500.0), 0);
        assert_eq!(tick(0.30000000000000004, 1), "0.3");
        assert_eq!(tick(-0.0001, 2), "0.00");
        assert_eq!(tick(-0.25, 2), "\u{2212}0.25");
        assert_eq!(exponent(0.0, 2.5e-16), -16);
        assert_eq!(exponent(0.0, 0.0157), 0);
        assert_eq!(exponent(0.0, 4000.0), 0);
        assert_eq!(times_ten_to(-16), "\u{d7}10\u{207b}\u{b9}\u{2076}");
        assert_eq!(
            scaled_label("recharge (m/s)", -6),
            "recharge (\u{d7}10\u{207b}\u{2076} m/s)"
        );
        assert_eq!(scaled_label("step", 6), "step (\u{d7}10\u{2076})");
        assert_eq!(time(600.0), "600 s (10 min)");
        assert_eq!(time(0.25), "0.25 s");
        assert_eq!(time(12000.0), "12\u{2009}000 s (200 min)");
        assert_eq!(time(36000.0), "36\u{2009}000 s (10 h)");
        assert_eq!(short(1.0 / 3.0, 3), "0.333");
    }
}
