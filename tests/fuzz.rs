//! A fuzzer for the scene file (issue 27, item 4). Every shipped case (cases/*.json) is
//! mutated at random (1-3 mutations of its JSON tree or text) and run in-process through
//! `Case::parse`, `Case::validate`, `Scene::from_case_with_memory` and three CPU steps. An
//! input fails when it panics, runs past a time bound (a hang), or is refused with a
//! message that names neither a field, nor the file with a line and column, nor one of the
//! library's documented error kinds (src/error.rs).
//!
//! `scene_mutations_never_panic_hang_or_refuse_namelessly` runs a fixed seed in CI.
//! `fuzz_long` runs the seed EISPH_FUZZ_SEED (default: the time) for EISPH_FUZZ_SECONDS
//! (default 3600): `cargo test --release --test fuzz -- --ignored fuzz_long --nocapture`.
//! A failing input's text is written to `$CARGO_TARGET_TMPDIR/fuzz/SEED-INPUT.json`;
//! `EISPH_FUZZ_REPLAY=FILE cargo test --release --test fuzz -- --ignored fuzz_replay
//! --nocapture` runs one such file again.

use eisph::backend::Backend;
use eisph::cpu::CpuSim;
use eisph::{Case, Error, Scene};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, Mutex};
use std::time::{Duration, Instant};

/// The CI run's seed and number of inputs (about 30 s in release on 2 cores).
const CI_SEED: u64 = 27;
const CI_INPUTS: usize = 5000;
/// Memory a fuzzed scene may take: the library's own bound (`from_case_with_memory`),
/// small so that a finer dx is refused as too large instead of seeding for seconds.
const MEMORY: u64 = 128 << 20;
/// Bounds (s) on parse + validate + scene, and on the three steps. An input still running
/// at HANG times its bound is abandoned: its thread leaks (a thread cannot be killed).
const BUILD_S: f64 = 2.0;
const STEP_S: f64 = 5.0;
const HANG: f64 = 1.5;
/// A run stops after this many abandoned threads (each may go on burning a core).
const MAX_HANGS: usize = 3;
/// Steps run only on scenes of at most this many particles.
const STEP_PARTICLES: usize = 30_000;

/// Failure classes found and not yet fixed in src/: (class, substrings that all appear in
/// the failure's line, why). The CI assertion skips a failure that matches one. Remove an
/// entry once src/ is fixed.
const KNOWN: &[(&str, &[&str], &str)] = &[];

