//! A request to stop a long geometric computation early: the caller's cancel flag, polled in
//! the long loops (per obstacle of the graph's construction, every few hundred steps of a
//! search), so that a cancel or a time limit reaches the geometry within milliseconds.
use std::sync::atomic::{AtomicBool, Ordering};

/// Steps of a search between two polls of the flag.
pub(crate) const POLL_EVERY: usize = 256;

/// A stop request: a borrowed flag (or none). An interrupted computation returns what it
/// returns when it finds nothing (`None`, an empty list), which the caller, knowing that it
/// raised the flag, reads as "stopped", not as "no path".
#[derive(Clone, Copy, Debug, Default)]
pub struct Interrupt<'a>(Option<&'a AtomicBool>);

impl<'a> Interrupt<'a> {
    /// Never raised: the computation runs to its end.
    pub const NEVER: Interrupt<'static> = Interrupt(None);

    /// Raised when `flag` is.
    pub fn new(flag: &'a AtomicBool) -> Self {
        Interrupt(Some(flag))
    }

    /// Whether the stop was requested.
    #[inline]
    pub fn raised(&self) -> bool {
        self.0.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Whether the stop was requested, polled only at every [`POLL_EVERY`]-th `step`.
    #[inline]
    pub(crate) fn raised_at(&self, step: usize) -> bool {
        step.is_multiple_of(POLL_EVERY) && self.raised()
    }
}
