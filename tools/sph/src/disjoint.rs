//! Writes into one array from several threads, each thread to its own indices: the pair loop's
//! blocks write their results into ranges that only the grid knows, which safe slices cannot
//! split without a list of sub-slices built (and allocated) every evaluation. The blocks are
//! checked to tile the range they write (`forces::build_blocks`), so no index is written twice.

use std::marker::PhantomData;

/// Exclusive access to the elements of a slice for the lifetime `'a` of its mutable borrow: the
/// slice can be neither read nor freed while a `Disjoint` of it lives.
pub(crate) struct Disjoint<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: the pointer is only written through `write`, whose callers guarantee that no two
// threads write the same index; T: Send lets the values cross threads.
unsafe impl<T: Send> Sync for Disjoint<'_, T> {}

impl<'a, T> Disjoint<'a, T> {
    pub(crate) fn new(v: &'a mut [T]) -> Disjoint<'a, T> {
        Disjoint {
            ptr: v.as_mut_ptr(),
            len: v.len(),
            _borrow: PhantomData,
        }
    }

    /// Writes `value` at index `k`.
    ///
    /// # Safety
    /// No other thread writes index `k` while this `Disjoint` lives.
    #[inline(always)]
    pub(crate) unsafe fn write(&self, k: usize, value: T) {
        assert!(k < self.len, "index {k} outside 0..{}", self.len);
        // SAFETY: in bounds (checked above); the slice is borrowed mutably for 'a, so nobody
        // else reads it, and the caller guarantees no other thread writes index k.
        unsafe { self.ptr.add(k).write(value) }
    }
}
