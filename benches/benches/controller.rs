//! One 1 kHz tick of [`Controller::step`] (pattern, foot control, balance,
//! the cascaded QPs) on a real recorded walk, driving the kinematic plant
//! exactly as `walkmimic sim` does, for both controllers; and, measured in
//! the same run, the parts the tick is made of, for the cost split.
//!
//! The recording is read from `$WALKMIMIC_DATA` (the recordings of
//! `../shared/mocap`; `.ci/run` sets it), like the tests: run with
//! `WALKMIMIC_DATA=../shared/mocap cargo bench -p walkmimic-benches --bench controller`.
//!
//! `Controller::step` is one call into `no_std` code that cannot read a
//! clock, so the split is measured from outside: the pattern alone (a
//! second [`Pattern`] fed the same 1 kHz samples) and the tracker's
//! kinematics alone (forward kinematics, the centroidal map and the two
//! sole Jacobians at the commanded configurations, and the forward
//! kinematics and sole Jacobians a tick ahead that row the feet in
//! contact over the tick, `TrackerParams::contact_over_tick`) are timed on
//! their own; "QPs and the rest" is the median tick less those medians.
//! The imitation runs a second time with the contact rows at the tick's
//! start (`contact_over_tick` off), the peer of its first row.
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;
use walkmimic::recording::{self, Recording};
use walkmimic::sim::{SimOptions, run_in_thread, simulate};
use walkmimic_benches::{Sampler, quantile};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::human::HumanSample;
use walkmimic_core::kinematics::{
    Data, Pose, centroidal_map, forward_kinematics, frame_jacobian, frame_placement,
};
use walkmimic_core::pattern::{Pattern, PatternParams, RobotPattern};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

const RECORDING: &str = "dataset-2_walk_normal_001.bvh";

