//! The cost of the MuJoCo physics per 1 kHz control tick, next to the
//! controller's own tick, in the closed loop of `walkmimic sim --physics
//! mujoco`: per tick `read` (encoders, F/T sensors reduced to the soles),
//! `Controller::step`, and `write` (servo commands, two 0.5 ms MuJoCo steps,
//! contact evaluation). Two phases: 10 s of standing (the controller
//! walking a standing pattern) and the first 3 s of the built-in walk
//! after the controller takes over. Ratios are to the controller's tick.
//!
//! `cargo bench -p walkmimic-benches --features mujoco --bench mujoco`
//! (after `bash host/mujoco-setup.sh`).
use std::hint::black_box;
use std::time::Instant;
use walkmimic::builtin::standing;
use walkmimic::joint::JointInterface;
use walkmimic::mujoco::run::{PhysicsOptions, robot_for};
use walkmimic::recording::Recording;
use walkmimic::sim::run_in_thread;
use walkmimic_benches::Sampler;
use walkmimic_core::control::controller::{Controller, ControllerParams};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::control::{Measurement, ZmpSource};
use walkmimic_core::robot::NQ;

#[divan::bench]
fn mujoco_tick_holding_the_standing_pose(bencher: divan::Bencher) {
    let mut controller = Box::new(Controller::EMPTY);
    controller
        .init(&ControllerParams::new(Mode::Imitation))
        .expect("controller");
    let mut robot = robot_for(&controller, &PhysicsOptions::default()).expect("MuJoCo model");
    let q: [f64; NQ] = controller.initial_pose().1;
    bencher.bench_local(|| robot.write(black_box(&q)).expect("write"));
}

/// Per-tick times (ns) of read, controller step and write over `ticks`
/// ticks from `from` s on.
fn closed_loop(recording: &Recording, mode: Mode, from: f64, ticks: usize) -> [Vec<f64>; 3] {
    let mut controller = Box::new(Controller::EMPTY);
    controller
        .init(&ControllerParams::new(mode))
        .expect("controller");
    let mut robot = robot_for(&controller, &PhysicsOptions::default()).expect("MuJoCo model");
    let dt = controller.params().tracker.qp.dt;
    let samples = &recording.samples;
    let t0 = samples[0].time;
    let mut next = 0;
    let mut current = samples[0];
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    let k0 = (from / dt).round() as usize;
    for k in 0..k0 + ticks {
        let t = k as f64 * dt;
        while next < samples.len() && samples[next].time - t0 <= t + 1e-12 {
            current = samples[next];
            next += 1;
        }
        let a = Instant::now();
        let state = robot.read().expect("read");
        let zmp = match state.wrenches {
            Some(w) => ZmpSource::Wrenches(w),
            None => ZmpSource::None,
        };
        let m = Measurement { q: state.q, zmp };
        let b = Instant::now();
        let o = controller.step(black_box(&current), &m).expect("step");
        let c = Instant::now();
        robot.write(&o.q_cmd).expect("write");
        let d = Instant::now();
        if k >= k0 {
            out[0].push((b - a).as_nanos() as f64);
            out[1].push((c - b).as_nanos() as f64);
            out[2].push((d - c).as_nanos() as f64);
        }
    }
    out
}

fn main() {
    divan::main();
    run_in_thread(|| {
        let mut s = Sampler::default();
        let stand = standing(14.0).expect("standing recording");
        let [read, step, write] = closed_loop(&stand, Mode::Imitation, 2.0, 10_000);
        s.push("controller tick, standing (Controller::step)", step);
        s.push("MuJoCo write, standing (2 x mj_step + contacts)", write);
        s.push("MuJoCo read, standing (encoders + F/T)", read);
        let walk = walkmimic::builtin::generate(&Default::default()).expect("built-in human");
        let [read, step, write] = closed_loop(&walk, Mode::Imitation, 1.7, 3_000);
        s.push("controller tick, walking (Controller::step)", step);
        s.push("MuJoCo write, walking", write);
        s.push("MuJoCo read, walking", read);
        s.print(
            "MuJoCo physics vs the controller, per 1 kHz tick",
            "controller tick, standing (Controller::step)",
        );
    });
}