/// SplitMix64: a small, seedable generator, so that a seed replays the same inputs.
struct Rng(u64);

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
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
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
fn show(v: &Value) -> String {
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
struct Input {
    case: String,
    muts: Vec<String>,
    text: String,
}

/// An input made of a shipped case and 1-3 mutations (about one in ten of the text).
fn make_input(rng: &mut Rng, cases: &[(String, Value)], pool: &[String]) -> Input {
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

/// What became of one input in the worker.
#[derive(Default, Debug)]
struct Report {
    /// Stages passed: 1 parsed, 2 validated, 3 scene built, 4 stepped 3 steps.
    reached: u8,
    particles: usize,
    /// The refusal's stage and kind ("validate: invalid"), and why the steps were skipped.
    refusal: Option<String>,
    skipped: Option<&'static str>,
    /// Failures the worker saw: (class, detail).
    failures: Vec<(&'static str, String)>,
}

/// The kind of a refusal, and whether its message names a field, the file with a line
/// and column, or is one of the kinds src/error.rs documents for these stages (too large,
/// no fluid, unstable). Io, OutputExists, Resume and Gpu have no business here.
fn kind(e: &Error, m: &str) -> (&'static str, bool) {
    match e {
        Error::Json { field, .. } if field.is_empty() => {
            ("json (position)", m.starts_with("fuzz:"))
        }
        Error::Json { .. } => (
            "json (field)",
            m.starts_with("fuzz:") && m.contains(": field `"),
        ),
        Error::Invalid { field, .. } => (
            "invalid",
            !field.trim().is_empty() && m.starts_with("field `"),
        ),
        Error::TooLarge { .. } => ("too large", m.starts_with("the scene is too large")),
        Error::Empty => ("no fluid", m.contains("seeds no fluid particle")),
        Error::Unstable { .. } => ("unstable", m.starts_with("the run became unstable")),
        _ => ("other", false),
    }
}

impl Report {
    /// Records a refusal, and a failure where its message is nameless or overlong. A JSON
    /// message must begin `fuzz:LINE:COLUMN: ` with the line and column the error holds.
    fn refuse(&mut self, stage: &str, e: &Error) {
        let m = e.to_string();
        let (k, mut named) = kind(e, &m);
        if let Error::Json { line, column, .. } = e {
            named &= m.starts_with(&format!("fuzz:{line}:{column}: "));
        }
        let n = m.chars().count();
        if !named || n > 1000 {
            let class = if named { "long message" } else { "nameless" };
            self.failures.push((
                class,
                format!("{stage}: {k}, {n} chars: {}", show(&json!(m))),
            ));
        }
        self.refusal = Some(format!("{stage}: {k}"));
    }
    /// A failure where `t0` is over `bound` seconds ago.
    fn time(&mut self, what: &str, t0: Instant, bound: f64) {
        let s = t0.elapsed().as_secs_f64();
        if s > bound {
            self.failures.push((
                "slow",
                format!("{what} took {s:.2} s, {} particles", self.particles),
            ));
        }
    }
}

/// Parses, validates, builds the scene (within MEMORY) and takes three CPU steps.
fn check(text: &str, tx: &mpsc::Sender<&'static str>) -> Report {
    let (mut r, t0) = (Report::default(), Instant::now());
    let case = Case::parse(text, "fuzz").map_err(|e| r.refuse("parse", &e));
    let Ok(case) = case else { return r };
    r.reached = 1;
    if let Err(e) = case.validate() {
        r.refuse("validate", &e);
        return r;
    }
    r.reached = 2;
    let built = Scene::from_case_with_memory(&case, MEMORY)
        .and_then(|s| eisph::cpu::timestep::check_fixed(&s).map(|()| s));
    r.particles = built.as_ref().map_or(0, |s| s.particles.len());
    r.time("parse, validate and scene", t0, BUILD_S);
    let Ok(scene) = built.map_err(|e| r.refuse("scene", &e)) else {
        return r;
    };
    r.reached = 3;
    // CpuSim::new allocates a u32 per cell of a grid over the whole domain
    // (Grid::for_params); past the memory the scene was allowed it may abort the process
    let p = &scene.params;
    let cell = 2.0 * p.h_max * eisph::cpu::CELL_MARGIN;
    let cells: f64 = (0..2)
        .map(|k| ((p.domain_max[k] - p.domain_min[k]) / cell).ceil() + 2.0)
        .product();
    if 4.0 * cells > MEMORY as f64 {
        let gib = 4.0 * cells / (1u64 << 30) as f64;
        let d = format!(
            "{} particles, but CpuSim::new would allocate a grid of {cells:.3e} cells ({gib:.2} GiB), over the {} MiB from_case_with_memory allowed: the grid is not counted",
            r.particles,
            MEMORY >> 20
        );
        r.failures.push(("unbounded grid", d));
        r.skipped = Some("grid over the memory bound");
        return r;
    }
    if r.particles > STEP_PARTICLES {
        r.skipped = Some("too many particles");
        return r;
    }
    let (_, t1) = (tx.send("3 steps"), Instant::now());
    let mut sim = CpuSim::new(scene);
    let steps = (0..3).try_for_each(|_| sim.step(f64::INFINITY).map(drop));
    r.time("3 steps", t1, STEP_S);
    let Ok(()) = steps.map_err(|e| r.refuse("step", &e)) else {
        return r;
    };
    r.reached = 4;
    let pt = &sim.scene.particles;
    let arrays = [
        ("x", &pt.x),
        ("y", &pt.y),
        ("ux", &pt.ux),
        ("uy", &pt.uy),
        ("p", &pt.p),
    ];
    let bad: Vec<String> = (arrays.iter())
        .map(|(name, v)| (name, v.iter().filter(|x| !x.is_finite()).count()))
        .filter(|&(_, n)| n > 0)
        .map(|(name, n)| format!("{n} {name}"))
        .collect();
    if !bad.is_empty() {
        let d = format!(
            "3 steps passed the backend's check with non-finite values: {}",
            bad.join(", ")
        );
        r.failures.push(("silent non-finite", d));
    }
    r
}

/// The last panic on a worker (or on rayon's unnamed threads), with its location.
static PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Keeps the workers' panics off stderr (they are reported with their input); other
/// threads' panics (the test's own assertion) go to the default hook.
fn quiet_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let name = std::thread::current().name().map(str::to_owned);
            if name.as_deref().is_none_or(|n| n.starts_with("fuzz-worker")) {
                *PANIC.lock().unwrap_or_else(|e| e.into_inner()) = Some(info.to_string());
            } else {
                default(info);
            }
        }));
    });
}

