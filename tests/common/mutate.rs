//! The scene fuzzer's inputs (tests/fuzz.rs): a seedable generator, and random mutations of
//! a shipped case's JSON tree and of its text.

use serde_json::{json, Value};

/// SplitMix64: a small, seedable generator, so that a seed replays the same inputs.
pub struct Rng(pub u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, s: &'a [T]) -> &'a T {
        &s[self.below(s.len())]
    }
    /// One of the words of a space-separated list.
    fn word<'a>(&mut self, list: &'a str) -> &'a str {
        let words: Vec<&'a str> = list.split(' ').collect();
        words[self.below(words.len())]
    }
}

/// Every node of a JSON tree as a JSON pointer ("" the root, "/water/0/box").
pub fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, c)| pointers(c, format!("{at}/{k}"), out)),
        Value::Array(a) => {
            (a.iter().enumerate()).for_each(|(i, c)| pointers(c, format!("{at}/{i}"), out))
        }
        _ => {}
    }
    out.push(at);
}

/// A random node (its pointer) for which `fit` holds; None where there is none.
fn choose(v: &Value, rng: &mut Rng, fit: impl Fn(&str, &Value) -> bool) -> Option<String> {
    let mut all = Vec::new();
    pointers(v, String::new(), &mut all);
    all.retain(|p| v.pointer(p).is_some_and(|n| fit(p, n)));
    (!all.is_empty()).then(|| all[rng.below(all.len())].clone())
}

/// A 2-vector of numbers ([x, y]).
fn is_vec2(v: &Value) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() == 2 && a.iter().all(Value::is_number))
}

/// A polygon: at least 3 vertices, each a 2-vector.
fn is_polygon(v: &Value) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() >= 3 && a.iter().all(is_vec2))
}

/// A value's JSON text, cut to 60 characters for a description.
pub fn show(v: &Value) -> String {
    let s = v.to_string();
    match s.char_indices().nth(60) {
        Some((i, _)) => format!("{}... ({} chars)", &s[..i], s.len()),
        None => s,
    }
}

/// Replaces the node at `p` with `new`, describing the change.
fn replace(v: &mut Value, p: &str, new: Value) -> Option<String> {
    let node = v.pointer_mut(p)?;
    let d = format!("{p}: {} -> {}", show(node), show(&new));
    *node = new;
    Some(d)
}

/// Deletes a field of an object or an element of an array.
fn delete(v: &mut Value, ptr: &str) -> Option<String> {
    let (parent, last) = ptr.rsplit_once('/')?;
    match v.pointer_mut(parent)? {
        Value::Object(m) => drop(m.remove(last)?),
        Value::Array(a) => drop(a.remove(last.parse::<usize>().ok().filter(|&i| i < a.len())?)),
        _ => return None,
    }
    Some(format!("delete {ptr}"))
}

/// A value of another type: a number as a string, a string as a number, an array as its
/// length, an object as null, or one of a few fixed values.
fn retyped(old: &Value, rng: &mut Rng) -> Value {
    let other = [
        json!(null),
        json!(true),
        json!(0),
        json!(-1),
        json!("1"),
        json!([]),
    ];
    match (rng.below(3), old) {
        (0, Value::Number(n)) => json!(n.to_string()),
        (0, Value::String(s)) => s.parse::<f64>().map_or(json!([s]), |x| json!(x)),
        (0, Value::Array(a)) => json!(a.len()),
        (0, Value::Object(_)) => json!(null),
        (1, _) => [json!([1, 2]), json!({}), json!({"x": 1})][rng.below(3)].clone(),
        _ => rng.pick(&other).clone(),
    }
}

/// An extreme or tiny number (JSON has no NaN or infinity: those are text mutations).
fn extreme(rng: &mut Rng) -> Value {
    match rng.below(14) {
        0 => Value::from(u64::MAX),
        1 => Value::from(i64::MIN),
        2 => Value::from(1u64 << 53),
        _ => Value::from(
            rng.word("0 -0 -1 1e-300 1e300 1e30 -1e30 1e-12 -1e-12 5e-324 1.7976931348623157e308")
                .parse::<f64>()
                .unwrap(),
        ),
    }
}

