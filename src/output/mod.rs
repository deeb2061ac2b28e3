//! What a run writes: diagnostics.csv, VTK particle files with a .pvd series, and PNG
//! pictures. Every file is written to a temporary name and renamed, so a crash never
//! leaves a torn file.

pub mod csv;
pub mod png;
pub mod vtk;

use crate::error::{Error, Result};
use std::path::Path;

/// Writes bytes to `path` through `path.partial` and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| Error::Io {
        what: format!("cannot write {}", tmp.display()),
        source: e,
    })?;
    std::fs::rename(&tmp, path).map_err(|e| Error::Io {
        what: format!("cannot rename {} to {}", tmp.display(), path.display()),
        source: e,
    })
}
