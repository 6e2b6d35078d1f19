//! Reused buffers: growth policy helpers shared by the triangulation and the cell pass.

/// Makes the capacity at least twice the length (no-op when it already is).
#[inline]
pub(crate) fn headroom<T>(v: &mut Vec<T>) {
    if v.capacity() < 2 * v.len() {
        v.reserve(v.len());
    }
}

/// Clears `v` and fills it with `n` copies of `value` (keeps the capacity).
#[inline]
pub(crate) fn resize<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}