/// Runs one input on its own thread, waiting HANG times each stage's bound; Err((class,
/// detail)) on a panic or a hang (whose thread is left running).
fn run_one(text: String) -> Result<Report, (&'static str, String)> {
    let ((tx, rx), (done_tx, done_rx)) = (mpsc::channel(), mpsc::channel());
    *PANIC.lock().unwrap_or_else(|e| e.into_inner()) = None;
    let worker = move || {
        let r = catch_unwind(AssertUnwindSafe(|| check(&text, &tx)));
        let _ = done_tx.send(r.map_err(|e| {
            let payload = e
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| e.downcast_ref::<String>().cloned());
            PANIC
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take()
                .or(payload)
                .unwrap_or_default()
        }));
    };
    std::thread::Builder::new()
        .name("fuzz-worker".into())
        .spawn(worker)
        .expect("a worker thread starts");
    let (mut stage, mut bound, mut since) = ("parse, validate and scene", BUILD_S, Instant::now());
    loop {
        match done_rx.recv_timeout(Duration::from_millis(20)) {
            Ok(r) => return r.map_err(|m| ("panic", m.replace('\n', " "))),
            Err(_) if since.elapsed().as_secs_f64() > HANG * bound => {
                let s = since.elapsed().as_secs_f64();
                return Err((
                    "hang",
                    format!("{stage} still running after {s:.1} s (abandoned)"),
                ));
            }
            Err(_) => {}
        }
        if let Ok(s) = rx.try_recv() {
            (stage, bound, since) = (s, STEP_S, Instant::now());
        }
    }
}

/// Counts over a run, and its failures: (class, "#input case | mutations | detail").
#[derive(Default)]
struct Stats {
    seed: u64,
    tried: usize,
    reached: [usize; 5],
    counts: BTreeMap<String, usize>,
    failures: Vec<(&'static str, String)>,
    hangs: usize,
    /// The three slowest inputs: (seconds, line).
    slowest: Vec<(f64, String)>,
    wall_s: f64,
}

/// Whether a failure (class, line) is one of the KNOWN classes.
fn known(class: &str, line: &str) -> bool {
    KNOWN
        .iter()
        .any(|(c, subs, _)| *c == class && subs.iter().all(|s| line.contains(s)))
}

/// The shipped cases (name, tree), sorted by name, and their short strings (enum names).
fn shipped() -> (Vec<(String, Value)>, Vec<String>) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut cases: Vec<(String, Value)> = (std::fs::read_dir(dir)
        .expect("cases/")
        .filter_map(|e| Some(e.ok()?.path())))
    .filter(|p| p.extension().is_some_and(|x| x == "json"))
    .map(|p| {
        let text = std::fs::read_to_string(&p).expect("a case file");
        (
            p.file_name().unwrap().to_string_lossy().into_owned(),
            serde_json::from_str(&text).expect("JSON"),
        )
    })
    .collect();
    cases.sort_by(|a, b| a.0.cmp(&b.0));
    let mut pool = Vec::new();
    for (_, v) in &cases {
        let mut ptrs = Vec::new();
        pointers(v, String::new(), &mut ptrs);
        pool.extend(
            ptrs.iter()
                .filter_map(|p| Some(v.pointer(p)?.as_str().filter(|s| s.len() <= 40)?.to_owned())),
        );
    }
    pool.sort();
    pool.dedup();
    (cases, pool)
}

