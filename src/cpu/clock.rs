//! The wall time of each stage of the step, kept when EISPH_PROFILE is set.

/// Accumulated wall time of each stage of the step, in the order first seen.
#[derive(Debug, Clone, Default)]
pub struct StageClock {
    /// (stage, seconds, calls)
    pub stages: Vec<(&'static str, f64, u64)>,
}

impl StageClock {
    /// Adds the time since `since` to stage `name`, as one call.
    pub fn add(&mut self, name: &'static str, since: std::time::Instant) {
        let s = since.elapsed().as_secs_f64();
        match self.stages.iter_mut().find(|(n, _, _)| *n == name) {
            Some((_, t, k)) => {
                *t += s;
                *k += 1;
            }
            None => self.stages.push((name, s, 1)),
        }
    }

    /// One line per stage: seconds, share of the total and calls.
    pub fn report(&self) -> String {
        let total: f64 = self.stages.iter().map(|(_, t, _)| t).sum();
        let mut out = String::new();
        for (n, t, k) in &self.stages {
            out += &format!(
                "  {n:<12} {t:9.3} s {:5.1} % {k:>9} calls\n",
                100.0 * t / total.max(1e-12)
            );
        }
        out
    }
}

/// Times `$e` as stage `$name` when the clock is on.
macro_rules! timed {
    ($sim:expr, $name:expr, $e:expr) => {{
        let t0 = std::time::Instant::now();
        let r = $e;
        if let Some(c) = $sim.clock.as_mut() {
            c.add($name, t0);
        }
        r
    }};
}

pub(super) use timed;
