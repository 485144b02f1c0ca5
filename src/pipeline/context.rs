//! What every stage of a run reports to and checks: the observer and the cancel flag.

use super::*;

/// A run's observer and cancel flag, with the helpers every stage uses.
#[derive(Clone, Copy)]
pub(super) struct RunContext<'a> {
    /// Who hears about the run.
    pub(super) observer: &'a Observer<'a>,
    /// Set to stop the run with [`Error::Cancelled`] at its next check.
    pub(super) cancel: &'a AtomicBool,
}

impl<'a> RunContext<'a> {
    /// The context of a run reporting to `observer` and stopped by `cancel`.
    pub(super) fn new(observer: &'a Observer<'a>, cancel: &'a AtomicBool) -> Self {
        RunContext { observer, cancel }
    }

    /// Reports `stage` at `fraction` (0–1) done.
    pub(super) fn progress(&self, stage: Stage, fraction: f64) {
        (self.observer.progress)(stage, fraction);
    }

    /// [`Error::Cancelled`] once the cancel flag is set.
    pub(super) fn check_cancel(&self) -> Result<()> {
        check_cancel(self.cancel)
    }

    /// Runs `work` as `stage`: reported at 0 before and 1 after (`work` may report in
    /// between), its output handed to the observer as `partial(&output)`, then the cancel
    /// flag checked.
    pub(super) fn stage<T>(
        &self,
        stage: Stage,
        work: impl FnOnce() -> Result<T>,
        partial: impl FnOnce(&T) -> Partial,
    ) -> Result<T> {
        self.progress(stage, 0.0);
        let output = work()?;
        self.progress(stage, 1.0);
        self.observer.emit(|| partial(&output));
        self.check_cancel()?;
        Ok(output)
    }
}