/// A string of odd characters: separators, quotes, newlines, control and wide characters,
/// 10 000 characters, or an enum's name spelled another way.
fn odd_string(rng: &mut Rng) -> String {
    let s = [
        ",",
        "\"",
        "\n",
        "a,b\"c\nd;e",
        "",
        "\u{0}\u{7}",
        "é∑😀\u{202e}",
        " no_slip",
        "NO_SLIP",
    ];
    match rng.below(12) {
        0 => "x".repeat(10_000),
        1 => "\",\n".repeat(3_400),
        k => s[k % s.len()].into(),
    }
}

/// Degenerates a polygon: all vertices equal, a 1e-12 triangle, 2 points, two vertices
/// swapped (a bow tie), collinear vertices, a sliver along the diagonal of its bounding box
/// (a tiny area over a large box), or 3 000 vertices on a circle.
fn degenerate(poly: &[Value], rng: &mut Rng) -> (Vec<Value>, &'static str) {
    let xy: Vec<[f64; 2]> = poly
        .iter()
        .map(|v| [0, 1].map(|i| v[i].as_f64().unwrap_or(0.0)))
        .collect();
    let a = xy[0];
    let lo = [0, 1].map(|i| xy.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1].map(|i| xy.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max));
    let on = |s: f64, t: f64| json!([lo[0] + s * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1])]);
    let circle = |k: usize| {
        let t = k as f64 * std::f64::consts::TAU / 3000.0;
        on(0.5 + 0.5 * t.cos(), 0.5 + 0.5 * t.sin())
    };
    match rng.below(7) {
        0 => (vec![json!(a); poly.len()], "all vertices equal"),
        1 => (
            vec![
                json!(a),
                json!([a[0] + 1e-12, a[1]]),
                json!([a[0], a[1] + 1e-12]),
            ],
            "a 1e-12 triangle",
        ),
        2 => (poly[..2].to_vec(), "2 points"),
        3 => {
            let mut out = poly.to_vec();
            out.swap(0, 1 + rng.below(poly.len() - 1));
            (out, "two vertices swapped")
        }
        4 => (
            [0.0, 0.25, 0.5, 1.0].map(|s| on(s, s)).to_vec(),
            "collinear vertices",
        ),
        5 => (
            vec![on(0.0, 0.0), on(1.0, 1.0), on(1.0, 1.0 - 1e-9)],
            "a sliver along its box",
        ),
        _ => ((0..3000).map(circle).collect(), "3 000 vertices"),
    }
}

/// Applies one random mutation to the tree and describes it; None where the kind drawn
/// finds nothing to mutate. Mutations that keep the schema are drawn more often, and
/// `cases` and `pool` (the cases' short strings) feed grafts and enum swaps, so that many
/// mutants reach the scene and the steps as well as the parser.
fn mutate(
    v: &mut Value,
    rng: &mut Rng,
    cases: &[(String, Value)],
    pool: &[String],
) -> Option<String> {
    let any = |p: &str, _: &Value| !p.is_empty();
    let num = |_: &str, n: &Value| n.is_number();
    let vec2 = |_: &str, n: &Value| is_vec2(n);
    let kinds = [
        0, 1, 2, 2, 2, 3, 3, 3, 3, 4, 5, 5, 6, 6, 6, 7, 8, 8, 9, 9, 10, 10, 11,
    ];
    match rng.pick(&kinds) {
        0 => delete(v, &choose(v, rng, any)?),
        1 => {
            let p = choose(v, rng, any)?;
            let new = retyped(v.pointer(&p)?, rng);
            replace(v, &p, new)
        }
        2 => {
            let p = choose(v, rng, num)?;
            replace(v, &p, extreme(rng))
        }
        3 => {
            let p = choose(v, rng, num)?;
            let f: f64 = rng
                .word("0.5 2 10 0.1 -1 1.001 0.999 1e3 1e-3")
                .parse()
                .unwrap();
            let new = json!(v.pointer(&p)?.as_f64()? * f);
            Some(replace(v, &p, new)? + &format!(" (x{f})"))
        }
        4 => {
            let p = choose(v, rng, vec2)?;
            let a = v.pointer_mut(&p)?.as_array_mut()?;
            match rng.below(3) {
                0 => drop(a.pop()),
                1 => a.push(json!(0.0)),
                _ => a.clear(),
            }
            Some(format!("{p}: a 2-vector made {} long", a.len()))
        }
        5 => {
            let p = choose(v, rng, vec2)?;
            let f: f64 = rng.word("1e3 1e4 1e-4 -1").parse().unwrap();
            let a = v.pointer_mut(&p)?.as_array_mut()?;
            a.iter_mut()
                .for_each(|x| *x = json!(x.as_f64().unwrap_or(0.0) * f));
            Some(format!("{p}: scaled by {f}"))
        }
        6 => {
            let p = choose(v, rng, |_, n| is_polygon(n))?;
            let (new, what) = degenerate(v.pointer(&p)?.as_array()?, rng);
            *v.pointer_mut(&p)? = Value::Array(new);
            Some(format!("{p}: polygon made {what}"))
        }
        7 => {
            let p = choose(v, rng, |_, n| n.is_string())?;
            replace(v, &p, json!(odd_string(rng)))
        }
        8 => {
            let p = choose(v, rng, |_, n| n.is_string())?;
            let s = rng.pick(pool).clone();
            Some(replace(v, &p, json!(s))? + " (from another case)")
        }
        9 => {
            let p = choose(v, rng, |_, n| n.as_array().is_some_and(|a| !a.is_empty()))?;
            let a = v.pointer_mut(&p)?.as_array_mut()?;
            let (k, times) = (rng.below(a.len()), *rng.pick(&[1, 1, 8]));
            (0..times).for_each(|_| a.push(a[k].clone()));
            Some(format!("{p}: element {k} repeated {times} more times"))
        }
        10 => {
            let (name, other) = rng.pick(cases);
            let keys: Vec<_> = other.as_object()?.keys().cloned().collect();
            let key = rng.pick(&keys);
            v.as_object_mut()?.insert(key.clone(), other[key].clone());
            Some(format!("/{key}: grafted from {name}"))
        }
        _ => {
            let f: f64 = rng.word("0.5 0.1 0.03 0.01 1e-3 10 100").parse().unwrap();
            let new = json!(v.pointer("/numerics/dx_m")?.as_f64()? * f);
            replace(v, "/numerics/dx_m", new)
        }
    }
}