fn recording() -> (String, Recording) {
    let dir = std::env::var_os("WALKMIMIC_DATA").unwrap_or_else(|| {
        panic!(
            "WALKMIMIC_DATA is not set: point it at the recordings (../shared/mocap), e.g. \
             WALKMIMIC_DATA=../shared/mocap cargo bench -p walkmimic-benches --bench controller"
        )
    });
    let path = PathBuf::from(dir).join(RECORDING);
    let rec = recording::load(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (is WALKMIMIC_DATA right?)", path.display()));
    (path.display().to_string(), rec)
}

/// The human sample the sim loop hands the controller at each tick.
fn samples_per_tick(rec: &Recording, ticks: usize) -> Vec<HumanSample> {
    let t0 = rec.samples[0].time;
    let mut next = 0;
    let mut current = rec.samples[0];
    (0..ticks)
        .map(|k| {
            let t = k as f64 * 1e-3;
            while next < rec.samples.len() && rec.samples[next].time - t0 <= t + 1e-12 {
                current = rec.samples[next];
                next += 1;
            }
            current
        })
        .collect()
}

fn main() {
    let (name, rec) = recording();
    let mut s = Sampler::default();
    let mut notes = Vec::new();
    let mut walking_q: Vec<[f64; NQ]> = Vec::new();
    let mut n_ticks = 0;
    for mode in [Mode::Imitation, Mode::Conventional] {
        let r = rec.clone();
        let sim = run_in_thread(move || simulate(&r, &SimOptions::new(mode)).expect("simulate"));
        let label = match mode {
            Mode::Imitation => "imitation",
            Mode::Conventional => "conventional",
        };
        let walking: Vec<_> = sim.ticks.iter().filter(|t| t.walking).collect();
        let all: Vec<f64> = walking.iter().map(|t| t.tick_ns as f64).collect();
        let two: Vec<f64> = walking
            .iter()
            .filter(|t| t.cascaded)
            .map(|t| t.tick_ns as f64)
            .collect();
        let one: Vec<f64> = walking
            .iter()
            .filter(|t| !t.cascaded)
            .map(|t| t.tick_ns as f64)
            .collect();
        let mut iters: Vec<f64> = walking.iter().map(|t| t.iterations as f64).collect();
        iters.sort_by(f64::total_cmp);
        notes.push(format!(
            "{label}: QP iterations per walking tick: mean {:.2}, median {}, p99 {}, max {} \
             ({} ticks, {} with two QPs)",
            iters.iter().sum::<f64>() / iters.len().max(1) as f64,
            quantile(&iters, 0.5),
            quantile(&iters, 0.99),
            iters.last().copied().unwrap_or(f64::NAN),
            walking.len(),
            two.len()
        ));
        s.push(&format!("Controller::step, {label}"), all);
        if mode == Mode::Imitation {
            let r = rec.clone();
            let mut o = SimOptions::new(mode);
            o.controller.tracker.contact_over_tick = false;
            let at_start = run_in_thread(move || simulate(&r, &o).expect("simulate"));
            s.push(
                "  imitation, contact rows at the tick's start",
                at_start
                    .ticks
                    .iter()
                    .filter(|t| t.walking)
                    .map(|t| t.tick_ns as f64)
                    .collect(),
            );
            s.push("  imitation, ticks with two QPs (switch)", two);
            s.push("  imitation, ticks with one QP", one);
            walking_q = walking.iter().map(|t| t.q).collect();
            n_ticks = sim.ticks.len();
        }
    }

    // The pattern alone, on the same samples.
    let per_tick = samples_per_tick(&rec, n_ticks);
    let mut p: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    p.init(&MODEL, &ROBOT, &PatternParams::DEFAULT)
        .expect("pattern init");
    let mut pattern_ns = Vec::with_capacity(per_tick.len());
    for smp in &per_tick {
        let t = Instant::now();
        black_box(p.step(black_box(smp)).expect("pattern step"));
        pattern_ns.push(t.elapsed().as_nanos() as f64);
    }
    s.push("pattern tick, same samples", pattern_ns);

    // The tracker's kinematics at the commanded configurations: at the
    // tick's start, and a tick ahead (contact_over_tick: FK and the
    // contact soles' Jacobians).
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    let mut jac = nalgebra::SMatrix::<f64, 6, NV>::zeros();
    for (label, at_start) in [
        ("kinematics: FK, A_G, 2 sole Jacobians", true),
        ("kinematics a tick ahead: FK, 2 sole Jacobians", false),
    ] {
        let mut ns = Vec::with_capacity(walking_q.len());
        for q in &walking_q {
            let q = nalgebra::SVector::<f64, NQ>::from_column_slice(q);
            let t = Instant::now();
            forward_kinematics(&MODEL, &mut data, &Pose::identity(), black_box(&q)).expect("fk");
            if at_start {
                centroidal_map(&MODEL, &mut data);
            }
            for leg in &ROBOT.legs {
                frame_jacobian(&MODEL, &data, leg.sole_frame, &mut jac).expect("jacobian");
                if at_start {
                    black_box(frame_placement(&MODEL, &data, leg.sole_frame).expect("placement"));
                }
            }
            ns.push(t.elapsed().as_nanos() as f64);
            black_box(&jac);
        }
        s.push(label, ns);
    }

    let med = |n: &str| {
        s.rows()
            .iter()
            .find(|r| r.name == n)
            .map_or(f64::NAN, |r| r.median_ns)
    };
    let step = med("Controller::step, imitation");
    let pattern = med("pattern tick, same samples");
    let kin = med("kinematics: FK, A_G, 2 sole Jacobians")
        + med("kinematics a tick ahead: FK, 2 sole Jacobians");
    s.print(
        &format!(
            "Controller::step on {name} through the kinematic plant (walking ticks; {} kB controller)",
            std::mem::size_of::<walkmimic_core::control::controller::Controller>() / 1024
        ),
        "Controller::step, imitation",
    );
    println!(
        "cost split of the median imitation tick {:.1} µs: pattern {:.1} µs ({:.0} %), \
         kinematics {:.1} µs ({:.0} %), QPs and the rest {:.1} µs ({:.0} %)",
        step / 1e3,
        pattern / 1e3,
        100.0 * pattern / step,
        kin / 1e3,
        100.0 * kin / step,
        (step - pattern - kin) / 1e3,
        100.0 * (step - pattern - kin) / step
    );
    for n in notes {
        println!("{n}");
    }
}
