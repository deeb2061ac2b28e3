//! The scene file: its JSON schema (serde, unknown fields rejected) and its validation.
//!
//! Every field is documented with its unit in `docs/scene-format.md`. Parsing goes through
//! `serde_path_to_error`, so that a wrong type or an unknown field is reported with the
//! path of the field (`numerics.dx_m`) as well as the line and column.

mod checks;
mod diagnostics;
mod inflow;
mod media;
mod numerics;
mod sea;
mod sinks;
mod water;

pub use checks::MAX_HELD_DELETIONS;
pub use diagnostics::Diagnostic;
pub use inflow::{Deletion, HeadDependent, Inflow, InflowPressure};
pub use media::{Dispersivity, Fluid, FluidRef, Fluids, Medium};
pub use numerics::{
    AdaptiveDt, DispersionForm, Drag, FreeSurface, NegativePressure, Numerics, PressureGradient,
    SaltWeight, Settle, TimeStep,
};
pub use sea::{Sea, SeaFace, Side};
pub use sinks::{Sink, SinkMethod, WellScreen};
pub use water::{BoxShape, WaterRegion};

use crate::error::{Error, Result};
use crate::geometry::point_in_polygon;
use checks::{bad, finite, positive, MAX_OUTPUTS, MAX_STEPS};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One scene, as read from `cases/*.json`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// A short name, used in output headers.
    pub name: String,
    /// Free text for the reader of the case file.
    #[serde(default)]
    pub description: String,
    pub domain: Domain,
    /// Gravitational acceleration (m/s^2), usually `[0, -9.81]`.
    pub gravity: [f64; 2],
    pub fluids: Fluids,
    /// Porous media. Where media overlap, the first listed wins. Outside every medium the
    /// water is open (porosity 1, no drag).
    #[serde(default)]
    pub media: Vec<Medium>,
    /// Initial water: the particles are seeded in these regions.
    pub water: Vec<WaterRegion>,
    pub walls: Walls,
    #[serde(default)]
    pub inflows: Vec<Inflow>,
    #[serde(default)]
    pub deletions: Vec<Deletion>,
    /// Point sinks (pumping wells), section 2.3 of the paper.
    #[serde(default)]
    pub sinks: Vec<Sink>,
    /// A sea behind one side wall, exchanging water with the aquifer (optional).
    #[serde(default)]
    pub sea: Option<Sea>,
    pub numerics: Numerics,
    pub run: Run,
    #[serde(default)]
    pub outputs: Outputs,
    #[serde(default)]
    pub diagnostics: Vec<Diagnostic>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner (m).
    pub min: [f64; 2],
    /// Upper-right corner (m).
    pub max: [f64; 2],
}

impl Domain {
    pub fn contains(&self, p: [f64; 2], tol: f64) -> bool {
        p[0] >= self.min[0] - tol
            && p[0] <= self.max[0] + tol
            && p[1] >= self.min[1] - tol
            && p[1] <= self.max[1] + tol
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    NoSlip,
    FreeSlip,
    /// No wall: particles may leave (they are then counted as lost).
    Open,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    pub left: WallKind,
    pub right: WallKind,
    pub bottom: WallKind,
    pub top: WallKind,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    #[serde(default)]
    pub start_time_s: f64,
    pub end_time_s: f64,
    pub output_every_s: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// VTK particle files and a .pvd series. Default true.
    #[serde(default = "d_true")]
    pub vtk: bool,
    /// PNG pictures of pressure and salinity. Default true.
    #[serde(default = "d_true")]
    pub png: bool,
    /// Width of the PNG pictures (px). Default 640.
    #[serde(default = "d_png_w")]
    pub png_width_px: u32,
    /// A checkpoint (checkpoint.json) at each output time, from which `eisph resume`
    /// goes on. Default true.
    #[serde(default = "d_true")]
    pub checkpoint: bool,
}

fn d_true() -> bool {
    true
}
fn d_png_w() -> u32 {
    640
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            vtk: true,
            png: true,
            png_width_px: d_png_w(),
            checkpoint: true,
        }
    }
}

