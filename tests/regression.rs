//! Stored regression answers. Every shipped case (`cases/*.json`) runs a few steps on the
//! CPU path, and its diagnostics rows and a checksum of every particle value are compared
//! bit for bit with the answers stored in `tests/regression/<case>.csv`.
//!
//! A change in any answer must be a deliberate one. To update the answers after a change
//! that alters results on purpose, run
//!
//!     EISPH_BLESS=1 cargo test --release --test regression
//!
//! and say in the commit why each changed answer changed. A new case without an answer
//! fails until it is blessed.

use eisph::cpu::CpuSim;
use eisph::run::{prepare, Backend, Overrides};
use eisph::scene::DEAD;
use eisph::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Steps each case runs, and a row every `EVERY` of them: enough to pass through every
/// stage a case has (sorts, sweeps, inflow refills, the sea's exchange, sink schedules),
/// short enough that the 27 shipped cases take well under a minute together.
const STEPS: usize = 200;
const EVERY: usize = 50;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// FNV-1a over a particle's identity and the bits of every value it carries.
fn particle_hash(scene: &Scene, i: usize) -> u64 {
    let pt = &scene.particles;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(u64::from(pt.id[i]));
    eat(u64::from(pt.kind[i]));
    eat(u64::from(pt.zone[i]));
    for (_, a) in pt.f64_arrays() {
        eat(a[i].to_bits());
    }
    h
}

/// Checksum of the live particles that does not depend on their order in the arrays (a
/// sum of per-particle hashes), so a change of the sort alone does not change it.
fn state_checksum(scene: &Scene) -> u64 {
    (0..scene.particles.len())
        .filter(|&i| scene.particles.kind[i] != DEAD)
        .fold(0u64, |s, i| s.wrapping_add(particle_hash(scene, i)))
}

/// The answer of one case: a CSV of the diagnostics columns and `state_checksum`.
fn answer(case: &Path) -> String {
    let (c, scene) = prepare(case, Overrides::default()).expect("a shipped case is valid");
    // a case that settles before its run (numerics.settle) is answered from its settled start
    let scene = eisph::run::settled(&c, scene).expect("a shipped case settles");
    let mut header = eisph::diagnostics::header(&scene);
    header.push("state_checksum".into());
    let mut out = header.join(",") + "\n";
    let mut sim = CpuSim::new(scene);
    for step in 0..=STEPS {
        if step > 0 {
            sim.step(f64::INFINITY)
                .unwrap_or_else(|e| panic!("{}: step {step}: {e}", case.display()));
        }
        if step % EVERY == 0 {
            let scene = sim.scene().expect("the CPU path's scene");
            let row: Vec<String> = eisph::diagnostics::row(scene)
                .iter()
                .map(|v| format!("{v:e}"))
                .collect();
            let mut line = row.join(",");
            writeln!(line, ",{:016x}", state_checksum(scene)).unwrap();
            out += &line;
        }
    }
    out
}

/// The first difference between a stored answer and a new one, named by row and column.
fn first_difference(stored: &str, new: &str) -> Option<String> {
    let (sl, nl): (Vec<&str>, Vec<&str>) = (stored.lines().collect(), new.lines().collect());
    if sl.first() != nl.first() {
        return Some(format!(
            "the columns differ:\n  stored {}\n  now    {}",
            sl.first().unwrap_or(&""),
            nl.first().unwrap_or(&"")
        ));
    }
    let names: Vec<&str> = nl[0].split(',').collect();
    for (r, (a, b)) in sl.iter().zip(&nl).enumerate().skip(1) {
        for (k, (x, y)) in a.split(',').zip(b.split(',')).enumerate() {
            // compared as written: the exponent form is the shortest that reads back to
            // the same f64, so equal text is equal bits (NaN included)
            if x != y {
                return Some(format!(
                    "row {r}, column {}: stored {x}, now {y}",
                    names.get(k).unwrap_or(&"?")
                ));
            }
        }
    }
    (sl.len() != nl.len()).then(|| format!("{} rows stored, {} now", sl.len(), nl.len()))
}

#[test]
fn every_shipped_case_keeps_its_stored_answer() {
    let bless = std::env::var_os("EISPH_BLESS").is_some();
    let dir = root().join("tests").join("regression");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(root().join("cases"))
        .expect("cases/")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 20, "the shipped cases were not found");
    let mut failures = Vec::new();
    for case in &cases {
        let stem = case.file_stem().unwrap().to_string_lossy().to_string();
        let stored_path = dir.join(format!("{stem}.csv"));
        let t0 = std::time::Instant::now();
        let new = answer(case);
        eprintln!("{stem}: {:.1} s", t0.elapsed().as_secs_f64());
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&stored_path, &new).unwrap();
            continue;
        }
        match std::fs::read_to_string(&stored_path) {
            Err(_) => failures.push(format!(
                "{stem}: no stored answer (EISPH_BLESS=1 stores it)"
            )),
            Ok(stored) => {
                if let Some(d) = first_difference(&stored, &new) {
                    failures.push(format!("{stem}: {d}"));
                }
            }
        }
    }
    // a stored answer whose case is gone is stale
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for e in entries.flatten() {
            let stem = e.path().file_stem().unwrap().to_string_lossy().to_string();
            if !cases
                .iter()
                .any(|c| c.file_stem().unwrap().to_string_lossy() == stem)
            {
                failures.push(format!("{stem}: a stored answer for a case that is gone"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases changed their answers (if on purpose: EISPH_BLESS=1 cargo test \
         --release --test regression, and say why in the commit):\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn a_changed_value_is_caught_and_named() {
    // the comparison itself must be able to fail
    let stored = "step,a,b\n0,1e0,2e0\n10,1.5e0,2e0\n";
    let changed = "step,a,b\n0,1e0,2e0\n10,1.5e0,2.0000000000000004e0\n";
    let d = first_difference(stored, changed).expect("a difference");
    assert!(d.contains("column b") && d.contains("row 2"), "{d}");
    assert!(first_difference(stored, stored).is_none());
    assert!(first_difference(stored, "step,a\n0,1e0\n").is_some());
    assert!(first_difference(stored, "step,a,b\n0,1e0,2e0\n").is_some());
}
