//! A lock-free single-producer, single-consumer ring of fixed-width rows of
//! `f64`, for logging from a real-time loop to a writer thread.
//!
//! Every slot is an `AtomicU64` holding the bits of one value, so the ring
//! needs no `unsafe` and no lock: the producer stores a row's values
//! (relaxed), then publishes it by advancing `head` (release); the consumer
//! reads `head` (acquire), copies the rows out and hands the slots back by
//! advancing `tail` (release), which the producer reads (acquire) before it
//! reuses a slot. [`Producer::push`] never blocks and never allocates: when
//! the ring is full the row is dropped and counted.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

#[derive(Debug)]
struct Shared {
    slots: Box<[AtomicU64]>,
    width: usize,
    capacity: usize,
    /// Rows published (monotonic).
    head: AtomicUsize,
    /// Rows consumed (monotonic).
    tail: AtomicUsize,
    /// Rows dropped because the ring was full.
    dropped: AtomicU64,
}

/// The writing end (one thread).
#[derive(Debug)]
pub struct Producer {
    shared: Arc<Shared>,
}

/// The reading end (one thread).
#[derive(Debug)]
pub struct Consumer {
    shared: Arc<Shared>,
}

/// A ring of `capacity` rows of `width` values (both at least 1). Allocates
/// once, here.
pub fn ring(width: usize, capacity: usize) -> (Producer, Consumer) {
    let width = width.max(1);
    let capacity = capacity.max(1);
    let slots: Box<[AtomicU64]> = (0..width * capacity).map(|_| AtomicU64::new(0)).collect();
    let shared = Arc::new(Shared {
        slots,
        width,
        capacity,
        head: AtomicUsize::new(0),
        tail: AtomicUsize::new(0),
        dropped: AtomicU64::new(0),
    });
    (
        Producer {
            shared: shared.clone(),
        },
        Consumer { shared },
    )
}

impl Producer {
    /// Values per row.
    pub fn width(&self) -> usize {
        self.shared.width
    }

    /// Appends a row (`row.len()` must be [`Self::width`]; a shorter row is
    /// padded with zeros, a longer one cut). Returns `false` and counts the
    /// row as dropped if the ring is full. Lock-free, no allocation.
    pub fn push(&self, row: &[f64]) -> bool {
        let s = &*self.shared;
        let head = s.head.load(Ordering::Relaxed);
        let tail = s.tail.load(Ordering::Acquire);
        if head.wrapping_sub(tail) >= s.capacity {
            s.dropped.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        let base = (head % s.capacity) * s.width;
        for (i, slot) in s.slots[base..base + s.width].iter().enumerate() {
            let v = row.get(i).copied().unwrap_or(0.0);
            slot.store(v.to_bits(), Ordering::Relaxed);
        }
        s.head.store(head.wrapping_add(1), Ordering::Release);
        true
    }

    /// Rows dropped so far.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }
}

impl Consumer {
    /// Values per row.
    pub fn width(&self) -> usize {
        self.shared.width
    }

    /// Takes the oldest row into `out` (length [`Self::width`]), if there is one.
    pub fn pop(&self, out: &mut [f64]) -> bool {
        let s = &*self.shared;
        let tail = s.tail.load(Ordering::Relaxed);
        let head = s.head.load(Ordering::Acquire);
        if head == tail {
            return false;
        }
        let base = (tail % s.capacity) * s.width;
        for (o, slot) in out.iter_mut().zip(&s.slots[base..base + s.width]) {
            *o = f64::from_bits(slot.load(Ordering::Relaxed));
        }
        s.tail.store(tail.wrapping_add(1), Ordering::Release);
        true
    }

    /// Rows the producer dropped so far.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_arrive_in_order_and_a_full_ring_drops() {
        let (p, c) = ring(3, 4);
        for k in 0..4 {
            assert!(p.push(&[k as f64, 1.0, 2.0]));
        }
        assert!(!p.push(&[9.0, 9.0, 9.0]), "full");
        assert_eq!(p.dropped(), 1);
        let mut row = [0.0; 3];
        for k in 0..4 {
            assert!(c.pop(&mut row));
            assert_eq!(row, [k as f64, 1.0, 2.0]);
        }
        assert!(!c.pop(&mut row), "empty");
        assert!(p.push(&[5.0, 6.0, 7.0]), "space again");
        assert!(c.pop(&mut row));
        assert_eq!(row, [5.0, 6.0, 7.0]);
    }

    #[test]
    fn two_threads_see_every_row_exactly_once() {
        let (p, c) = ring(2, 64);
        let n = 200_000u64;
        let writer = std::thread::spawn(move || {
            let mut k = 0u64;
            while k < n {
                if p.push(&[k as f64, -(k as f64)]) {
                    k += 1;
                } else {
                    std::hint::spin_loop();
                }
            }
        });
        let mut next = 0u64;
        let mut row = [0.0; 2];
        while next < n {
            if c.pop(&mut row) {
                assert_eq!(row, [next as f64, -(next as f64)], "row {next}");
                next += 1;
            }
        }
        writer.join().expect("writer");
        assert!(!c.pop(&mut row));
    }
}
