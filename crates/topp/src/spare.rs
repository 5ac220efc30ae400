//! Buffers of dropped tables, kept per thread for the next ones built there. A solve builds a
//! few tables of the grid's size (the sampled path, the rows, their compiled lines), hundreds
//! of kilobytes each at N = 1000: freshly allocated, they are mapped afresh and fault on first
//! touch, and the allocator hands them back to the system when they are freed. Reused, a
//! whole 7-DoF retiming call has no page faults at all.

use std::any::Any;
use std::cell::RefCell;

/// At most this many buffers are kept, of at most this many bytes in all (a solve at N = 10000
/// with 7 DoF keeps about 25 MiB).
const KEPT: usize = 16;
const KEPT_BYTES: usize = 128 << 20;

thread_local! {
    /// The kept buffers (each a `Vec<T>`) and their sizes in bytes.
    static SPARES: RefCell<Vec<(Box<dyn Any>, usize)>> = const { RefCell::new(Vec::new()) };
}

/// The smallest kept buffer with room for `len` elements, as it was kept.
fn kept<T: 'static>(len: usize) -> Option<Vec<T>> {
    SPARES
        .try_with(|spares| {
            let mut spares = spares.borrow_mut();
            let fit = (0..spares.len())
                .filter(|&k| {
                    spares[k]
                        .0
                        .downcast_ref::<Vec<T>>()
                        .is_some_and(|v| v.capacity() >= len)
                })
                .min_by_key(|&k| spares[k].1)?;
            spares
                .swap_remove(fit)
                .0
                .downcast::<Vec<T>>()
                .ok()
                .map(|buffer| *buffer)
        })
        .ok()
        .flatten()
}

/// An empty buffer with room for `len` elements: the smallest kept one that is large enough,
/// if any.
pub(crate) fn take<T: 'static>(len: usize) -> Vec<T> {
    let mut buffer = kept(len).unwrap_or_else(|| Vec::with_capacity(len));
    buffer.clear();
    buffer
}

/// `len` elements, for a table that is written in full before it is read: a kept buffer
/// with what it held (`value` past its length), so that one as long is not written twice.
pub(crate) fn reused<T: Clone + 'static>(len: usize, value: T) -> Vec<T> {
    let mut buffer = kept(len).unwrap_or_else(|| Vec::with_capacity(len));
    buffer.resize(len, value);
    buffer
}

/// Keeps `buffer` for a later [`take`] on this thread, in place of smaller kept buffers if
/// there is no room otherwise (a solve on a finer grid needs larger ones), or not at all.
pub(crate) fn keep<T: 'static>(buffer: Vec<T>) {
    let bytes = buffer.capacity() * std::mem::size_of::<T>();
    if bytes == 0 || bytes > KEPT_BYTES {
        return;
    }
    let _ = SPARES.try_with(|spares| {
        let mut spares = spares.borrow_mut();
        loop {
            let kept = spares.iter().map(|(_, b)| b).sum::<usize>();
            if spares.len() < KEPT && kept + bytes <= KEPT_BYTES {
                spares.push((Box::new(buffer), bytes));
                return;
            }
            match (0..spares.len()).min_by_key(|&k| spares[k].1) {
                Some(smallest) if spares[smallest].1 < bytes => drop(spares.swap_remove(smallest)),
                _ => return,
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_buffers_come_back_empty_and_by_type() {
        let used = vec![3.0f64; 1000];
        let address = used.as_ptr();
        keep(used);
        // Another type does not take it; the same type does, cleared.
        let other: Vec<u64> = take(10);
        assert_ne!(other.as_ptr() as usize, address as usize);
        let again: Vec<f64> = take(800);
        assert_eq!(again.as_ptr(), address, "the kept buffer is reused");
        assert!(again.is_empty());
        // Reused as it was: what it held, and the value given past that.
        keep(again);
        let mut refilled: Vec<f64> = reused(1000, 0.0);
        assert_eq!(refilled.as_ptr(), address);
        assert!(
            refilled.len() == 1000 && refilled.iter().all(|&v| v == 0.0),
            "a cleared buffer holds nothing"
        );
        refilled.truncate(600);
        refilled.fill(3.0);
        keep(refilled);
        let again: Vec<f64> = reused(900, -1.0);
        assert_eq!(again.as_ptr(), address);
        assert!(again[..600].iter().all(|&v| v == 3.0) && again[600..].iter().all(|&v| v == -1.0));
        // Too small a buffer is not taken.
        keep(again);
        let larger: Vec<f64> = take(5000);
        assert_ne!(larger.as_ptr(), address);
        // Nothing beyond the byte budget is kept.
        let kept = || {
            SPARES.with(|spares| {
                spares
                    .borrow()
                    .iter()
                    .map(|(_, bytes)| bytes)
                    .sum::<usize>()
            })
        };
        let before = kept();
        keep(Vec::<u8>::with_capacity(KEPT_BYTES + 1));
        assert_eq!(kept(), before);
        keep(Vec::<u8>::with_capacity(8));
        assert_eq!(kept(), before + 8);
    }

    #[test]
    fn larger_buffers_displace_smaller_ones_and_the_best_fit_is_taken() {
        let count = || SPARES.with(|spares| spares.borrow().len());
        for _ in 0..KEPT {
            keep(Vec::<f64>::with_capacity(10));
        }
        assert_eq!(count(), KEPT);
        // Full: a smaller buffer is not kept, a larger one takes a small one's place.
        keep(Vec::<f64>::with_capacity(5));
        let big = Vec::<f64>::with_capacity(1000);
        let address = big.as_ptr();
        keep(big);
        assert_eq!(count(), KEPT);
        let medium = Vec::<f64>::with_capacity(100);
        let medium_address = medium.as_ptr();
        keep(medium);
        // The smallest that fits.
        let (first, second, third): (Vec<f64>, Vec<f64>, Vec<f64>) = (take(50), take(50), take(5));
        assert_eq!(
            (first.as_ptr(), second.as_ptr(), third.capacity()),
            (medium_address, address, 10)
        );
    }
}
