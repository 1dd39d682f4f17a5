//! Allocation-free tick statistics: fixed-size histograms of wake-up
//! latency and compute time, and overrun counters.
//!
//! A [`Histogram`] has [`FINE`] buckets `resolution` wide, then [`COARSE`]
//! buckets `64 × resolution` wide, then one overflow count; it keeps the
//! exact minimum, maximum and sum besides. Recording is a few integer
//! operations on fixed arrays: no allocation, no lock, no I/O, so it runs
//! on the real-time thread. Percentiles are read as the upper edge of the
//! bucket they fall in (the exact maximum for the overflow bucket), so
//! they never understate.

/// Fine buckets per histogram.
pub const FINE: usize = 1024;
/// Coarse buckets per histogram.
pub const COARSE: usize = 1024;
/// Width of a coarse bucket in fine buckets.
pub const COARSE_FACTOR: u64 = 64;

/// A fixed-size histogram of nanosecond durations (see the
/// [module docs](self)).
#[derive(Clone, Debug)]
pub struct Histogram {
    resolution_ns: u64,
    fine: [u64; FINE],
    coarse: [u64; COARSE],
    overflow: u64,
    count: u64,
    sum_ns: u128,
    min_ns: u64,
    max_ns: u64,
}

impl Histogram {
    /// An empty histogram with fine buckets `resolution_ns` wide (at least 1).
    pub const fn new(resolution_ns: u64) -> Self {
        Histogram {
            resolution_ns: if resolution_ns == 0 { 1 } else { resolution_ns },
            fine: [0; FINE],
            coarse: [0; COARSE],
            overflow: 0,
            count: 0,
            sum_ns: 0,
            min_ns: u64::MAX,
            max_ns: 0,
        }
    }

    /// Bucket width (ns) of the fine range.
    pub fn resolution_ns(&self) -> u64 {
        self.resolution_ns
    }

    /// Largest value the buckets resolve (ns); above it only the count
    /// and the maximum are kept.
    pub fn range_ns(&self) -> u64 {
        self.resolution_ns * (FINE as u64 + COARSE_FACTOR * COARSE as u64)
    }

    /// Records one value (negative values count as 0).
    #[inline]
    pub fn record(&mut self, value_ns: i64) {
        let v = value_ns.max(0) as u64;
        self.count += 1;
        self.sum_ns += u128::from(v);
        self.min_ns = self.min_ns.min(v);
        self.max_ns = self.max_ns.max(v);
        let b = v / self.resolution_ns;
        if b < FINE as u64 {
            self.fine[b as usize] += 1;
        } else {
            let c = (b - FINE as u64) / COARSE_FACTOR;
            match self.coarse.get_mut(c as usize) {
                Some(slot) => *slot += 1,
                None => self.overflow += 1,
            }
        }
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Smallest value (ns; 0 when empty).
    pub fn min_ns(&self) -> u64 {
        if self.count == 0 { 0 } else { self.min_ns }
    }

    /// Largest value (ns).
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// Mean (ns; 0 when empty).
    pub fn mean_ns(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum_ns as f64 / self.count as f64
        }
    }

    /// Values above [`Histogram::range_ns`].
    pub fn overflow(&self) -> u64 {
        self.overflow
    }

