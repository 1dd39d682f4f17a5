//! `walkmimic rt-check [--duration S]`: a cyclictest-style measurement of
//! this machine's wake-up latency at the control period, on a thread set up
//! exactly like the control thread of `walkmimic run` (mlockall, CPU
//! affinity, SCHED_FIFO, 1 ns timer slack, absolute `clock_nanosleep`
//! deadlines); prints a histogram.
use crate::rt::{Periodic, RtBuilder, TickStats, monotonic_ns};

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// How long to measure (s).
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub duration: f64,
    /// Period (µs).
    #[arg(long, value_name = "US", default_value_t = 1000)]
    pub period_us: u64,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub rt: super::RtArgs,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Bin edges of the printed histogram (µs).
const EDGES_US: [u64; 16] = [
    0,
    5,
    10,
    20,
    50,
    100,
    200,
    500,
    1_000,
    2_000,
    5_000,
    10_000,
    20_000,
    50_000,
    100_000,
    u64::MAX,
];

/// Runs it.
pub fn run(a: Args) -> super::CliResult {
    if !(a.duration > 0.0 && a.duration.is_finite() && a.duration <= 86_400.0) {
        return Err(format!("--duration {} is not in (0, 86400] s", a.duration).into());
    }
    if !(10..=1_000_000).contains(&a.period_us) {
        return Err(format!("--period-us {} is not in 10..=1000000", a.period_us).into());
    }
    let cfg = a.rt.config("walkmimic-rtchk")?;
    let period_ns = a.period_us as i64 * 1000;
    let n = (a.duration * 1e9 / period_ns as f64).ceil() as u64;
    let handle = RtBuilder::new(cfg).spawn(move |setup| {
        let mut stats = Box::new(TickStats::new(period_ns));
        let mut timer = Periodic::start(period_ns);
        for _ in 0..n {
            let w = timer.wait();
            stats.record(&w, monotonic_ns());
        }
        (stats, setup.warnings(), setup.to_json())
    })?;
    let (stats, warnings, setup) = handle
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))?;
    let h = &stats.latency;
    let mut bins = Vec::new();
    for w in EDGES_US.windows(2) {
        let (lo, hi) = (w[0] * 1000, w[1].saturating_mul(1000));
        let c: u64 = h
            .buckets()
            .filter(|b| b.0 >= lo && b.0 < hi)
            .map(|b| b.2)
            .sum();
        bins.push((w[0], w[1], c));
    }
    if a.json {
        let mut j = stats.to_json();
        j["rt"] = setup;
        j["rt_warnings"] = serde_json::json!(warnings);
        j["histogram_us"] = serde_json::json!(
            bins.iter()
                .map(|(lo, hi, c)| serde_json::json!({"from": lo, "to": if *hi == u64::MAX { serde_json::Value::Null } else { serde_json::json!(hi) }, "count": c}))
                .collect::<Vec<_>>()
        );
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    for w in &warnings {
        println!("warning: {w}");
    }
    println!(
        "rt-check: {} wake-ups at {} µs ({}), {:.1} s",
        stats.ticks,
        a.period_us,
        if warnings.is_empty() {
            "real-time set-up complete"
        } else {
            "WITHOUT full real-time set-up"
        },
        a.duration
    );
    let us = |ns: u64| ns as f64 / 1000.0;
    println!(
        "latency µs: min {:.1}  mean {:.1}  p50 {:.1}  p99 {:.1}  p99.9 {:.1}  max {:.1}",
        us(h.min_ns()),
        h.mean_ns() / 1000.0,
        us(h.quantile_ns(0.5)),
        us(h.quantile_ns(0.99)),
        us(h.quantile_ns(0.999)),
        us(h.max_ns())
    );
    println!(
        "overruns (a wake-up later than one period): {}, deadlines missed: {}",
        stats.overruns, stats.missed_deadlines
    );
    let max = bins.iter().map(|b| b.2).max().unwrap_or(1).max(1);
    for (lo, hi, c) in &bins {
        let label = if *hi == u64::MAX {
            format!(">= {lo} µs")
        } else {
            format!("{lo}..{hi} µs")
        };
        let bar = if *c == 0 {
            0
        } else {
            1 + (49.0 * (*c as f64).ln_1p() / (max as f64).ln_1p()) as usize
        };
        println!("{label:>16} {c:>9} {}", "#".repeat(bar));
    }
    Ok(())
}
