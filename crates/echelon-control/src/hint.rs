//! Cache hints for stepping many controllers in a sweep: ask the processor to start loading
//! memory that is about to be used. Hints change no value; off x86-64 they do nothing.

/// Size of a cache line on the processors this targets \[bytes\].
const LINE: usize = 64;

/// Asks the processor to bring every cache line of `value` into the cache.
#[inline]
pub fn prefetch<T: ?Sized>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let start = (value as *const T).cast::<i8>();
        let size = core::mem::size_of_val(value);
        if size == 0 {
            return;
        }
        // One address per line, and the last byte for a value that straddles one more.
        for offset in (0..size).step_by(LINE).chain(core::iter::once(size - 1)) {
            // SAFETY: `_mm_prefetch` is only a hint: it never faults, whatever the address, and
            // reads nothing into the program. The address lies inside `value`. SSE is part of
            // every x86-64 processor.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(offset)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefetch_changes_nothing() {
        let v: Vec<f64> = (0..100).map(f64::from).collect();
        prefetch(v.as_slice());
        prefetch(&v[..0]);
        prefetch(&v[99..]);
        prefetch(&3u8);
        assert_eq!(v, (0..100).map(f64::from).collect::<Vec<_>>());
    }
}
