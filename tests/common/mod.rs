//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod gpu;
pub mod mutate;

use eisph::case::Case;
use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim};
use eisph::run::Backend;
use eisph::Scene;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

pub fn case_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

/// `sink_box.json` made a screen deep in fine sand: 0.45 m of water over a 4 cm screen of a
/// quarter of the drag at 0.1 m, K = 1e-3 m/s, dt = 0.027 s (dt lambda = 104 in the sand).
/// The paper's full repulsion's gain is 3.3 in the screen, and the gain cap binds there.
pub fn deep_screen_edits() -> Vec<(&'static str, Value)> {
    use serde_json::json;
    vec![
        ("/domain/max", json!([0.2, 0.5])),
        (
            "/media/0/polygon",
            json!([[0.0, 0.0], [0.2, 0.0], [0.2, 0.5], [0.0, 0.5]]),
        ),
        ("/media/0/conductivity_m_s", json!(1e-3)),
        ("/water/0/box/max", json!([0.2, 0.45])),
        ("/sinks/0/point", json!([0.1, 0.1])),
        ("/sinks/0/rate_m2_s", json!(1e-5)),
        (
            "/sinks/0/screen",
            json!({ "length_m": 0.04, "drag_factor": 0.25 }),
        ),
        ("/numerics/dt", json!({ "fixed_s": 0.027 })),
    ]
}

/// `hydrostatic_free.json` made 0.4 m wide at dx = 10 mm with one Jacobi sweep a step:
/// open water whose step open water's pressure-lag limit sets (1.1e-3 s, 0.31 of the
/// open-water limit's), its width holding the worst wave for the lag.
pub fn wide_open_water_edits() -> Vec<(&'static str, Value)> {
    use serde_json::json;
    vec![
        ("/domain/max", json!([0.4, 0.15])),
        ("/water/0/box/max", json!([0.4, 0.1])),
        ("/numerics/dx_m", json!(0.01)),
        ("/numerics/pressure_sweeps", json!(1)),
    ]
}

/// The pressure-lag limit's step of a scene with an adaptive step, at its water's depth now.
pub fn lag_step(scene: &Scene) -> f64 {
    let eisph::case::TimeStep::Adaptive(f) = scene.params.dt else {
        panic!("the case's step is adaptive")
    };
    eisph::limits::open_lag_dt(&scene.params, &f, eisph::limits::water_depth(scene))
}

/// The inflows of `sink_box.json` drawn down and fed from its left side: a head-dependent
/// zone whose speed follows the head at two probes inside the box.
pub fn head_dependent_side_zone() -> Value {
    serde_json::json!([{ "name": "side", "segment": [[0.032, 0.008], [0.032, 0.12]],
        "thickness_m": 0.032, "velocity_m_s": [1e-6, 0.0], "salinity": 0.0,
        "pressure": { "hydrostatic": { "level_m": 0.12 } },
        "head_dependent": { "conductance_m2_s": 5e-4, "length_m": 0.1, "thickness_m": 0.01,
            "boundary_head_m": 0.12, "probes": [[0.1, 0.06], [0.15, 0.06]] } }])
}

/// Loads a case from cases/ with edits applied at JSON pointers ("/numerics/dt").
pub fn case_with(name: &str, edits: &[(&str, Value)]) -> Case {
    let text = std::fs::read_to_string(case_path(name)).expect("case file");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    for (ptr, val) in edits {
        let (parent, key) = ptr.rsplit_once('/').expect("pointer");
        let obj = if parent.is_empty() {
            &mut v
        } else {
            v.pointer_mut(parent)
                .unwrap_or_else(|| panic!("no {parent}"))
        };
        match obj {
            Value::Object(m) => {
                m.insert(key.to_string(), val.clone());
            }
            Value::Array(a) => {
                a[key.parse::<usize>().expect("index")] = val.clone();
            }
            _ => panic!("cannot edit {ptr}"),
        }
    }
    let case = Case::parse(&v.to_string(), name).expect("parse");
    case.validate().expect("valid");
    case
}

/// Relative L2 error of the pressure against rho g (surface - y), the surface of each
/// column being the highest particle within one spacing in x plus half a row spacing
/// (where the lattice's water ends and where the initial p = 0 was put).
pub fn hydrostatic_error(scene: &eisph::Scene) -> f64 {
    let pt = &scene.particles;
    let g = scene.params.g_abs;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..pt.len() {
        if pt.kind[i] != eisph::scene::FLUID {
            continue;
        }
        let s = (pt.vp[i] / pt.eps[i]).sqrt();
        let top = (0..pt.len())
            .filter(|&j| pt.kind[j] == eisph::scene::FLUID && (pt.x[j] - pt.x[i]).abs() < s)
            .map(|j| pt.y[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let expect = pt.rho[i] * g * (top + 0.5 * s - pt.y[i]);
        num += (pt.p[i] - expect).powi(2);
        den += expect * expect;
    }
    (num / den).sqrt()
}

/// The scene on the CPU path, and on the GPU path when there is an adapter (sized for a run
/// to `end` s).
pub fn backends(test: &str, case: &Case, end: f64) -> Vec<Box<dyn Backend>> {
    let scene = Scene::from_case(case).unwrap();
    let mut out: Vec<Box<dyn Backend>> = vec![Box::new(CpuSim::new(scene.clone()))];
    if let Some(ctx) = for_test(test) {
        out.push(Box::new(GpuSim::new(ctx, scene, end).unwrap()));
    }
    out
}

/// The eisph binary of this build.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_eisph"))
}

/// `hydrostatic_porous.json` as a JSON tree: the scene the command-line tests edit.
pub fn base() -> Value {
    serde_json::from_str(&std::fs::read_to_string(case_path("hydrostatic_porous.json")).unwrap())
        .unwrap()
}

/// `v` with the value at the JSON pointer `ptr` set to `val` (an object's field added or
/// replaced, an array's element replaced).
pub fn edit(mut v: Value, ptr: &str, val: Value) -> Value {
    let (parent, key) = ptr.rsplit_once('/').unwrap();
    let obj = if parent.is_empty() {
        &mut v
    } else {
        v.pointer_mut(parent).unwrap()
    };
    match obj {
        Value::Object(m) => {
            m.insert(key.into(), val);
        }
        Value::Array(a) => a[key.parse::<usize>().unwrap()] = val,
        _ => panic!(),
    }
    v
}

/// Writes `text` to `dir/case.json` and runs it quietly (with `extra`) into `dir/out`: the
/// command's output, and `dir/out`.
pub fn run_case(dir: &Path, text: &str, extra: &[&str]) -> (Output, PathBuf) {
    let file = dir.join("case.json");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let mut cmd = bin();
    cmd.arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .args(extra);
    (cmd.output().unwrap(), out)
}

/// An empty scratch directory for one test (`prefix` names the test file).
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("eisph-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `hydrostatic_porous.json` made a confined aquifer: the box 0.2 m x 0.1 m, the sand and
/// the water filling it, the top wall closed (no-slip).
pub fn confined_box_edits() -> Vec<(&'static str, Value)> {
    use serde_json::json;
    vec![
        ("/domain/max", json!([0.2, 0.1])),
        (
            "/media/0/polygon",
            json!([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]]),
        ),
        ("/water/0/box/max", json!([0.2, 0.1])),
        ("/walls/top", json!("no_slip")),
    ]
}
