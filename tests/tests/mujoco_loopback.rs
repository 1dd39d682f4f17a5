//! End to end on loopback with MuJoCo as the robot: each recording of
//! `$WALKMIMIC_DATA`, streamed by the replay streamer to `walkmimic run
//! --input udp://127.0.0.1:PORT --robot mujoco` in this process, the same
//! stream and comparison as `run_loopback.rs` (whose doc says how the
//! stream is cut and why the stale timeout is 400 ms). The comparison is
//! `walkmimic sim --physics mujoco` on the same stream from the sample the
//! run began imitating at.
//!
//! Each test (one per recording, `walk_tests!`) checks what the real-time host guarantees on any
//! robot (the run imitates until the stream ends, stops safely, every
//! command within the limits), then the walking: the robot takes as many
//! steps as the person, does not fall, keeps its measured ZMP within 2 cm
//! of the support polygon on 90 % of its walking ticks, and its knee μ (of
//! the encoders) is within 10 % of the simulation's. A run whose walking
//! falls short while the machine stalled is run again, up to three runs (as in
//! `run_loopback.rs`). Measured in three runs of each (2026-12-21): all
//! walk to the end, ZMP within 2 cm on 96.4-99.6 % of the walking ticks,
//! knee μ 4.5 % below to 2.9 % above the simulation's. Before the
//! imitation's swing followed the planned path
//! (`TrackerParams::imitation_swing`) the left turn fell in every run
//! (the stance sole, landed on its toe edge, spun on one contact point)
//! and dataset-2 walk 1 in 3 of 5.
//!
//! `cargo test -p walkmimic-tests --features mujoco --test mujoco_loopback`
//! after `bash host/mujoco-setup.sh`, with `WALKMIMIC_DATA` set.
mod mujoco_common;
mod run_common;
use mujoco_common::mujoco_with;
use run_common::*;
use walkmimic::mujoco::run::PhysicsOptions;
use walkmimic::safety::DEFAULT_ACCELERATION;

/// The live run and its comparison; asserts the host's guarantees and
/// returns what of the walking failed, with the run's stall (see
/// [`stalled`]).
fn e2e(name: &str) -> (Vec<String>, Option<(u64, u64)>) {
    let live = live_run("mujoco", name);
    let sim = mujoco_with(
        &live.from,
        live.sim_options,
        PhysicsOptions {
            frame_interval: 0,
            // the run stops STALE_S and the walk's finish after the stream's end; so does the
            // simulation compared with it (its default rest would add 2 s
            // more of the person's walk to its knee mu)
            rest: 0.0,
            ..PhysicsOptions::default()
        },
    );
    let (j, last, strikes) = (&live.json, live.last, live.strikes);
    let sim_mu = sim.metrics.knee.knee_mu();
    let steps = run_steps(j);
    let mu = j["knee_mu"].as_f64().unwrap_or(f64::NAN);
    let within = zmp_within_2cm(j);
    println!(
        "{name} (MuJoCo): run steps {steps} (person {strikes} strikes, sim {}), fall {} (sim {}), knee mu run {mu:.4} sim {sim_mu:.4}, ZMP within 2 cm {:.1} %, shaper clamped {} ticks, missed deadlines {} (run late {}), cpu p99 {} us",
        sim.result.steps[0] + sim.result.steps[1],
        j["mujoco"]["fall"],
        sim.metrics
            .fall
            .as_ref()
            .map_or("none".to_string(), |f| format!(
                "{:.3} s ({})",
                f.time, f.reason
            )),
        100.0 * within,
        j["shaper"]["shaped_ticks"],
        j["missed_deadlines"],
        j["caught_up"],
        j["cpu_us"]["p99"],
    );
    // what the real-time host guarantees, whatever the physics does
    assert_walked_until_the_stream_ended(j, last);
    assert_within_limits(j, DEFAULT_ACCELERATION);
    // then the walking
    let mut failures = Vec::new();
    if !j["mujoco"]["fall"].is_null() {
        failures.push(format!("the robot fell: {}", j["mujoco"]["fall"]));
    }
    failures.extend(walking_failures(
        j,
        strikes,
        sim_mu,
        sim_zmp_within_2cm(&sim.result),
    ));
    (failures, stalled(j))
}

/// One recording's live run: the host's guarantees and the walking.
fn walks(name: &str) {
    walks_or_retry_when_stalled(name, e2e);
}

walk_tests!(walks);