/// Fuzzes from `seed` until `stop(inputs tried)`, or MAX_HANGS hangs.
fn fuzz(seed: u64, stop: &dyn Fn(usize) -> bool) -> Stats {
    quiet_panics();
    let (cases, pool) = shipped();
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz");
    let (mut rng, t0) = (Rng(seed), Instant::now());
    let mut s = Stats {
        seed,
        ..Stats::default()
    };
    while !stop(s.tried) && s.hangs < MAX_HANGS {
        let (k, input) = (s.tried, make_input(&mut rng, &cases, &pool));
        s.tried += 1;
        let line =
            |detail: &str| format!("#{k} {} | {} | {detail}", input.case, input.muts.join("; "));
        let t = Instant::now();
        let r = run_one(input.text.clone()).unwrap_or_else(|f| Report {
            failures: vec![f],
            ..Report::default()
        });
        let took = t.elapsed().as_secs_f64();
        s.slowest.push((took, line("")));
        s.slowest.sort_by(|a, b| b.0.total_cmp(&a.0));
        s.slowest.truncate(3);
        for (class, detail) in &r.failures {
            if s.failures.len() < 200 {
                let _ = std::fs::create_dir_all(&out);
                let _ = std::fs::write(out.join(format!("{seed}-{k}.json")), &input.text);
            }
            s.failures.push((class, line(detail)));
            s.hangs += usize::from(*class == "hang");
        }
        (0..=r.reached as usize).for_each(|k| s.reached[k] += 1);
        let refusal = r.refusal.map(|k| format!("refused at {k}"));
        for k in refusal
            .into_iter()
            .chain(r.skipped.map(|k| format!("steps skipped, {k}")))
        {
            *s.counts.entry(k).or_default() += 1;
        }
    }
    s.wall_s = t0.elapsed().as_secs_f64();
    s
}

impl Stats {
    /// Prints the counts, every new failure and three of each known class; returns the
    /// new ones.
    fn report(&self) -> Vec<String> {
        let [_, parsed, valid, built, stepped] = self.reached;
        println!(
            "fuzz: seed {}, {} inputs in {:.1} s",
            self.seed, self.tried, self.wall_s
        );
        println!("  {parsed} parsed, {valid} accepted by validate, {built} scenes built, {stepped} stepped 3 steps");
        self.counts.iter().for_each(|(k, n)| println!("  {k}: {n}"));
        for (t, line) in &self.slowest {
            println!("  slow input, {t:.2} s: {line}");
        }
        if self.hangs >= MAX_HANGS {
            println!("  stopped after {} hangs", self.hangs);
        }
        let (mut new, mut shown) = (Vec::new(), BTreeMap::new());
        for (class, line) in &self.failures {
            if !known(class, line) {
                println!("  NEW [{class}] {line}");
                new.push(format!("[{class}] {line}"));
            } else if *shown.entry(class).and_modify(|n| *n += 1).or_insert(1) <= 3 {
                println!("  known [{class}] {line}");
            }
        }
        shown
            .iter()
            .for_each(|(c, n)| println!("  known [{c}]: {n} inputs"));
        new
    }
}

/// Asserts that a run found no failure outside KNOWN, listing the first 20.
fn assert_no_new(s: &Stats) {
    let new = s.report();
    let first = new.iter().take(20).cloned().collect::<Vec<_>>().join("\n");
    let dir = env!("CARGO_TARGET_TMPDIR");
    assert!(
        new.is_empty(),
        "{} new fuzz failures, seed {} (inputs in {dir}/fuzz), the first 20:\n{first}",
        new.len(),
        s.seed
    );
}

#[test]
fn scene_mutations_never_panic_hang_or_refuse_namelessly() {
    let s = fuzz(CI_SEED, &|n| n >= CI_INPUTS);
    assert!(s.reached[4] > 0, "no mutant reached the steps");
    assert_no_new(&s);
}

#[test]
#[ignore = "long: EISPH_FUZZ_SEED (default the time), EISPH_FUZZ_SECONDS (default 3600)"]
fn fuzz_long() {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
    let seed = var("EISPH_FUZZ_SEED").unwrap_or(now.map_or(1, |d| d.as_nanos() as u64));
    let (seconds, t0) = (
        var("EISPH_FUZZ_SECONDS").unwrap_or(3600) as f64,
        Instant::now(),
    );
    assert_no_new(&fuzz(seed, &|_| t0.elapsed().as_secs_f64() >= seconds));
}

#[test]
#[ignore = "replays the input file EISPH_FUZZ_REPLAY"]
fn fuzz_replay() {
    quiet_panics();
    let path = std::env::var("EISPH_FUZZ_REPLAY").expect("EISPH_FUZZ_REPLAY=FILE");
    let t0 = Instant::now();
    let r = run_one(std::fs::read_to_string(&path).expect("the input file"));
    println!("{path}: {r:?} after {:.2} s", t0.elapsed().as_secs_f64());
}
