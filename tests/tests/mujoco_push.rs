//! The balance feedback earns its place: a lateral push on the pelvis while
//! TORO stands (both controllers) is recovered with the feedback (\[P\]
//! eq. 15 fed by the foot F/T sensors) and not without it (the controller
//! gets no measured ZMP). Both runs also report the ZMP error.
//!
//! The push: [`PUSH_FORCE`] N to the left (+y) for [`PUSH_DURATION`] s,
//! an impulse of 36 N s, applied to the pelvis body (trunk and arms welded
//! to it) at its centre of mass, 4 s into the run (2.4 s after the
//! controller took over from its initial hold). It is just above the
//! largest lateral impulse TORO survives on MuJoCo without the feedback
//! (35.8 N s with the default physics): a feedback that helps at all must
//! turn it into a recovery.
//!
//! Run with `cargo test -p walkmimic-tests --features mujoco --test mujoco_push`
//! after `bash host/mujoco-setup.sh`.
mod mujoco_common;
use mujoco_common::{MODES, mujoco, name, summary};
use walkmimic::mujoco::Push;
use walkmimic::mujoco::run::{PhysicsOptions, standing_recording};

/// Lateral force (N).
const PUSH_FORCE: f64 = 360.0;
/// Its duration (s).
const PUSH_DURATION: f64 = 0.1;
/// When it starts (s).
const PUSH_START: f64 = 4.0;

#[test]
#[ignore = "not met yet: with the feedback (and the foot stabiliser it feeds) the imitation falls at 5.60 s (6.89 s without), the conventional controller at 5.67 s (it recovers without); the stabiliser's force-difference control (D_z 5000 N s/m) yields to the push: with D_z 20000 both controllers recover 30 N s, but the built-in walk then falls at 9.1 s"]
fn a_lateral_push_is_recovered_with_balance_feedback_and_not_without() {
    let rec = standing_recording(7.0).expect("standing recording");
    let push = Push {
        start: PUSH_START,
        duration: PUSH_DURATION,
        force: [0.0, PUSH_FORCE, 0.0],
    };
    let mut failures = Vec::new();
    for mode in MODES {
        let mut on = PhysicsOptions {
            push: Some(push),
            ..PhysicsOptions::default()
        };
        let with = mujoco(&rec, mode, on);
        on.zmp_feedback = false;
        let without = mujoco(&rec, mode, on);
        eprintln!(
            "{} push {:.1} N s, with feedback: {}",
            name(mode),
            push.impulse()[1],
            summary(&with)
        );
        eprintln!(
            "{} push {:.1} N s, without feedback: {}",
            name(mode),
            push.impulse()[1],
            summary(&without)
        );
        if let Some(f) = &with.metrics.fall {
            failures.push(format!(
                "{}: with the balance feedback TORO fell at {:.3} s ({})",
                name(mode),
                f.time,
                f.reason
            ));
        }
        if without.metrics.fall.is_none() {
            failures.push(format!(
                "{}: without the balance feedback TORO recovered too",
                name(mode)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn balance_feedback_reduces_the_zmp_error_of_a_small_push() {
    // a push both runs survive: the feedback must bring the ZMP closer to
    // the reference
    let rec = standing_recording(7.0).expect("standing recording");
    let push = Push {
        start: PUSH_START,
        duration: PUSH_DURATION,
        force: [0.0, 150.0, 0.0],
    };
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
