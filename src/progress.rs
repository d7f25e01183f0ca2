//! Progress of long work (a bake, a shadow table, a render), reported to whoever shows it.

/// Receives the progress of long work: how much there is, then how much was just done.
/// Called from worker threads.
pub trait Progress: Sync {
    /// The work has `total` units.
    fn begin(&self, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
}

/// No progress reporting.
impl Progress for () {}
