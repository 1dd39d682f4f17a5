//! Lock-free single-writer / single-reader handoff of the newest value
//! (a triple buffer).
//!
//! Three slots of a `Copy` value. At every instant each slot belongs to
//! exactly one party: the writer's *back* slot, the shared *middle* slot, the
//! reader's *front* slot. The writer fills its back slot and swaps it with
//! the middle (marking it fresh); the reader, when the middle is fresh, swaps
//! its front with the middle. Both sides are wait-free (one atomic swap, no
//! loop, no lock, no allocation), the reader always sees the newest
//! completely written value, and a value is never read while it is written.
//!
//! The `unsafe` is confined to two accesses through `UnsafeCell`, each to a
//! slot its party owns by the protocol above; the `AcqRel` swaps order the
//! writer's write of a slot before the reader's read of it. The test
//! `handoff_concurrent` in this file runs under Miri (`cargo +nightly miri
//! test -p walkmimic handoff`).
use std::cell::UnsafeCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

const FRESH: u8 = 0b100;
const INDEX: u8 = 0b011;

struct Shared<T> {
    slots: [UnsafeCell<T>; 3],
    /// Index of the middle slot, with [`FRESH`] set when it holds a value
    /// the reader has not taken yet.
    middle: AtomicU8,
}

// SAFETY: the slots are only accessed by the party owning them (see the
// module docs); values move between threads, hence `T: Send`.
unsafe impl<T: Copy + Send> Sync for Shared<T> {}

/// The writing half (one thread).
pub struct HandoffWriter<T> {
    shared: Arc<Shared<T>>,
    back: u8,
}

/// The reading half (one thread, e.g. the real-time thread).
pub struct HandoffReader<T> {
    shared: Arc<Shared<T>>,
    front: u8,
}

/// A new handoff holding `initial`.
pub fn handoff<T: Copy + Send>(initial: T) -> (HandoffWriter<T>, HandoffReader<T>) {
    let shared = Arc::new(Shared {
        slots: [
            UnsafeCell::new(initial),
            UnsafeCell::new(initial),
            UnsafeCell::new(initial),
        ],
        middle: AtomicU8::new(1),
    });
    (
        HandoffWriter {
            shared: shared.clone(),
            back: 0,
        },
        HandoffReader { shared, front: 2 },
    )
}

impl<T: Copy + Send> HandoffWriter<T> {
    /// Publishes `value` as the newest. Wait-free.
    pub fn write(&mut self, value: T) {
        // SAFETY: `back` is owned by the writer alone until the swap below.
        unsafe { *self.shared.slots[self.back as usize].get() = value };
        let old = self.shared.middle.swap(self.back | FRESH, Ordering::AcqRel);
        self.back = old & INDEX;
    }
}

impl<T: Copy + Send> HandoffReader<T> {
    /// The newest published value (or the initial one). Wait-free: one
    /// atomic load, and one swap when something new was published. Never
    /// blocks the writer and never allocates.
    pub fn read(&mut self) -> T {
        if self.shared.middle.load(Ordering::Relaxed) & FRESH != 0 {
            let old = self.shared.middle.swap(self.front, Ordering::AcqRel);
            self.front = old & INDEX;
        }
        // SAFETY: `front` is owned by the reader alone until its next swap.
        unsafe { *self.shared.slots[self.front as usize].get() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handoff_newest_value() {
        let (mut w, mut r) = handoff(0u64);
        assert_eq!(r.read(), 0);
        w.write(1);
        w.write(2);
        assert_eq!(r.read(), 2);
        assert_eq!(r.read(), 2);
        w.write(3);
        assert_eq!(r.read(), 3);
    }

    #[test]
    fn handoff_concurrent() {
        // Each value is [k; 8]: a torn read would mix two values.
        let n: u64 = if cfg!(miri) { 200 } else { 200_000 };
        let (mut w, mut r) = handoff([0u64; 8]);
        let t = std::thread::spawn(move || {
            for k in 1..=n {
                w.write([k; 8]);
            }
        });
        let mut last = 0;
        loop {
            let v = r.read();
            assert!(v.iter().all(|&x| x == v[0]), "torn read {v:?}");
            assert!(v[0] >= last, "went back from {last} to {}", v[0]);
            last = v[0];
            if last == n {
                break;
            }
            if t.is_finished() && r.read()[0] == n {
                break;
            }
        }
        t.join().unwrap();
        assert_eq!(r.read()[0], n);
    }
}
