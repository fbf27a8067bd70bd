//! Cache hints for stepping many controllers in a sweep: ask the processor to start loading
//! memory that is about to be used. Hints change no value; off x86-64 they do nothing.

/// Size of a cache line on the processors this targets \[bytes\].
const LINE: usize = 64;

/// The byte offsets inside a value of `size` bytes that [`prefetch`] asks for: one per
/// `LINE` bytes from the start, and the last byte for a value that straddles one more line.
/// Every offset lies inside the value; none for a value of size 0.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn line_offsets(size: usize) -> impl Iterator<Item = usize> {
    (0..size).step_by(LINE).chain(size.checked_sub(1))
}

/// Asks the processor to bring every cache line of `value` into the cache.
///
/// The workspace denies `unsafe` code; this is its one exception (the `_mm_prefetch`
/// intrinsic is an `unsafe fn` although it cannot fault), documented at the call.
#[inline]
#[allow(unsafe_code)]
pub fn prefetch<T: ?Sized>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let start = (value as *const T).cast::<i8>();
        for offset in line_offsets(core::mem::size_of_val(value)) {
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

    /// For every size up to five lines and every position of the value within a line, the
    /// offsets asked for stay inside the value and reach every cache line it occupies, with
    /// at most one request per line plus one (not one per byte).
    #[test]
    fn the_hint_covers_every_line_of_a_value_and_nothing_outside_it() {
        for size in 0..=5 * LINE {
            for misalignment in 0..LINE {
                let offsets: Vec<usize> = line_offsets(size).collect();
                assert!(
                    offsets.iter().all(|&o| o < size),
                    "size {size}: {offsets:?}"
                );
                let line = |byte: usize| (misalignment + byte) / LINE;
                let mut reached: Vec<usize> = offsets.iter().map(|&o| line(o)).collect();
                reached.dedup();
                let occupied: Vec<usize> = if size == 0 {
                    Vec::new()
                } else {
                    (line(0)..=line(size - 1)).collect()
                };
                assert_eq!(reached, occupied, "size {size} at {misalignment}");
                assert!(offsets.len() <= size.div_ceil(LINE) + 1, "size {size}");
            }
        }
    }

    /// The hint runs on values of every kind (a slice spanning many lines, an empty slice,
    /// the last element of an allocation, a byte, a zero-sized value, a `str`) and leaves them
    /// unchanged.
    #[test]
    fn prefetch_changes_nothing() {
        let v: Vec<f64> = (0..100).map(f64::from).collect();
        let before = v.clone();
        prefetch(v.as_slice());
        prefetch(&v[..0]);
        prefetch(&v[99..]);
        prefetch(&3u8);
        prefetch(&());
        prefetch("a str");
        assert_eq!(v, before);
    }
}
