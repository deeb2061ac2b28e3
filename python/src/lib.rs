//! The Python face of eisph: the compiled module `eisph._eisph`, which the pure-Python
//! package `eisph` (python/eisph/__init__.py) wraps. It binds to the library's case, scene
//! and run layers, not to the command line: a scene is checked by the same validation,
//! with the same messages, and a run is the command line's run.
//!
//! Scenes cross the boundary as JSON text. Runs release the GIL; their progress callback
//! takes it again after each batch of steps, and so does the check for Ctrl-C, which
//! stops the run at that point with its outputs and last checkpoint kept.

use eisph::run::backend::Choice;
use eisph::run::{Backend, Flow, Progress};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileExistsError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};

create_exception!(_eisph, EisphError, PyException, "An eisph run failed.");
create_exception!(
    _eisph,
    UnstableError,
    EisphError,
    "A run became unstable; its outputs before that point are kept."
);
create_exception!(
    _eisph,
    ResumeError,
    EisphError,
    "A run cannot be resumed; the message says why."
);
create_exception!(_eisph, GpuError, EisphError, "The GPU path could not run.");

/// The Python exception for a library error: a bad scene is a ValueError whose `field`
/// names the field (empty where the error is the whole file's).
fn to_py(py: Python<'_>, e: eisph::Error) -> PyErr {
    use eisph::Error as E;
    let msg = e.to_string();
    let (err, field) = match &e {
        E::Invalid { field, .. } | E::Json { field, .. } => {
            (PyValueError::new_err(msg), Some(field.clone()))
        }
        E::TooLarge { .. } | E::Empty => (PyValueError::new_err(msg), Some(String::new())),
        E::Io { .. } => (PyOSError::new_err(msg), None),
        E::OutputExists { .. } => (PyFileExistsError::new_err(msg), None),
        E::Unstable { .. } => (UnstableError::new_err(msg), None),
        E::Resume { .. } => (ResumeError::new_err(msg), None),
        E::Gpu(_) => (GpuError::new_err(msg), None),
        E::Stopped { .. } => (EisphError::new_err(msg), None),
    };
    if let Some(f) = field {
        // an attribute on the instance; a failure to set it leaves the message
        let _ = err.value(py).setattr("field", f);
    }
    err
}

/// Parses and validates a scene's JSON text (`origin` names it in messages) and returns
/// the case as the library reads it, every default filled in, as JSON text.
#[pyfunction]
fn load(py: Python<'_>, text: &str, origin: &str) -> PyResult<String> {
    let case = eisph::Case::parse(text, origin).map_err(|e| to_py(py, e))?;
    case.validate().map_err(|e| to_py(py, e))?;
    Ok(serde_json::to_string(&case).expect("a case serialises"))
}

/// A validated case from its JSON text (as `load` returns it).
fn case_of(py: Python<'_>, case_json: &str) -> PyResult<eisph::Case> {
    let case = eisph::Case::parse(case_json, "<scene>").map_err(|e| to_py(py, e))?;
    case.validate().map_err(|e| to_py(py, e))?;
    Ok(case)
}

/// What a scene holds once seeded, without running it: its particles, spacing, water
/// depth, and the step's limits (each limit's name and dt in s; the first step's dt).
#[pyfunction]
fn facts<'py>(py: Python<'py>, case_json: &str) -> PyResult<Bound<'py, PyDict>> {
    let case = case_of(py, case_json)?;
    let scene = py
        .allow_threads(|| eisph::run::seed(&case))
        .map_err(|e| to_py(py, e))?;
    let p = &scene.params;
    let d = PyDict::new(py);
    d.set_item("name", &scene.name)?;
    d.set_item("particles", scene.particles.len())?;
    d.set_item("fluid_particles", scene.fluid_count())?;
    d.set_item(
        "inflow_particles",
        scene.particles.len() - scene.fluid_count(),
    )?;
    d.set_item("dx_m", p.dx)?;
    d.set_item("smoothing_length_max_m", p.h_max)?;
    d.set_item("water_depth_m", p.water_depth)?;
    d.set_item("confined", p.confined)?;
    d.set_item("has_salt", p.has_salt)?;
    d.set_item("fluid_volume_m2", scene.fluid_volume())?;
    d.set_item("first_dt_s", eisph::limits::dt(&scene))?;
    let limits = PyList::empty(py);
    if let eisph::case::TimeStep::Adaptive(f) = p.dt {
        let depth = eisph::limits::water_depth(&scene);
        for l in eisph::limits::static_limits(p, &scene.materials, &f, depth) {
            limits.append((l.name, l.dt))?;
        }
    }
    d.set_item("step_limits", limits)?;
    let notes = PyList::empty(py);
    for n in scene.notes() {
        notes.append(n)?;
    }
    d.set_item("notes", notes)?;
    Ok(d)
}

/// Writes a line to Python's sys.stderr (a notebook shows it, unlike the process's).
fn note(line: &str) {
    Python::with_gil(|py| {
        let _ = py
            .import("sys")
            .and_then(|sys| sys.getattr("stderr"))
            .and_then(|err| err.call_method1("write", (format!("{line}\n"),)));
    });
}