/// One mutation of the text (kept valid UTF-8): truncated, junk appended or inserted, a
/// stray comma, or a number spelled out of range or wrong.
fn mutate_text(t: &mut String, rng: &mut Rng) -> String {
    let mut i = rng.below(t.len() + 1);
    while !t.is_char_boundary(i) {
        i -= 1;
    }
    match rng.below(5) {
        0 => {
            t.truncate(i);
            format!("text truncated at byte {i}")
        }
        1 => {
            let j = *rng.pick(&["}", "{}", ",", "x", "\u{0}", "// c", " \n\n ", "]"]);
            t.push_str(j);
            format!("text {j:?} appended")
        }
        2 => {
            t.insert(i, ',');
            format!("stray comma at byte {i}")
        }
        3 => {
            let j = *rng.pick(&[
                "[", "]", "{", "}", ":", "\"", "\\", "-", "e", "\u{feff}", "\t",
            ]);
            t.insert_str(i, j);
            format!("{j:?} inserted at byte {i}")
        }
        _ => {
            let Some(i) = t[i..].find(|c: char| c.is_ascii_digit()).map(|k| i + k) else {
                return "no number to respell".into();
            };
            let len = t[i..]
                .find(|c: char| !"0123456789.eE+-".contains(c))
                .unwrap_or(t.len() - i);
            let n = rng.word("1e400 -1e400 1e-400 00 1. NaN Infinity 0x10 99999999999999999999999");
            t.replace_range(i..i + len, n);
            format!("number at byte {i} respelled {n}")
        }
    }
}

/// One fuzzed input: the case it came from, its mutations and its text.
pub struct Input {
    pub case: String,
    pub muts: Vec<String>,
    pub text: String,
}

/// An input made of a shipped case and 1-3 mutations (about one in ten of the text).
pub fn make_input(rng: &mut Rng, cases: &[(String, Value)], pool: &[String]) -> Input {
    let (name, base) = rng.pick(cases);
    let (mut v, mut muts, mut text_muts) = (base.clone(), Vec::new(), 0);
    for _ in 0..1 + rng.below(3) {
        if rng.below(10) == 0 {
            text_muts += 1;
        } else if let Some(d) = (0..20).find_map(|_| mutate(&mut v, rng, cases, pool)) {
            muts.push(d);
        }
    }
    let mut text = serde_json::to_string_pretty(&v).expect("a tree serializes");
    muts.extend((0..text_muts).map(|_| mutate_text(&mut text, rng)));
    Input {
        case: name.clone(),
        muts,
        text,
    }
}
