//! The balance feedback earns its place: a lateral push on the pelvis while
//! TORO stands (both controllers) is recovered with the feedback and not
//! without it (the controller gets no measured ZMP: no \[P\] eq. 15 ZMP
//! term, no lean, no foot stabiliser, no hip strategy). Every run also
//! reports the ZMP error. Pushes act on the pelvis body (trunk and arms
//! welded to it) at its centre of mass, to the left (+y), and one shove
//! diagonally forward-left.
//!
//! # A steady push (someone leaning on the robot): recovered
//! [`STEADY_FORCE`] N, rising over [`STEADY_RAMP`] s from 4 s into the
//! run, held, and falling again over the last [`STEADY_RAMP`] s of
//! [`STEADY_DURATION`] s (an impulse of 600 N s). A steady force moves
//! the ZMP by `F h / (M g)` with the COM at rest; with the feedback the
//! controller estimates that shift from the foot sensors and leans into
//! it (the COM reference moves by up to 8 cm, `balance`'s module docs,
//! "External forces"), and its foot stabiliser is ten times stiffer while
//! the robot stands, so the feet do not yield to the steady torque.
//! Measured (the largest force stood, by bisection; 2026-12-22 to 5 N,
//! 2026-12-24 to 2 N with the lean's estimate held while the ZMP is on
//! the polygon's edge, see below):
//!
//! | controller | no feedback (12-22 / 12-24) | feedback (12-22) | feedback (12-24) |
//! |---|---|---|---|
//! | imitation | 85 / 86 N | 110 N | 108 N |
//! | conventional | 85 / 88 N | 120 N | 119 N |
//!
//! Since the conventional controller balances with the imitation's gains
//! (`BalanceGains::CONVENTIONAL`, later on 2026-12-24) it stands 116 N.
//!
//! Before the lean and the standing stiffening (a 2 s push without ramps)
//! the feedback made it far worse: 18.8 / 25.0 N with it, 81.2 / 81.2 N
//! without, the stabiliser's ankle damping turning the feet with the
//! torque, and eq. 15 moving the COM with the force.
//!
//! # A shove: recovered with the hip strategy
//! A lateral shove of [`PUSH_DURATION`] s, [`PUSH_START`] s into the run
//! (2.4 s after the controller took over from its initial hold), sized
//! against what the ankles can take at all. A push that gives the COM a
//! lateral velocity `v` is survivable with the feet where they are only
//! while the capture point `y + v/ω` (`ω = √(g/z)`, the linear inverted
//! pendulum) stays on the sole, so the impulse is bounded by `M ω d`, `d`
//! the distance from the COM to the far edge of the sole the push drives
//! it toward (0.16 m): 37.2 N s for the imitation (which stands with its
//! COM 1.02 m high), 39.1 N s for the conventional controller (0.92 m).
//! Standing on stiff position servos, TORO already takes nearly that
//! without any feedback (96 and 94 %,
//! `without_feedback_toro_takes_pushes_up_to_the_capture_point_bound`).
//!
//! With the feedback, while the measured ZMP sits on the polygon's edge,
//! the lean's force estimate holds and the trunk swings toward the fall
//! (`walkmimic_core::control::hip`): angular momentum brakes the COM
//! beyond what the ZMP on the edge can. The shove of the test is
//! [`SHOVE_SHARE`] of each controller's bound: 36.5 / 38.3 N s. Measured
//! (2026-12-24, the largest survived impulse by bisection to 0.1 N s):
//!
//! | controller | no feedback | feedback, before | lean held | + hip strategy |
//! |---|---|---|---|---|
//! | imitation | 35.8 N s | 28.4 N s | 35.3 N s | 36.9 N s |
//! | conventional | 36.8 N s | 27.5 N s | 36.6 N s | 38.7 N s |
//!
//! (the column "before" to 0.5 N s; with the imitation's balance gains,
//! later the same day, the conventional controller stands 38.5 N s, and
//! 38.6 N s with its physical-robot stabiliser.)
//! Before, the lean read the edge the robot pivoted on as a steady force,
//! leaned the COM reference 5 cm away from it, and on the way back TORO
//! tipped over the other foot (a 30 N s shove: over the right foot 2.9 s
//! later). The same test also shoves the robot with the feedback from 5
//! N s up, so the hip strategy is seen not to topple it after the smaller
//! shoves it would have stood anyway (a swing of 0.4 rad at 40 rad/s²
//! did that to the imitation from 15 N s on, its trunk overshooting to
//! 23°).
//!
//! # A diagonal shove: toward a corner
//! The same shove at 45° between forward and left drives the COM toward
//! the front outer corner of the left sole. The hip strategy swings the
//! trunk out through the polygon's boundary where the ZMP is nearest it
//! (the diagonal round the corner). Measured (2026-12-24, by bisection to
//! 0.1 N s): with the feedback 30.7 N s (imitation) and 33.1 N s
//! (conventional), without it 28.8 / 30.1 N s; with the direction taken
//! from the reference ZMP to the measured one and the tilt's limits per
//! axis, as the hip strategy was first built, 29.4 / 32.2 N s (the
//! conventional controller with the imitation's balance gains: 33.0 N s).
//! The test shoves at [`DIAGONAL_SHOVE`], between the two.
//!
//! Run with `cargo test -p walkmimic-tests --features mujoco --test mujoco_push`
//! after `bash host/mujoco-setup.sh`.
mod mujoco_common;
use mujoco_common::{MODES, mujoco, name, summary};
use walkmimic::builtin::standing;
use walkmimic::mujoco::Push;
use walkmimic::mujoco::run::{PhysicsOptions, PhysicsRun};
use walkmimic::recording::Recording;
use walkmimic_core::control::balance::GRAVITY;
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::robot::ROBOT;

