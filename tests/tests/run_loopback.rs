//! End to end on loopback: each recording of `$WALKMIMIC_DATA`, streamed
//! by the replay streamer (as `walkmimic replay` does) to `walkmimic run
//! --input udp://127.0.0.1:PORT --robot kinematic` in this process.
//!
//! The stream is the recording up to the middle of its last double support,
//! then the person standing still for 2.5 s (so that the pattern, 1.6 s
//! behind, reaches the end of the walk), then nothing: the run stops on the
//! stale stream. The robot begins imitating at the person's first double
//! support after it reached its start pose; the comparison is `walkmimic
//! sim` on the same stream from that sample on, and the person's strikes
//! are counted from the end of the robot's walk-in (it joins the walk
//! standing: the person's steps of its first `ROBOT_WALK_IN` are not taken).
//!
//! The BVH clips are 30 Hz: the default stale timeout (100 ms, three
//! sample periods) is tested with the 100 Hz C3D in `run_faults.rs`; here
//! it is 400 ms, because these virtual machines stall for tens (now and
//! then more than a hundred) of milliseconds and a stall of the sender or
//! of the loop would end the walk early.
//!
//! Each test (one per recording, `walk_tests!`) checks what the real-time host guarantees (the run imitates
//! until the stream ends, finishes the walk onto both feet, stops safely,
//! every command within the limits, no tick's CPU time near the period),
//! then the walking quality the issue asks for: the robot takes the same
//! number of steps as the person, stays balanced (measured ZMP within 2 cm
//! of the support polygon on 90 % of the walking ticks) and its knee μ is
//! within 10 % of `walkmimic sim` on the same stream (a run that falls
//! short of it while the machine stalled is run again, up to three runs, see `walks`).
//! The kinematic robot is a simulation: the loop runs the periods a stall
//! made it miss (`RunOptions::catch_up`), so a stalled machine no longer
//! slows the robot's walk against the person's. Measured on this machine
//! while it missed 1 355-3 066 deadlines per run of 9 000-15 000 ticks: ZMP
//! within 2 cm on 99.5-99.9 % of the walking ticks, knee μ 1.4-4.4 % above
//! the simulation's (before the catch-up, CI measured +12 to +40 % and
//! 60-89 % within 2 cm on runs that missed a fifth of their deadlines).
mod run_common;
use run_common::*;
use serde_json::Value;
use walkmimic::safety::DEFAULT_ACCELERATION;
use walkmimic::sim::{run_in_thread, simulate};

struct E2e {
    name: String,
    run: Value,
    strikes: usize,
    sim_steps: u32,
    sim_knee_mu: f64,
    sim_zmp_within: f64,
}

fn e2e(name: &str) -> E2e {
    let live = live_run("kinematic", name);
    // walkmimic sim on the stream from the sample the run began imitating at
    let (from, options) = (live.from, live.sim_options);
    let sim = run_in_thread(move || simulate(&from, &options).unwrap());
    let (j, last, strikes) = (live.json, live.last, live.strikes);
    let out = E2e {
        name: name.to_string(),
        strikes,
        sim_steps: sim.steps[0] + sim.steps[1],
        sim_knee_mu: sim.metrics.knee_mu(),
        sim_zmp_within: sim_zmp_within_2cm(&sim),
        run: j,
    };
    let r = &out.run;
    println!(
        "{}: run steps {}+{} (person {} strikes, sim {}), knee mu run {:.4} sim {:.4}, ZMP within 2 cm run {}/{} sim {:.3}, missed deadlines {} (run late {}), shaper clamped {} ticks, max deviation {:.3} rad, cpu p99 {} us max {} us",
        out.name,
        r["steps"]["right"],
        r["steps"]["left"],
        out.strikes,
        out.sim_steps,
        r["knee_mu"].as_f64().unwrap_or(f64::NAN),
        out.sim_knee_mu,
        r["zmp_within_2cm_ticks"],
        r["zmp_ticks"],
        out.sim_zmp_within,
        r["missed_deadlines"],
        r["caught_up"],
        r["shaper"]["shaped_ticks"],
        r["shaper"]["max_deviation_rad"]
            .as_f64()
            .unwrap_or(f64::NAN),
        r["cpu_us"]["p99"],
        r["cpu_us"]["max"],
    );
    assert_walked_until_the_stream_ended(&out.run, last);
    // the run keeps the balance metric from the ZMP its controller measured
    // (the kinematic robot has foot sensors)
    assert!(
        out.run["zmp_ticks"].as_u64().unwrap_or(0) > 0,
        "{}: no walking tick had a measured ZMP",
        out.name
    );
    assert_within_limits(&out.run, DEFAULT_ACCELERATION);
    // the ticks' own CPU time stays well below the 1 ms period (in this
    // test build, at opt-level 1; the release build's p99 is ~40 µs, see
    // the controller benchmark)
    let p99 = out.run["cpu_us"]["p99"].as_f64().unwrap();
    assert!(p99 < 500.0, "p99 CPU time {p99} µs");
    out
}

/// The walking of one recording's live run ([`walking_failures`]; run
/// again when it falls short while the machine stalled; the host's
/// guarantees held on it: `e2e` asserted them).
fn walks(name: &str) {
    walks_or_retry_when_stalled(name, |n| {
        let e = e2e(n);
        let failures = walking_failures(&e.run, e.strikes, e.sim_knee_mu, e.sim_zmp_within);
        (failures, stalled(&e.run))
    });
}

walk_tests!(walks);