/// After each batch of steps, with the GIL: Ctrl-C (Python's pending signals), then the
/// callback with the progress as a dict. A raised exception, or a callback that returns
/// False, stops the run; the exception is kept for the caller to raise.
fn report(callback: Option<&Py<PyAny>>, p: &Progress, raised: &mut Option<PyErr>) -> Flow {
    Python::with_gil(|py| {
        if let Err(e) = py.check_signals() {
            *raised = Some(e);
            return Flow::Break(());
        }
        let Some(cb) = callback else {
            return Flow::Continue(());
        };
        let d = PyDict::new(py);
        let items = [
            ("time_s", p.time),
            ("start_s", p.start),
            ("end_s", p.end),
            ("steps_per_s", p.steps_per_s),
        ];
        for (k, v) in items {
            let _ = d.set_item(k, v);
        }
        let _ = d.set_item("steps", p.steps);
        let _ = d.set_item("particles", p.particles);
        match cb.call1(py, (d,)) {
            Err(e) => {
                *raised = Some(e);
                Flow::Break(())
            }
            Ok(v) if is_false(v.bind(py)) => Flow::Break(()),
            Ok(_) => Flow::Continue(()),
        }
    })
}

/// Whether a callback's answer is the bool False (None and anything else go on).
fn is_false(v: &Bound<'_, PyAny>) -> bool {
    v.downcast::<pyo3::types::PyBool>()
        .is_ok_and(|b| !b.is_true())
}

/// The result of a run for Python: its summary, or how it stopped.
fn outcome<'py>(
    py: Python<'py>,
    result: eisph::Result<eisph::run::Summary>,
    raised: Option<PyErr>,
    dir: &Path,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match result {
        Ok(s) => {
            d.set_item("status", "complete")?;
            d.set_item("dir", s.dir.display().to_string())?;
            d.set_item("steps", s.steps)?;
            d.set_item("wall_s", s.wall_s)?;
            d.set_item("particles", s.particles)?;
            d.set_item("backend", s.backend)?;
            Ok(d)
        }
        Err(eisph::Error::Stopped { time }) => {
            let e = eisph::Error::Stopped { time };
            note(&format!("{e}: eisph.resume(\"{}\") goes on", dir.display()));
            if let Some(err) = raised {
                return Err(err);
            }
            d.set_item("status", "stopped")?;
            d.set_item("dir", dir.display().to_string())?;
            d.set_item("time_s", time)?;
            Ok(d)
        }
        Err(e) => Err(to_py(py, e)),
    }
}

/// Parses a backend name.
fn choice(py: Python<'_>, backend: &str) -> PyResult<Choice> {
    backend.parse().map_err(|e| to_py(py, e))
}

/// Runs a scene (its JSON text, as `load` returns it) into `out`, as `eisph run` does.
#[pyfunction]
#[pyo3(signature = (case_json, out, backend="auto", force=false, progress=None))]
fn run<'py>(
    py: Python<'py>,
    case_json: &str,
    out: PathBuf,
    backend: &str,
    force: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let case = case_of(py, case_json)?;
    let choice = choice(py, backend)?;
    let mut raised = None;
    let result = py.allow_threads(|| {
        // a case that settles before its run (numerics.settle) settles here, as `eisph run`
        let scene = eisph::run::settled(&case, eisph::run::seed(&case)?)?;
        for n in scene.notes() {
            note(&n);
        }
        let end = case.run.end_time_s;
        let mut b: Box<dyn Backend> =
            eisph::run::backend::make(choice, scene, None, end, &mut |s| note(s))?;
        eisph::run::run(&case, b.as_mut(), &out, force, &mut |p| {
            report(progress.as_ref(), &p, &mut raised)
        })
    });
    outcome(py, result, raised, &out)
}

/// Goes on with the run in `dir` from its last checkpoint (to `end_time` where given), as
/// `eisph resume` does.
#[pyfunction]
#[pyo3(signature = (dir, backend="auto", end_time=None, progress=None))]
fn resume<'py>(
    py: Python<'py>,
    dir: PathBuf,
    backend: &str,
    end_time: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let choice = choice(py, backend)?;
    let mut raised = None;
    let result = py.allow_threads(|| {
        let (r, (scene, sort)) = eisph::run::prepare_resume(&dir, end_time)?;
        if let Some(n) = &r.note {
            note(&format!("note: {n}"));
        }
        let end = r.case.run.end_time_s;
        let mut b = eisph::run::backend::make(choice, scene, sort, end, &mut |s| note(s))?;
        eisph::run::resume(&r, b.as_mut(), &mut |p| {
            report(progress.as_ref(), &p, &mut raised)
        })
    });
    outcome(py, result, raised, &dir)
}

#[pymodule]
fn _eisph(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(facts, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    let py = m.py();
    m.add("EisphError", py.get_type::<EisphError>())?;
    m.add("UnstableError", py.get_type::<UnstableError>())?;
    m.add("ResumeError", py.get_type::<ResumeError>())?;
    m.add("GpuError", py.get_type::<GpuError>())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
