//! A run's output directory and its protection: the lock that keeps a second run out, the
//! place a run writes (the directory, or a staging directory beside an earlier run), and
//! the move of a complete run into place.

use super::io_err;
use super::manifest::earlier_run;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Whether process `pid` runs an eisph program (its program as Linux's /proc shows it),
/// and that program's path.
pub(super) fn eisph_process(pid: u64) -> (bool, Option<PathBuf>) {
    let exe = std::fs::read_link(format!("/proc/{pid}/exe")).ok();
    let eisph = exe
        .as_ref()
        .and_then(|e| e.file_name())
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with("eisph"));
    (eisph, exe)
}

/// `dir` with `suffix` put to its name (`DIR.lock`, `DIR.new`, `DIR.old`).
fn beside(dir: &Path, suffix: &str) -> PathBuf {
    let mut name = dir.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// A lock on a run's output directory, `DIR.lock` beside it (a run writes into a staging
/// directory and renames it, so the lock cannot live inside): a second run or resume into
/// the directory is refused while the first runs. The file holds the owner's process id;
/// a lock whose process is gone or is no eisph (a killed run's) is stale and taken over.
/// Released when dropped.
pub struct DirLock {
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock on `dir`, taking a stale one over; refused while another eisph holds it.
    pub fn take(dir: &Path) -> Result<DirLock> {
        let path = beside(dir, ".lock");
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(io_err(format!("cannot create {}", parent.display())))?;
        }
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    write!(f, "{}", std::process::id())
                        .map_err(io_err(format!("cannot write {}", path.display())))?;
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    refuse_live_owner(dir, &path)?;
                    // stale: its process is gone
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(Error::Io {
                        what: format!("cannot create the lock {}", path.display()),
                        source: e,
                    })
                }
            }
        }
        Err(Error::OutputExists {
            dir: dir.display().to_string(),
            reason: format!("its lock {} could not be taken", path.display()),
        })
    }
}

/// Refuses the lock `path` on `dir` while the process it names, another eisph, runs.
fn refuse_live_owner(dir: &Path, path: &Path) -> Result<()> {
    let owner = std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok());
    if let Some(pid) = owner {
        if pid != std::process::id() as u64 && eisph_process(pid).0 {
            return Err(Error::OutputExists {
                dir: dir.display().to_string(),
                reason: format!(
                    "another eisph (process {pid}) is writing to it now ({} \
                     is its lock)",
                    path.display()
                ),
            });
        }
    }
    Ok(())
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Decides where a run writes: `dir` itself when it is new or empty, or a staging
/// directory beside it when it holds an earlier run that may be replaced.
pub fn claim_output(dir: &Path, case_json: &str, force: bool) -> Result<PathBuf> {
    if !dir.exists() {
        return Ok(dir.to_path_buf());
    }
    if !dir.is_dir() {
        // not a run that --force could replace
        return Err(Error::Invalid {
            field: "--out".into(),
            reason: format!("{} is a file, not a directory", dir.display()),
        });
    }
    let empty = std::fs::read_dir(dir)
        .map_err(io_err(format!("cannot read {}", dir.display())))?
        .next()
        .is_none();
    if empty {
        return Ok(dir.to_path_buf());
    }
    if !force {
        refuse_other_run(dir, case_json)?;
    }
    let staging = beside(dir, ".new");
    if staging.exists() {
        std::fs::remove_dir_all(&staging)
            .map_err(io_err(format!("cannot clear {}", staging.display())))?;
    }
    Ok(staging)
}

/// Refuses a directory (not empty) that holds no eisph run, or the run of another case.
fn refuse_other_run(dir: &Path, case_json: &str) -> Result<()> {
    match earlier_run(dir).map(|(_, c, _)| c) {
        None => Err(Error::OutputExists {
            dir: dir.display().to_string(),
            reason: "it holds files that are not an eisph run".into(),
        }),
        Some(c) if c != case_json => Err(Error::OutputExists {
            dir: dir.display().to_string(),
            reason: "that run had a different case".into(),
        }),
        Some(_) => Ok(()),
    }
}

/// Puts a complete run written beside an earlier one in its place: the earlier run `dir`
/// is moved aside (`DIR.old`), `target` moved to `dir`, and the earlier run removed.
pub(super) fn replace_earlier(dir: &Path, target: &Path) -> Result<()> {
    let old = beside(dir, ".old");
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(io_err(format!("cannot clear {}", old.display())))?;
    }
    if dir.exists() {
        std::fs::rename(dir, &old)
            .map_err(io_err(format!("cannot move {} aside", dir.display())))?;
    }
    std::fs::rename(target, dir).map_err(io_err(format!(
        "cannot move the new run into {}",
        dir.display()
    )))?;
    if old.exists() {
        std::fs::remove_dir_all(&old)
            .map_err(io_err(format!("cannot remove {}", old.display())))?;
    }
    Ok(())
}
