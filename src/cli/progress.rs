//! The progress bar of a run, a resumed run and each rate of a sweep.

/// The progress bar of a run (hidden with --quiet).
pub fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(1000)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {msg}").expect("a valid template"),
    );
    bar
}

/// Shows a run's progress: simulated time, steps, speed and the wall time left, timed
/// from `wall0` (from the first report where it is unset).
pub fn show_progress(
    bar: &indicatif::ProgressBar,
    wall0: &mut Option<std::time::Instant>,
    p: &eisph::run::Progress,
) {
    let t0 = *wall0.get_or_insert_with(std::time::Instant::now);
    let frac = ((p.time - p.start) / (p.end - p.start)).clamp(0.0, 1.0);
    bar.set_position((frac * 1000.0) as u64);
    let el = t0.elapsed().as_secs_f64();
    let left = if frac > 0.0 {
        el * (1.0 - frac) / frac
    } else {
        0.0
    };
    bar.set_message(format!(
        "t = {:.3} / {:.3} s, {} steps, {:.0} steps/s, {} particles, {:.0} s left",
        p.time, p.end, p.steps, p.steps_per_s, p.particles, left
    ));
}
