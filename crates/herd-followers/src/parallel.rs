//! The thread policy of the per-generator loops: small N stays on the calling thread, large N
//! is split into fixed pieces on the rayon pool (results never depend on the thread count).

/// From this many generators on, the per-generator loops run on the rayon pool.
pub const PARALLEL_MIN_GENERATORS: usize = 4096;

/// The smallest piece rayon may split a loop over the work of `n` generators into: `grain`
/// items from [`PARALLEL_MIN_GENERATORS`] on; otherwise nothing is split and the loop runs on
/// the calling thread without handing work to the pool.
#[inline]
pub(crate) fn min_split(n: usize, grain: usize) -> usize {
    if n >= PARALLEL_MIN_GENERATORS { grain } else { usize::MAX }
}

/// From this many items on, the loops whose per-item work is a few tens of instructions (the
/// safety filter's passes) run on the rayon pool: below it, waking the pool costs more than
/// it saves.
pub const PARALLEL_MIN_LIGHT: usize = 16 * PARALLEL_MIN_GENERATORS;

/// [`min_split`] for the light loops: `grain` items from [`PARALLEL_MIN_LIGHT`] on, otherwise
/// no split.
#[inline]
pub(crate) fn min_split_light(n: usize, grain: usize) -> usize {
    if n >= PARALLEL_MIN_LIGHT { grain } else { usize::MAX }
}
