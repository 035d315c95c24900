//! The pipeline's observer (CGAL's visitors): told of progress and warnings as they come;
//! every method does nothing by default.

use super::Progress;
use crate::warning::Warning;

/// Told of a run's progress and warnings. Implement the methods you need; the others do
/// nothing.
pub trait Observer {
    /// After every step, with the run's state.
    fn progress(&mut self, progress: &Progress) {
        let _ = progress;
    }

    /// A warning came up (each is reported once, in order, before the step's progress).
    fn warning(&mut self, warning: &Warning) {
        let _ = warning;
    }
}

/// The observer that does nothing (the default).
#[derive(Clone, Copy, Debug, Default)]
pub struct NullObserver;

impl Observer for NullObserver {}