/// The shove's impulse as a share of the capture-point bound.
const SHOVE_SHARE: f64 = 0.98;
/// The smaller shoves the feedback must stand too (N s).
const SMALL_SHOVES: [f64; 7] = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 33.0];
/// The diagonal shove (N s; imitation, conventional), 45° between
/// forward and left.
const DIAGONAL_SHOVE: [f64; 2] = [29.8, 31.6];
/// Directions of a shove (unit, world x, y).
const LEFT: [f64; 2] = [0.0, 1.0];
/// 45° between forward and left.
const FORWARD_LEFT: [f64; 2] = [core::f64::consts::FRAC_1_SQRT_2; 2];
/// A shove's duration (s).
const PUSH_DURATION: f64 = 0.1;
/// When a push starts (s).
const PUSH_START: f64 = 4.0;

/// The steady push: its force at full strength (N, to the left).
const STEADY_FORCE: f64 = 100.0;
/// Its whole duration (s).
const STEADY_DURATION: f64 = 8.0;
/// Its rise and fall (s). It starts at [`PUSH_START`] too.
const STEADY_RAMP: f64 = 2.0;

#[test]
fn a_steady_lateral_push_is_recovered_with_balance_feedback_and_not_without() {
    // someone leaning on TORO (the module docs' first table): 100 N, where
    // without the feedback it takes 85 N and with it 108 / 119 N
    let rec = standing(PUSH_START + STEADY_DURATION + 4.0).expect("standing recording");
    let push = Push {
        start: PUSH_START,
        duration: STEADY_DURATION,
        force: [0.0, STEADY_FORCE, 0.0],
        ramp: STEADY_RAMP,
    };
    let mut failures = Vec::new();
    for mode in MODES {
        recovered_with_feedback_only(&rec, mode, push, "steady push", &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_lateral_shove_is_recovered_with_balance_feedback_and_not_without() {
    let rec = standing(7.0).expect("standing recording");
    let mut failures = Vec::new();
    for mode in MODES {
        let impulse = SHOVE_SHARE * capture_point_bound(&rec, mode);
        for small in SMALL_SHOVES {
            let with = mujoco(
                &rec,
                mode,
                PhysicsOptions {
                    push: Some(shove(small, LEFT)),
                    ..PhysicsOptions::default()
                },
            );
            eprintln!(
                "{} shove {small:.1} N s, with feedback: {}",
                name(mode),
                summary(&with)
            );
            failures.extend(fall_with_feedback(
                &with,
                mode,
                &format!("{small:.1} N s shove"),
            ));
        }
        recovered_with_feedback_only(
            &rec,
            mode,
            shove(impulse, LEFT),
            &format!("{impulse:.1} N s shove"),
            &mut failures,
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_diagonal_shove_is_recovered_with_balance_feedback_and_not_without() {
    let rec = standing(7.0).expect("standing recording");
    let mut failures = Vec::new();
    for (mode, impulse) in MODES.into_iter().zip(DIAGONAL_SHOVE) {
        recovered_with_feedback_only(
            &rec,
            mode,
            shove(impulse, FORWARD_LEFT),
            &format!("{impulse:.1} N s diagonal shove"),
            &mut failures,
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A shove of `impulse` (N s) along the unit vector `toward` (world x, y)
/// at [`PUSH_START`].
fn shove(impulse: f64, toward: [f64; 2]) -> Push {
    let f = impulse / PUSH_DURATION;
    Push::shove(
        PUSH_START,
        PUSH_DURATION,
        [f * toward[0], f * toward[1], 0.0],
    )
}

/// The capture-point bound `M ω d` (N s) of a shove to the left, from
/// the robot as it stands (without feedback) when the shove comes.
fn capture_point_bound(rec: &Recording, mode: Mode) -> f64 {
    let open = PhysicsOptions {
        zmp_feedback: false,
        ..PhysicsOptions::default()
    };
    let quiet = mujoco(rec, mode, open);
    let at = quiet
        .ticks
        .iter()
        .find(|t| t.t >= PUSH_START)
        .expect("a tick at the push");
    let mass = quiet.robot.model().body_subtreemass()[0];
    let omega = (GRAVITY / at.com[2]).sqrt();
    // the push is toward +y: to the far edge of the left sole
    let d = at.sole[1][1] + ROBOT.legs[1].sole.y_max - at.com[1];
    let bound = mass * omega * d;
    eprintln!(
        "{}: capture-point bound {bound:.1} N s (M {mass:.1} kg, COM {:.3} m high, {d:.3} m from the edge)",
        name(mode),
        at.com[2]
    );
    bound
}

/// Adds to `failures` unless `mode` stands `push` with the balance
/// feedback and falls without it.
fn recovered_with_feedback_only(
    rec: &Recording,
    mode: Mode,
    push: Push,
    what: &str,
    failures: &mut Vec<String>,
) {
    let on = PhysicsOptions {
        push: Some(push),
        ..PhysicsOptions::default()
    };
    let with = mujoco(rec, mode, on);
    let without = mujoco(
        rec,
        mode,
        PhysicsOptions {
            zmp_feedback: false,
            ..on
        },
    );
    for (feedback, run) in [("with", &with), ("without", &without)] {
        eprintln!(
            "{} {what}, {feedback} feedback: {}",
            name(mode),
            summary(run)
        );
    }
    failures.extend(fall_with_feedback(&with, mode, what));
    if without.metrics.fall.is_none() {
        failures.push(format!(
            "{}: without the balance feedback TORO stood the {what} too",
            name(mode)
        ));
    }
}

/// The failure of a run with the balance feedback that fell under `what`.
fn fall_with_feedback(run: &PhysicsRun, mode: Mode, what: &str) -> Option<String> {
    run.metrics.fall.as_ref().map(|f| {
        format!(
            "{}: with the balance feedback the {what} toppled TORO at {:.3} s ({})",
            name(mode),
            f.time,
            f.reason
        )
    })
}

#[test]
fn without_feedback_toro_takes_pushes_up_to_the_capture_point_bound() {
    // the stiff servos alone come within 10 % of what the feet can take
    // (the capture-point bound of the module docs), and not past it: the
    // room the shove test leaves the hip strategy
    let rec = standing(7.0).expect("standing recording");
    let mut failures = Vec::new();
    for mode in MODES {
        let bound = capture_point_bound(&rec, mode);
        let push = |impulse: f64| PhysicsOptions {
            push: Some(shove(impulse, LEFT)),
            zmp_feedback: false,
            ..PhysicsOptions::default()
        };
        let below = mujoco(&rec, mode, push(0.9 * bound));
        let above = mujoco(&rec, mode, push(1.05 * bound));
        eprintln!(
            "{}: without feedback at 90 % of the bound: fall {:?}; at 105 %: fall {:?}",
            name(mode),
            below.metrics.fall.as_ref().map(|f| f.time),
            above.metrics.fall.as_ref().map(|f| f.time)
        );
        if let Some(f) = &below.metrics.fall {
            failures.push(format!(
                "{}: {:.1} N s, 90 % of the capture-point bound, toppled TORO at {:.3} s ({})",
                name(mode),
                0.9 * bound,
                f.time,
                f.reason
            ));
        }
        if above.metrics.fall.is_none() {
            failures.push(format!(
                "{}: {:.1} N s, 105 % of the capture-point bound, did not topple TORO standing on its ankles",
                name(mode),
                1.05 * bound
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn balance_feedback_reduces_the_zmp_error_of_a_small_push() {
    // a push both runs survive: the feedback must bring the ZMP closer to
    // the reference
    let rec = standing(7.0).expect("standing recording");
    let push = shove(15.0, LEFT);
    for mode in MODES {
        let mut o = PhysicsOptions {
            push: Some(push),
            ..PhysicsOptions::default()
        };
        let with = mujoco(&rec, mode, o);
        o.zmp_feedback = false;
        let without = mujoco(&rec, mode, o);
        eprintln!("{} 15 N s, with: {}", name(mode), summary(&with));
        eprintln!("{} 15 N s, without: {}", name(mode), summary(&without));
        assert!(with.metrics.fall.is_none() && without.metrics.fall.is_none());
        assert!(
            with.metrics.zmp_error_rms < without.metrics.zmp_error_rms,
            "{}: ZMP error rms with feedback {:.4} m, without {:.4} m",
            name(mode),
            with.metrics.zmp_error_rms,
            without.metrics.zmp_error_rms
        );
    }
}
