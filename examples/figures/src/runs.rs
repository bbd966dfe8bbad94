//! What the end-to-end runs (`fluid`, `suspension`) share: the observer whose time is left out
//! of the throughput, the progress bar, the check that a checkpoint is of the system the flags
//! describe, the line reporting a checkpoint written, and the exit convention with the `summary`
//! line. Included by those examples only.

use dpd::prelude::*;
use dpd::simulation::{Needs, Observer};
use indicatif::{ProgressBar, ProgressFinish, ProgressState, ProgressStyle};
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// An observer whose time is measured, to leave it out of the throughput.
pub struct Timed<O> {
    pub observer: O,
    pub elapsed: Duration,
}

impl<O> Timed<O> {
    pub fn new(observer: O) -> Self {
        Self {
            observer,
            elapsed: Duration::ZERO,
        }
    }
}

impl<S: Space, O: Observer<S>> Observer<S> for Timed<O> {
    fn needs(&self, step: u64) -> Needs {
        self.observer.needs(step)
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let start = Instant::now();
        let result = self.observer.observe(sim, pressure);
        self.elapsed += start.elapsed();
        result
    }

    fn flush(&mut self) -> Result<(), Error> {
        let start = Instant::now();
        let result = self.observer.flush();
        self.elapsed += start.elapsed();
        result
    }
}

/// A progress bar over `steps` steps on stderr (drawn only when stderr is a terminal), cleared
/// when it is dropped, also on an error.
pub fn progress_bar(steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps).with_finish(ProgressFinish::AndClear);
    let style = ProgressStyle::with_template("{msg:13} [{bar:25}] {pos}/{len}, {rate}, {eta} left")
        .expect("a valid template")
        .with_key(
            "rate",
            |state: &ProgressState, out: &mut dyn std::fmt::Write| {
                write!(out, "{:.0} steps/s", state.per_sec()).unwrap_or_default()
            },
        )
        .progress_chars("=> ");
    bar.set_style(style);
    bar
}

/// The check of `--resume`: an error naming the first of `differences` (what, whether the
/// checkpoint's differs from the flags') that holds, so that a resumed run is never silently
/// another system.
pub fn same_system(path: &Path, differences: &[(&str, bool)]) -> Result<(), String> {
    match differences.iter().find(|(_, differs)| *differs) {
        Some((what, _)) => Err(format!(
            "{}: the checkpoint's {what} is not the one the flags give; resume with the flags \
             of the run that wrote it",
            path.display()
        )),
        None => Ok(()),
    }
}

/// The line on stderr that says a checkpoint of step `step` was written to `path`.
pub fn report_checkpoint(step: u64, path: &Path) {
    eprintln!("checkpoint of step {step} written to {}", path.display());
}

/// The runs' exit convention: the `summary` line last on stdout (none when it is empty: the
/// ranks other than 0 of a shared run), or one `error: ...` line on stderr and exit code 1.
pub fn finish(result: Result<String, String>) -> ExitCode {
    match result {
        Ok(summary) => {
            if !summary.is_empty() {
                println!("{summary}");
            }
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
