//! Checkpoints: at each output time a run writes `checkpoint.json`, the state it needs to
//! go on from there, so that `eisph resume DIR` continues a run that was stopped (a killed
//! process, a machine shut down) or extends a complete one to a later end time.
//!
//! The file holds the particles and every budget of the scene in f64 (serde_json's
//! float_roundtrip reads each number back to its bits), the run's place in its output
//! series, and on the CPU path the state of the last sort (the positions, hb and kinds the
//! neighbour candidates were built at): with it the resumed CPU run takes the steps the
//! uninterrupted run takes, bit for bit. A GPU run's checkpoint holds its f32 state read
//! back; it resumes on either path.

use crate::case::Case;
use crate::error::{Error, Result};
use crate::scene::{Particles, RunState, Scene};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The checkpoint's file in a run's directory.
pub const FILE: &str = "checkpoint.json";

/// The format this program writes and reads.
const FORMAT: u32 = 1;

pub use crate::backend::SortState;

/// What of a scene changes as it runs: its particles and its run state (the rest is
/// rebuilt from the case). The run state's fields sit beside the particles in the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SceneState {
    pub particles: Particles,
    #[serde(flatten)]
    pub state: RunState,
}

impl SceneState {
    /// The first value of the state that is not finite, named.
    fn not_finite(&self) -> Option<String> {
        let p = &self.particles;
        let arrays = p.f64_arrays();
        for (name, v) in arrays {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Some(format!("the {name} of particle {} (id {})", i, p.id[i]));
            }
        }
        self.state
            .scalars()
            .into_iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(n, _)| n.to_string())
    }

    pub fn of(s: &Scene) -> SceneState {
        SceneState {
            particles: s.particles.clone(),
            state: s.state.clone(),
        }
    }

    /// Puts this state into `scene`, the case's scene as seeded; fails, naming what does
    /// not fit, where the state is not of this case.
    pub fn restore(self, scene: &mut Scene) -> std::result::Result<(), String> {
        let (p, st, now) = (&self.particles, &self.state, &scene.state);
        let n = p.x.len();
        let lens = p.f64_arrays().map(|(_, v)| v.len()).into_iter().chain([
            p.kind.len(),
            p.zone.len(),
            p.id.len(),
        ]);
        if lens.into_iter().any(|l| l != n) {
            return Err("its particle arrays differ in length".into());
        }
        if st.sinks.len() != now.sinks.len() {
            return Err(format!(
                "it has {} sinks and the case {}",
                st.sinks.len(),
                now.sinks.len()
            ));
        }
        if st.deletion_hold.len() != now.deletion_hold.len()
            || st.deletion_open.len() != scene.deletions.len()
            || st
                .deletion_hold
                .iter()
                .zip(&now.deletion_hold)
                .any(|(a, b)| a.is_some() != b.is_some())
        {
            return Err("its deletion zones are not the case's".into());
        }
        if let Some(i) = p.kind.iter().position(|&k| k > crate::scene::DEAD) {
            return Err(format!(
                "particle {i} is of kind {}, no kind there is",
                p.kind[i]
            ));
        }
        let zones = scene.zones.len() as u32;
        if let Some(z) = (0..n)
            .filter(|&i| p.kind[i] == crate::scene::INFLOW)
            .map(|i| p.zone[i])
            .find(|&z| z >= zones)
        {
            return Err(format!(
                "a particle of inflow zone {z}, and the case has {zones}"
            ));
        }
        if !(st.time.is_finite() && p.x.iter().chain(&p.y).all(|v| v.is_finite())) {
            return Err("its time or a position is not a number".into());
        }
        let levels = match st.zone_levels.len() {
            0 => now.zone_levels.clone(),
            l if l == now.zone_levels.len() => st.zone_levels.clone(),
            l => {
                return Err(format!(
                    "it holds the levels of {l} inflow zones, and the case has {}",
                    now.zone_levels.len()
                ))
            }
        };
        scene.particles = self.particles;
        scene.state = self.state;
        scene.state.zone_levels = levels;
        Ok(())
    }
}

/// A checkpoint: the run's place in its output series and the state there.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: u32,
    pub program: String,
    /// The case as run (its end time may be extended on resume).
    pub case: serde_json::Value,
    /// The backend that wrote it.
    pub backend: String,
    /// The output (row of diagnostics.csv, counted from 0) written at this state.
    pub output: u64,
    /// Steps and wall time of the run up to here, over all its sessions.
    pub steps: u64,
    pub wall_s: f64,
    /// The .pvd series so far: (time, file).
    pub frames: Vec<(f64, String)>,
    pub scene: SceneState,
    pub sort: Option<SortState>,
}

impl Checkpoint {
    /// Writes the checkpoint into `dir` (through a temporary name and a rename). A state
    /// with a value that is not a number (JSON would write it as null, which no resume
    /// reads) is refused, and the last checkpoint is kept.
    pub fn write(&self, dir: &Path) -> Result<()> {
        if let Some(what) = self.scene.not_finite() {
            return Err(Error::Unstable {
                time: self.scene.state.time,
                step: self.scene.state.step,
                reason: format!(
                    "{what} is not a number, so no checkpoint was written (the last one is kept)"
                ),
            });
        }
        let text = serde_json::to_string(self).map_err(|e| Error::Invalid {
            field: "checkpoint".into(),
            reason: format!("the state does not serialise ({e})"),
        })?;
        crate::output::write_atomic(&dir.join(FILE), text.as_bytes())
    }

    /// Reads the checkpoint of the run in `dir`.
    pub fn read(dir: &Path) -> Result<Checkpoint> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => resume_err(
                dir,
                format!(
                    "it holds no {FILE} (the run wrote none: outputs.checkpoint was false, or it \
                     stopped before its first output)"
                ),
            ),
            _ => Error::Io {
                what: format!("cannot read {}", path.display()),
                source: e,
            },
        })?;
        let ck: Checkpoint = serde_json::from_str(&text).map_err(|e| {
            resume_err(
                dir,
                format!("{FILE} is not a checkpoint this program reads ({e})"),
            )
        })?;
        if ck.format != FORMAT {
            return Err(resume_err(
                dir,
                format!(
                    "{FILE} is of format {} ({}), and this program reads format {FORMAT}",
                    ck.format, ck.program
                ),
            ));
        }
        Ok(ck)
    }

    /// The checkpoint of `scene` at output `output` of `case`.
    #[allow(clippy::too_many_arguments)]
    pub fn of(
        case: &Case,
        backend: &str,
        output: u64,
        steps: u64,
        wall_s: f64,
        frames: &[(f64, String)],
        scene: &Scene,
        sort: Option<SortState>,
    ) -> Checkpoint {
        Checkpoint {
            format: FORMAT,
            program: concat!("eisph ", env!("CARGO_PKG_VERSION")).into(),
            case: serde_json::to_value(case).expect("a case serialises"),
            backend: backend.into(),
            output,
            steps,
            wall_s,
            frames: frames.to_vec(),
            scene: SceneState::of(scene),
            sort,
        }
    }
}

/// The error of a resume that cannot go on, naming the directory.
pub fn resume_err(dir: &Path, reason: String) -> Error {
    Error::Resume {
        dir: dir.display().to_string(),
        reason,
    }
}
