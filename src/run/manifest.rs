//! A run's manifest, `eisph-run.json`: the case as run, the backend, and a status of
//! running, complete or failed.

use crate::case::Case;
use crate::error::Result;
use crate::output::write_atomic;
use std::path::Path;

/// The manifest's file name in a run's directory.
pub(super) const MANIFEST: &str = "eisph-run.json";

/// The status, the case (as compact JSON; serde_json's float_roundtrip reads every number
/// back to the bits it was written from) and the backend of the run whose manifest `dir`
/// holds. The case is read as a case and written again, so that a run made before a field
/// with a default was added compares as the case with that default.
pub(super) fn earlier_run(dir: &Path) -> Option<(String, String, String)> {
    let manifest = std::fs::read_to_string(dir.join(MANIFEST)).ok()?;
    let v = serde_json::from_str::<serde_json::Value>(&manifest).ok()?;
    let status = v.get("status")?.as_str()?.to_string();
    let backend = v.get("backend").and_then(|b| b.as_str()).unwrap_or("");
    let case = v.get("case")?;
    let case = serde_json::from_value::<Case>(case.clone())
        .ok()
        .and_then(|c| serde_json::to_value(c).ok())
        .map_or_else(|| case.to_string(), |c| c.to_string());
    Some((status, case, backend.to_string()))
}

/// The backend of the complete run of exactly this case that `dir` holds, if it holds
/// one (the sweep reuses it).
pub fn completed(dir: &Path, case: &Case) -> Option<String> {
    let case_json = serde_json::to_value(case)
        .expect("a case serialises")
        .to_string();
    match earlier_run(dir) {
        Some((status, c, backend)) if status == "complete" && c == case_json => Some(backend),
        _ => None,
    }
}

/// The manifest of the run in `dir`, what stays the same between its writes; `replaces`,
/// the run directory that a run written beside it (`DIR.new`) replaces when it completes.
pub(super) struct Manifest<'a> {
    pub dir: &'a Path,
    pub case: &'a Case,
    pub backend: &'a str,
    pub replaces: Option<&'a Path>,
}

impl Manifest<'_> {
    /// Writes the manifest with a status, its message, and the steps and wall time so far.
    pub fn write(&self, status: &str, message: &str, steps: u64, wall: f64) -> Result<()> {
        let mut v = serde_json::json!({
            "program": concat!("eisph ", env!("CARGO_PKG_VERSION")),
            "status": status,
            "pid": std::process::id(),
            "message": message,
            "backend": self.backend,
            "steps": steps,
            "wall_s": wall,
            "case": serde_json::to_value(self.case).expect("a case serialises"),
        });
        if let Some(d) = self.replaces {
            v["replaces"] = serde_json::json!(d.display().to_string());
        }
        write_atomic(
            &self.dir.join(MANIFEST),
            serde_json::to_string_pretty(&v).expect("json").as_bytes(),
        )
    }
}
