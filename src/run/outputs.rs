//! What a run writes at an output time: a row of diagnostics.csv, the VTK file and the
//! .pvd series, the pictures and the checkpoint; and the check of the wells' screens that
//! follows each output.

use super::Backend;
use crate::case::Case;
use crate::checkpoint::Checkpoint;
use crate::diagnostics;
use crate::error::{Error, Result};
use crate::output::{csv::CsvSeries, png, vtk};
use crate::scene::Scene;
use std::path::Path;

/// A run's outputs in its directory `dir`: diagnostics.csv and the .pvd series' frames so
/// far, and the backend's name for its checkpoints.
pub(super) struct Outputs<'a> {
    case: &'a Case,
    dir: &'a Path,
    backend: &'a str,
    csv: CsvSeries,
    frames: Vec<(f64, String)>,
}

impl<'a> Outputs<'a> {
    /// A new run's outputs: diagnostics.csv with the header of `scene`'s columns.
    pub fn new(case: &'a Case, dir: &'a Path, backend: &'a str, scene: &Scene) -> Outputs<'a> {
        let header = diagnostics::header(scene);
        Outputs {
            case,
            dir,
            backend,
            csv: CsvSeries::new(dir.join("diagnostics.csv"), &header),
            frames: Vec::new(),
        }
    }

    /// A resumed run's outputs, going on with the diagnostics.csv (and its columns) and
    /// the .pvd series up to its checkpoint.
    pub fn resumed(
        case: &'a Case,
        dir: &'a Path,
        backend: &'a str,
        csv: String,
        columns: Option<Vec<Option<usize>>>,
        frames: Vec<(f64, String)>,
    ) -> Outputs<'a> {
        Outputs {
            case,
            dir,
            backend,
            csv: CsvSeries::with_text(dir.join("diagnostics.csv"), csv, columns),
            frames,
        }
    }

    /// Output k at the backend's state, unless it is `written` already (a resumed run's
    /// first): the outputs, the screens' check and, where the case asks for it, the
    /// checkpoint, with the steps before it and the wall time `wall_s` tells after the
    /// outputs. Returns the fluid particles.
    pub fn at(
        &mut self,
        backend: &mut dyn Backend,
        k: u64,
        written: bool,
        steps: u64,
        wall_s: impl FnOnce() -> f64,
    ) -> Result<usize> {
        // the sort's state is copied only for a checkpoint this output writes
        let sort = if self.case.outputs.checkpoint && !written {
            backend.sort_state()
        } else {
            None
        };
        let scene = backend.scene()?;
        let particles = scene.fluid_count();
        if !written {
            self.write(scene, k)?;
            screens_submerged(self.case, scene)?;
            if self.case.outputs.checkpoint {
                Checkpoint::of(
                    self.case,
                    self.backend,
                    k,
                    steps,
                    wall_s(),
                    &self.frames,
                    scene,
                    sort,
                )
                .write(self.dir)?;
            }
        }
        Ok(particles)
    }

    /// The outputs at output time k: a row of diagnostics.csv, the VTK file and the .pvd
    /// series, the pictures.
    fn write(&mut self, scene: &Scene, k: u64) -> Result<()> {
        let (case, dir) = (self.case, self.dir);
        self.csv.push(&diagnostics::row(scene))?;
        if case.outputs.vtk {
            let f = format!("particles_{k:04}.vtp");
            vtk::write_vtp(&dir.join(&f), scene)?;
            self.frames.push((scene.state.time, f));
            vtk::write_pvd(&dir.join("particles.pvd"), &self.frames)?;
        }
        if case.outputs.png {
            let w = case.outputs.png_width_px;
            png::write_pressure(&dir.join(format!("pressure_{k:04}.png")), scene, w)?;
            png::write_salinity(&dir.join(format!("salinity_{k:04}.png")), scene, w)?;
        }
        Ok(())
    }
}

/// At each output, after it is written: a well screen's step limits assume it under water
/// (the porous water-table limit leaves it out, and a surfaced screen would need that limit
/// at its own K, 1/f times the medium's), so a water table fallen into a screen stops the
/// run, naming it.
fn screens_submerged(case: &Case, scene: &Scene) -> Result<()> {
    for (k, m) in scene.materials.screens() {
        let sk = &case.sinks[k];
        let table = diagnostics::water_table(scene, sk.point[0]);
        if table < m.bbox[3] {
            return Err(Error::Unstable {
                time: scene.state.time,
                step: scene.state.step,
                reason: format!(
                    "the water table at sinks[{k}] ('{}') fell to {table:.4} m, into its well \
                     screen (top {:.4} m), whose step limits assume it under water; place the \
                     screen deeper or make it shorter",
                    sk.name, m.bbox[3]
                ),
            });
        }
    }
    Ok(())
}
