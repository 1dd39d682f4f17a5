//! Shared helpers of the walkmimic benchmarks (each bench is a binary in
//! `benches/benches/`; run them with `cargo bench -p walkmimic-benches`).
//!
//! Besides divan's own table (fastest / slowest / median / mean), every
//! bench prints a tail summary made by [`Sampler`]: median, p99 and max of
//! individually timed calls, and the ratio of each median to a reference
//! row measured in the same run.
use std::time::Instant;

/// Per-call timing statistics in nanoseconds.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Row label.
    pub name: String,
    /// Number of timed calls.
    pub samples: usize,
    /// Median.
    pub median_ns: f64,
    /// 99th percentile.
    pub p99_ns: f64,
    /// Largest.
    pub max_ns: f64,
}

/// Times calls one at a time (after a warm-up) and collects [`Stats`].
#[derive(Default)]
pub struct Sampler {
    rows: Vec<Stats>,
}

/// The `p`-quantile of sorted data (nearest rank).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

impl Sampler {
    /// Times `samples` calls of `f` (each call timed on its own, after
    /// `samples / 10` warm-up calls) and records a row.
    pub fn run<R>(&mut self, name: &str, samples: usize, mut f: impl FnMut() -> R) -> &Stats {
        for _ in 0..samples / 10 {
            std::hint::black_box(f());
        }
        let mut t = Vec::with_capacity(samples);
        for _ in 0..samples {
            let start = Instant::now();
            std::hint::black_box(f());
            t.push(start.elapsed().as_nanos() as f64);
        }
        self.push(name, t)
    }

    /// Records a row from raw per-call times (ns).
    pub fn push(&mut self, name: &str, mut t: Vec<f64>) -> &Stats {
        t.sort_by(f64::total_cmp);
        self.rows.push(Stats {
            name: name.to_string(),
            samples: t.len(),
            median_ns: quantile(&t, 0.5),
            p99_ns: quantile(&t, 0.99),
            max_ns: t.last().copied().unwrap_or(f64::NAN),
        });
        self.rows.last().expect("just pushed")
    }

    /// Prints the table; ratios are medians divided by the median of the
    /// row named `reference`.
    pub fn print(&self, title: &str, reference: &str) {
        let base = self
            .rows
            .iter()
            .find(|r| r.name == reference)
            .map(|r| r.median_ns)
            .unwrap_or(f64::NAN);
        println!("\n{title} (per call; ratio = median / median of '{reference}')");
        println!(
            "{:<44} {:>9} {:>11} {:>11} {:>11} {:>8}",
            "", "samples", "median ns", "p99 ns", "max ns", "ratio"
        );
        for r in &self.rows {
            println!(
                "{:<44} {:>9} {:>11.0} {:>11.0} {:>11.0} {:>8.2}",
                r.name,
                r.samples,
                r.median_ns,
                r.p99_ns,
                r.max_ns,
                r.median_ns / base
            );
        }
    }

    /// The recorded rows.
    pub fn rows(&self) -> &[Stats] {
        &self.rows
    }
}
