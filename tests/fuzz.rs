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

mod common;

use common::mutate::{make_input, pointers, show, Rng};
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