impl Case {
    /// Reads and validates a case file.
    pub fn load(path: &Path) -> Result<Case> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            what: format!("cannot read case file {}", path.display()),
            source: e,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            // where the first byte that is not UTF-8 stands, as a line and column
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            let column = 1 + good.iter().rev().take_while(|&&b| b != b'\n').count();
            Error::Json {
                file: path.display().to_string(),
                field: String::new(),
                line,
                column,
                message: "the file is not UTF-8 text here".into(),
            }
        })?;
        let case = Case::parse(&text, &path.display().to_string())?;
        case.validate()?;
        Ok(case)
    }

    /// Parses JSON text (no validation), naming the field path, line and column on error.
    pub fn parse(text: &str, origin: &str) -> Result<Case> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let case = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            // the path's last segment is `?` where the parser stood between fields (a
            // trailing comma): the field is its parent
            let path = path.strip_suffix(".?").unwrap_or(&path).to_string();
            let mut message = strip_position(&inner.to_string());
            if message == "trailing characters" && !path.is_empty() {
                // serde's word for an array with more values than the field takes
                message = "more values than the field takes (a point is [x, y])".into();
            }
            Error::Json {
                file: origin.to_string(),
                field: if path == "." || path == "?" {
                    String::new()
                } else {
                    path
                },
                line: inner.line(),
                column: inner.column(),
                message: cut(&message),
            }
        })?;
        // text after the scene's closing brace (a second object, junk) is an error, not
        // silently ignored
        de.end().map_err(|e| Error::Json {
            file: origin.to_string(),
            field: String::new(),
            line: e.line(),
            column: e.column(),
            message: "text after the scene's closing brace".into(),
        })?;
        Ok(case)
    }

    /// Checks every physical and geometric constraint; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        self.validate_domain()?;
        self.validate_fluids()?;
        self.validate_media()?;
        self.validate_water()?;
        self.validate_numerics()?;
        self.validate_solver()?;
        self.validate_run()?;
        self.validate_outputs()?;
        self.validate_inflows()?;
        self.validate_deletions()?;
        self.validate_sea()?;
        self.validate_sinks()?;
        self.validate_diagnostics()
    }

    /// The domain and gravity.
    fn validate_domain(&self) -> Result<()> {
        let d = &self.domain;
        finite("domain.min", &d.min)?;
        finite("domain.max", &d.max)?;
        if d.max[0] <= d.min[0] || d.max[1] <= d.min[1] {
            return bad(
                "domain",
                format!("max {:?} must exceed min {:?} in x and y", d.max, d.min),
            );
        }
        finite("gravity", &self.gravity)?;
        // the scene is a vertical section with y up: the free surface, the water table,
        // the hydrostatic start and the sea's head all measure depth along -y
        if self.gravity[0] != 0.0 || self.gravity[1] >= 0.0 {
            return bad(
                "gravity",
                format!(
                    "{:?} must point down the y axis, [0, -g] (y is up in a scene)",
                    self.gravity
                ),
            );
        }
        Ok(())
    }

    /// The run's times and the number of outputs and fixed steps they give.
    fn validate_run(&self) -> Result<()> {
        let n = &self.numerics;
        let r = &self.run;
        finite("run.start_time_s", &[r.start_time_s])?;
        finite("run.end_time_s", &[r.end_time_s])?;
        if r.end_time_s <= r.start_time_s {
            return bad(
                "run.end_time_s",
                format!(
                    "{} s is not after the start time {} s",
                    r.end_time_s, r.start_time_s
                ),
            );
        }
        positive("run.output_every_s", r.output_every_s)?;
        let outputs = (r.end_time_s - r.start_time_s) / r.output_every_s;
        if outputs > MAX_OUTPUTS {
            return bad(
                "run.output_every_s",
                format!(
                    "{} s gives {outputs:.3e} outputs over {} s; at most {MAX_OUTPUTS:.0e} \
                     (each writes a row and, by default, a VTK file and two pictures): give a \
                     longer interval",
                    r.output_every_s,
                    r.end_time_s - r.start_time_s
                ),
            );
        }
        if let TimeStep::FixedS(dt) = n.dt {
            let steps = (r.end_time_s - r.start_time_s) / dt;
            if steps > MAX_STEPS {
                return bad(
                    "numerics.dt.fixed_s",
                    format!(
                        "{dt} s takes {steps:.3e} steps to {} s; at most {MAX_STEPS:.0e}: give \
                         a longer step or the adaptive one",
                        r.end_time_s
                    ),
                );
            }
        }
        Ok(())
    }

    fn validate_outputs(&self) -> Result<()> {
        if self.outputs.png_width_px < 16 || self.outputs.png_width_px > 8192 {
            return bad(
                "outputs.png_width_px",
                format!("{} is outside 16..=8192", self.outputs.png_width_px),
            );
        }
        Ok(())
    }

    /// Porosity of the first medium containing p (1 in open water), ignoring ramps.
    pub fn porosity_at(&self, p: [f64; 2]) -> f64 {
        self.media
            .iter()
            .find(|m| point_in_polygon(p, &m.polygon))
            .map(|m| m.porosity)
            .unwrap_or(1.0)
    }
}

/// At most this many characters of a message that echoes the input: a 200 000-character
/// string was printed whole.
const MESSAGE_MAX: usize = 240;

/// `msg` cut to MESSAGE_MAX characters, saying how much was left out.
fn cut(msg: &str) -> String {
    let n = msg.chars().count();
    if n <= MESSAGE_MAX {
        return msg.to_string();
    }
    let head: String = msg.chars().take(MESSAGE_MAX).collect();
    format!("{head}... ({} more characters)", n - MESSAGE_MAX)
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}