    /// The `p`-quantile (`0 ≤ p ≤ 1`), as the upper edge of its bucket,
    /// capped at the exact maximum (0 when empty).
    pub fn quantile_ns(&self, p: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let p = if p.is_nan() { 1.0 } else { p.clamp(0.0, 1.0) };
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, &n) in self.fine.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return ((i as u64 + 1) * self.resolution_ns).min(self.max_ns);
            }
        }
        for (i, &n) in self.coarse.iter().enumerate() {
            seen += n;
            if seen >= rank {
                let edge = FINE as u64 + (i as u64 + 1) * COARSE_FACTOR;
                return (edge * self.resolution_ns).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Non-empty buckets as `(lower_ns, upper_ns, count)`, in order (the
    /// overflow bucket last, up to the maximum).
    pub fn buckets(&self) -> impl Iterator<Item = (u64, u64, u64)> + '_ {
        let r = self.resolution_ns;
        let fine = self
            .fine
            .iter()
            .enumerate()
            .map(move |(i, &n)| (i as u64 * r, (i as u64 + 1) * r, n));
        let coarse = self.coarse.iter().enumerate().map(move |(i, &n)| {
            let lo = FINE as u64 + i as u64 * COARSE_FACTOR;
            (lo * r, (lo + COARSE_FACTOR) * r, n)
        });
        let over = std::iter::once((
            self.range_ns(),
            self.max_ns.max(self.range_ns()),
            self.overflow,
        ));
        fine.chain(coarse).chain(over).filter(|b| b.2 > 0)
    }

    /// Adds another histogram's counts (same resolution required; returns
    /// false and does nothing otherwise).
    pub fn merge(&mut self, other: &Histogram) -> bool {
        if other.resolution_ns != self.resolution_ns {
            return false;
        }
        for (a, b) in self.fine.iter_mut().zip(&other.fine) {
            *a += b;
        }
        for (a, b) in self.coarse.iter_mut().zip(&other.coarse) {
            *a += b;
        }
        self.overflow += other.overflow;
        self.count += other.count;
        self.sum_ns += other.sum_ns;
        self.min_ns = self.min_ns.min(other.min_ns);
        self.max_ns = self.max_ns.max(other.max_ns);
        true
    }
}

/// Statistics of a periodic real-time loop.
#[derive(Clone, Debug)]
pub struct TickStats {
    /// Control period (ns).
    pub period_ns: i64,
    /// Ticks run.
    pub ticks: u64,
    /// Wake-up latency: when the thread ran minus its deadline
    /// (1 µs buckets to 1 ms, then 64 µs buckets to 66.5 ms).
    pub latency: Histogram,
    /// Compute time of a tick: from wake-up to the end of its work
    /// (100 ns buckets to 102 µs, then 6.4 µs buckets to 6.7 ms).
    pub compute: Histogram,
    /// CPU time of a tick's work on its own thread (same buckets as
    /// `compute`): the tick's own cost without preemption by other threads
    /// (a stall of a virtual CPU without steal-time accounting still
    /// counts), which `compute` includes.
    pub cpu: Histogram,
    /// Ticks that ended after the next deadline (wake-up latency plus
    /// compute longer than a period).
    pub overruns: u64,
    /// Deadlines skipped after overruns or late wake-ups.
    pub missed_deadlines: u64,
    /// Of them, the ones whose tick was run late, right after the late
    /// wake-up (a simulated robot's, see `lifecycle::runner`); counted in
    /// `ticks` too.
    pub caught_up: u64,
    /// Ticks whose own compute time alone exceeded the period.
    pub compute_overruns: u64,
}

impl TickStats {
    /// Empty statistics for `period_ns`.
    pub const fn new(period_ns: i64) -> Self {
        TickStats {
            period_ns,
            ticks: 0,
            latency: Histogram::new(1_000),
            compute: Histogram::new(100),
            cpu: Histogram::new(100),
            overruns: 0,
            missed_deadlines: 0,
            caught_up: 0,
            compute_overruns: 0,
        }
    }

    /// Records one tick with the thread CPU time its work took (ns).
    #[inline]
    pub fn record_with_cpu(&mut self, wake: &super::timing::Wake, end_ns: i64, cpu_ns: i64) {
        self.cpu.record(cpu_ns);
        self.record(wake, end_ns);
    }

    /// Records one tick: its wake-up, and when its work ended (ns, monotonic).
    #[inline]
    pub fn record(&mut self, wake: &super::timing::Wake, end_ns: i64) {
        self.ticks += 1;
        self.latency.record(wake.latency_ns);
        let compute = end_ns - wake.woke_ns;
        self.compute.record(compute);
        self.missed_deadlines += wake.missed;
        if end_ns > wake.deadline_ns + self.period_ns {
            self.overruns += 1;
        }
        if compute > self.period_ns {
            self.compute_overruns += 1;
        }
    }

    /// A JSON summary (µs).
    pub fn to_json(&self) -> serde_json::Value {
        let us = |ns: u64| ns as f64 / 1000.0;
        let h = |h: &Histogram| {
            serde_json::json!({
                "count": h.count(),
                "min_us": us(h.min_ns()),
                "mean_us": h.mean_ns() / 1000.0,
                "p50_us": us(h.quantile_ns(0.5)),
                "p99_us": us(h.quantile_ns(0.99)),
                "p999_us": us(h.quantile_ns(0.999)),
                "max_us": us(h.max_ns()),
                "overflow": h.overflow(),
            })
        };
        serde_json::json!({
            "period_us": self.period_ns as f64 / 1000.0,
            "ticks": self.ticks,
            "overruns": self.overruns,
            "missed_deadlines": self.missed_deadlines,
            "caught_up": self.caught_up,
            "compute_overruns": self.compute_overruns,
            "latency": h(&self.latency),
            "compute": h(&self.compute),
            "cpu": h(&self.cpu),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_bucket_edges_and_extremes() {
        let mut h = Histogram::new(1_000);
        for v in 0..1000 {
            h.record(v * 1_000 + 500);
        }
        assert_eq!(h.count(), 1000);
        assert_eq!(h.min_ns(), 500);
        assert_eq!(h.max_ns(), 999_500);
        assert_eq!(h.quantile_ns(0.5), 500_000);
        assert_eq!(h.quantile_ns(1.0), 999_500);
        // coarse and overflow ranges
        h.record(5_000_000);
        h.record(1_000_000_000);
        assert_eq!(h.overflow(), 1);
        assert_eq!(h.max_ns(), 1_000_000_000);
        assert_eq!(h.quantile_ns(1.0), 1_000_000_000);
        let coarse = h.buckets().find(|b| b.0 <= 5_000_000 && b.1 > 5_000_000);
        assert_eq!(coarse.map(|b| b.2), Some(1));
        assert!(h.quantile_ns(0.999) >= 5_000_000);
        h.record(-5);
        assert_eq!(h.min_ns(), 0);
        assert_eq!(h.buckets().map(|b| b.2).sum::<u64>(), h.count());
    }

    #[test]
    fn overruns_are_counted() {
        use crate::rt::timing::Wake;
        let mut s = TickStats::new(1_000_000);
        let w = Wake {
            deadline_ns: 0,
            woke_ns: 100_000,
            latency_ns: 100_000,
            missed: 0,
        };
        s.record(&w, 200_000);
        assert_eq!((s.overruns, s.compute_overruns), (0, 0));
        s.record(&w, 1_200_000);
        assert_eq!((s.overruns, s.compute_overruns), (1, 1));
        s.record(
            &Wake {
                latency_ns: 950_000,
                woke_ns: 950_000,
                missed: 0,
                deadline_ns: 0,
            },
            1_100_000,
        );
        assert_eq!((s.overruns, s.compute_overruns), (2, 1));
        assert_eq!(s.ticks, 3);
    }
}
