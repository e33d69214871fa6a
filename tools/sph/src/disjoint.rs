//! Writes into one array from several threads, each thread to its own indices: the pair loop's
//! blocks write their results into ranges that only the grid knows, which safe slices cannot
//! split without a list of sub-slices built (and allocated) every evaluation.

/// A pointer to the elements of a slice that outlives every write through it.
pub(crate) struct Disjoint<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: the pointer is only written through `write`, whose callers guarantee that no two
// threads write or read the same index at once; T: Send lets the values cross threads.
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    pub(crate) fn new(v: &mut [T]) -> Disjoint<T> {
        Disjoint {
            ptr: v.as_mut_ptr(),
            len: v.len(),
        }
    }

    /// Writes `value` at index `k`.
    ///
    /// # Safety
    /// The slice is still alive and not otherwise borrowed, and no other thread reads or
    /// writes index `k` while this runs.
    #[inline(always)]
    pub(crate) unsafe fn write(&self, k: usize, value: T) {
        assert!(k < self.len, "index {k} outside 0..{}", self.len);
        // SAFETY: in bounds (checked above); exclusive by the caller's guarantee.
        unsafe { self.ptr.add(k).write(value) }
    }
}
