//! Progress of long work (a bake, a shadow table, a render), reported to whoever shows it.

/// Receives the progress of long work: how much there is, then how much was just done.
/// Called from worker threads.
pub trait Progress: Sync {
    /// The work has `total` units.
    fn begin(&self, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// A new phase of the same job begins, called `label`, of `total` units (the count
    /// starts again from 0): a bake's shadow tables after its voxels, then its writing.
    fn phase(&self, _label: &str, total: u64) {
        self.begin(total);
    }
    /// True once the receiver wants the work stopped (a user's cancel): long loops ask
    /// between chunks, skip what is left and the job ends in
    /// [`JobError::Cancelled`](crate::pipeline::JobError::Cancelled).
    fn cancelled(&self) -> bool {
        false
    }
}

/// No progress reporting.
impl Progress for () {}
