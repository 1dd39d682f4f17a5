//! One 1 kHz tick of the walking pattern ([`walkmimic_core::pattern`]):
//! adaptation, stance FSM, marionette and footprints, reference ZMP and
//! preview control with the 1600-sample window, on a synthetic walk (a
//! 100 Hz human source: a new sample every tenth tick), and its parts.
use std::hint::black_box;
use std::time::Instant;
use walkmimic_benches::Sampler;
use walkmimic_core::human::{HumanSample, Segment, SegmentPose, VelocitySource};
use walkmimic_core::kinematics::{Data, Pose, forward_kinematics};
use walkmimic_core::model::Side;
use walkmimic_core::pattern::adapt::{AdaptParams, Adapter};
use walkmimic_core::pattern::preview::{CartTable, PREVIEW, PreviewGains, PreviewParams};
use walkmimic_core::pattern::stance::{StanceEstimator, StanceParams};
use walkmimic_core::pattern::{Pattern, PatternParams, RobotPattern};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

const RATE: f64 = 100.0;
const CYCLE: f64 = 1.1;

/// A walking human at `t`: each foot stands for 60 % of the cycle and
/// swings (bell-shaped speed, 0.75 m per swing) for 40 %, the other foot
/// half a cycle later; pelvis at 0.68 m/s.
fn sample(t: f64) -> HumanSample {
    let mut s = HumanSample::zero(t);
    s.velocity_source = VelocitySource::Measured;
    s.set_segment(
        Segment::Pelvis,
        SegmentPose {
            position: [0.75 / CYCLE * t, 0.0, 0.95],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
    );
    for side in Side::BOTH {
        let i = side.index();
        let lag = if side == Side::Left { 0.5 } else { 0.0 };
        let phase = (t / CYCLE + lag).rem_euclid(1.0);
        let cycles = (t / CYCLE + lag).floor();
        let w = 2.0 * std::f64::consts::PI * phase;
        let (x, speed) = if phase < 0.6 {
            (0.75 * cycles, 0.0)
        } else {
            let u = (phase - 0.6) / 0.4;
            let s = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
            (
                0.75 * (cycles + s),
                0.75 * std::f64::consts::PI / 2.0 * (std::f64::consts::PI * u).sin()
                    / (0.4 * CYCLE),
            )
        };
        let y = if side == Side::Left { 0.1 } else { -0.1 };
        s.feet[i].position = [x, y, 0.1];
        s.toes[i].position = [x + 0.15, y, 0.03];
        s.feet[i].velocity = [speed, 0.0, 0.0];
        s.toes[i].velocity = [speed, 0.0, 0.0];
        s.legs[i] = [
            0.3 * w.sin(),
            0.03,
            0.0,
            0.35 + 0.35 * (w + 0.5).sin(),
            0.1 * w.cos(),
            0.02,
        ];
    }
    s
}

/// A pattern that has walked `seconds` (delay line full, footprints known).
fn walked(seconds: f64) -> (Box<RobotPattern>, usize) {
    let mut p: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    p.init(&MODEL, &ROBOT, &PatternParams::DEFAULT)
        .expect("init");
    let ticks = (seconds * 1000.0) as usize;
    for k in 0..ticks {
        let _ = p.step(&sample(source_time(k))).expect("step");
    }
    (p, ticks)
}

fn source_time(tick: usize) -> f64 {
    (tick as f64 * 0.001 * RATE).floor() / RATE
}

#[divan::bench]
fn pattern_tick(b: divan::Bencher) {
    let (mut p, mut k) = walked(4.0);
    b.bench_local(|| {
        k += 1;
        p.step(black_box(&sample(source_time(k)))).expect("step")
    });
}

#[divan::bench]
fn preview_step(b: divan::Bencher) {
    let mut g = Box::new(PreviewGains::ZERO);
    g.compute(&PreviewParams::DEFAULT, 0.001).expect("gains");
    let refs: Vec<[f64; 2]> = (0..PREVIEW).map(|k| [k as f64 * 1e-3, 0.1]).collect();
    let mut c = CartTable::at_rest([0.0, 0.1]);
    b.bench_local(|| c.step(&g, black_box([0.0, 0.1]), (black_box(&refs), &[])));
}

fn main() {
    divan::main();
    let mut s = Sampler::default();
    // Full tick: per-tick times over 30 s of walking after the delay line
    // filled (ticks with a new source sample and those without, mixed as
    // they come at 100 Hz).
    let (mut p, k0) = walked(4.0);
    let mut all = Vec::new();
    let mut with_sample = Vec::new();
    for k in k0..k0 + 30_000 {
        let smp = sample(source_time(k));
        let new = source_time(k) != source_time(k - 1);
        let t = Instant::now();
        black_box(p.step(black_box(&smp)).expect("step"));
        let ns = t.elapsed().as_nanos() as f64;
        all.push(ns);
        if new {
            with_sample.push(ns);
        }
    }
    s.push("pattern tick (all ticks)", all);
    s.push("pattern tick with a new 100 Hz sample", with_sample);
    // Parts.
    let mut a: Adapter<NQ> = Adapter::EMPTY;
    a.init(&MODEL, &ROBOT, &AdaptParams::DEFAULT, 0.001)
        .expect("adapter");
    let legs = sample(0.3).legs;
    s.run("adaptation, 12 joints (eq. 1)", 200_000, || {
        a.step_human(black_box(&legs))
    });
    let mut est = StanceEstimator::new(&StanceParams::DEFAULT).expect("stance");
    let mut t = 0.0;
    s.run("stance detectors + FSM, one source sample", 200_000, || {
        t += 1.0 / RATE;
        est.push(black_box(&sample(t)), |c| {
            black_box(c);
        })
    });
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    let q = nalgebra::SVector::<f64, NQ>::from_column_slice(p.front_q());
    s.run("marionette forward kinematics", 200_000, || {
        forward_kinematics(
            &MODEL,
            &mut data,
            black_box(&Pose::identity()),
            black_box(&q),
        )
    });
    let td = p.front_time() - 0.8;
    s.run("reference ZMP at one time", 200_000, || {
        p.zmp_reference(black_box(td))
    });
    let mut g = Box::new(PreviewGains::ZERO);
    g.compute(&PreviewParams::DEFAULT, 0.001).expect("gains");
    let refs: Vec<[f64; 2]> = (0..PREVIEW).map(|k| [k as f64 * 1e-3, 0.1]).collect();
    let mut c = CartTable::at_rest([0.0, 0.1]);
    s.run(
        "preview control step (2 axes, 1600 samples)",
        200_000,
        || c.step(&g, black_box([0.0, 0.1]), (black_box(&refs), &[])),
    );
    let t0 = Instant::now();
    let mut g2 = Box::new(PreviewGains::ZERO);
    g2.compute(&PreviewParams::DEFAULT, 0.001).expect("gains");
    println!(
        "start-up: Riccati ({} iterations) + preview gains in {:.2} ms",
        g2.iterations,
        t0.elapsed().as_secs_f64() * 1e3
    );
    s.print(
        &format!(
            "walking pattern of {} (NQ = {NQ}, preview {PREVIEW}, {} kB)",
            MODEL.name,
            std::mem::size_of::<RobotPattern>() / 1024
        ),
        "pattern tick (all ticks)",
    );
}
