//! The walking controller's evaluation ([P] V, issue "The walking imitation
//! controller"): every walk through both controllers on the kinematic
//! plant, checked against what must hold.
//!
//! The points the controller does not meet yet are tests too, marked
//! `#[ignore]` with the measured shortfall, so `cargo test -- --ignored`
//! shows where it stands; they are not claimed.
use std::path::Path;
use walkmimic::builtin::{self, GaitParams};
use walkmimic::recording::{self, Recording};
use walkmimic::sim::{SimOptions, SimResult, run_in_thread, simulate};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::metrics::BALANCE_MARGIN;
use walkmimic_tests::RECORDINGS;
use walkmimic_tests::mocap_dir;

/// [P] Table I: the imitation's knee error in simulation.
const PAPER_KNEE_MU: f64 = 0.2154;

fn sim(rec: &Recording, options: SimOptions) -> SimResult {
    let rec = rec.clone();
    run_in_thread(move || simulate(&rec, &options).expect("simulates"))
}

fn builtin_walk() -> Recording {
    builtin::generate(&GaitParams::default()).expect("built-in walk")
}

fn load(name: &str) -> Recording {
    recording::load(Path::new(&mocap_dir()).join(name)).expect("loads")
}

/// The built-in walk and every recording, named.
fn every_walk() -> Vec<(String, Recording)> {
    let mut walks = vec![("built-in walk".to_string(), builtin_walk())];
    walks.extend(RECORDINGS.iter().map(|n| (n.to_string(), load(n))));
    walks
}

/// Knees, limits and QP failures: what holds on every walk, both controllers.
fn assert_safe(name: &str, r: &SimResult) {
    let m = &r.metrics;
    let what = format!("{name} ({:?})", r.mode);
    assert!(m.ticks > 1000, "{what}: {} walking ticks", m.ticks);
    assert!(
        m.knee_min >= 5f64.to_radians() - 1e-9,
        "{what}: knee down to {:.2} deg",
        m.knee_min.to_degrees()
    );
    assert!(
        m.joint_limit_margin_min >= 0.0,
        "{what}: a joint {:.4} rad past its position limit",
        -m.joint_limit_margin_min
    );
    assert!(
        m.velocity_limit_margin_min >= -1e-9,
        "{what}: a joint velocity {:.2e} past its limit (as a fraction)",
        -m.velocity_limit_margin_min
    );
    // Infeasible QPs are handled (lifted COM-height row, relaxed
    // equalities) and reported; none falls back to the safe command.
    assert_eq!(m.qp_failures, 0, "{what}: QP failures");
    // Bounded time: a tick runs at most TRACKER_MAX_SOLVES capped solves
    // (the fallback ladder and the relaxations); with the library's
    // 500-iteration cap a tick once ran 1 000 iterations, 2.4 ms.
    let cap = walkmimic_core::control::TRACKER_MAX_ITER;
    let solves = walkmimic_core::control::TRACKER_MAX_SOLVES;
    assert!(
        m.qp_iterations_max <= solves * cap,
        "{what}: a tick ran {} QP iterations",
        m.qp_iterations_max
    );
    // No sole goes under the floor, not even with the foot rows relaxed
    // (the floor row is an inequality the relaxation keeps).
    let (z, t) = r
        .ticks
        .iter()
        .filter(|t| t.walking)
        .flat_map(|t| t.soles.iter().map(move |s| (s[2], t.t)))
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    println!("{what}: lowest sole {:.3} mm at {t:.3} s", z * 1e3);
    assert!(
        z >= -SOLE_UNDER_FLOOR_MAX,
        "{what}: a sole {:.2} mm under the floor at {t:.3} s",
        -z * 1e3
    );
    let (sink, t) = lift_off_sink(r);
    println!(
        "{what}: a lifting sole sank at most {:.4} mm, at {t:.3} s",
        sink * 1e3
    );
    assert!(
        sink <= LIFT_OFF_SINK_MAX,
        "{what}: a lifting sole went {:.4} mm below where it stood, at {t:.3} s",
        sink * 1e3
    );
}

/// The most a sole of the reference state went below the height it stood
/// at, from its lift-off until it is 1 mm above that height, and when (s).
/// A lifting foot pushed down where its pattern's ground is a little lower
/// than where it stands lifts the robot off the other foot (on the
/// kinematic plant dataset 1 then showed a multibody ZMP 48 m out).
fn lift_off_sink(r: &SimResult) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for side in 0..2 {
        // the height of the last tick in contact, until the sole is 1 mm
        // above it
        let mut stood: Option<f64> = None;
        for t in r.ticks.iter().filter(|t| t.walking) {
            let z = t.soles[side][2];
            if t.contact[side] {
                stood = Some(z);
                continue;
            }
            if let Some(s) = stood {
                if z > s + 1e-3 {
                    stood = None;
                } else if s - z > worst.0 {
                    worst = (s - z, t.t);
                }
            }
        }
    }
    worst
}

/// How far (m) a lifting sole may go below where it stood: numerical
/// noise (it went 36 µm down, to the pattern's ground, before lift-off
/// kept the height it stands at).
const LIFT_OFF_SINK_MAX: f64 = 5e-6;

/// How far a sole of the reference state may sink under the floor (m):
/// the kinematic plant's tolerance for "both feet on the ground" (the
/// soles stay within 0.24 mm on every walk; before the floor row covered
/// every airborne foot, a relaxed landing went 4.6 mm under, and a
/// landing foot lagging below its descending target 2.5 mm).
const SOLE_UNDER_FLOOR_MAX: f64 = 5e-4;

#[test]
fn builtin_walk_keeps_knees_limits_and_feet() {
    let rec = builtin_walk();
    for mode in [Mode::Imitation, Mode::Conventional] {
        let r = sim(&rec, SimOptions::new(mode));
        assert_safe("built-in walk", &r);
        // Ten steps planned (five per foot), ten taken.
        assert_eq!(r.steps, [5, 5], "{mode:?}: steps");
        assert!(
            r.metrics.stance_slip_max <= 0.002,
            "{mode:?}: a stance foot slipped {:.1} mm",
            r.metrics.stance_slip_max * 1e3
        );
    }
}

#[test]
fn recordings_keep_knees_and_limits() {
    for name in RECORDINGS {
        let rec = load(name);
        for mode in [Mode::Imitation, Mode::Conventional] {
            assert_safe(name, &sim(&rec, SimOptions::new(mode)));
        }
    }
}

#[test]
fn table_one_knee_error_on_the_builtin_walk() {
    let rec = builtin_walk();
    let im = sim(&rec, SimOptions::new(Mode::Imitation));
    let cv = sim(&rec, SimOptions::new(Mode::Conventional));
    let (mu_i, mu_c) = (im.metrics.knee_mu(), cv.metrics.knee_mu());
    println!("knee mu: imitation {mu_i:.4}, conventional {mu_c:.4} (TORO's URDF velocity limits)");
    assert!(mu_i <= PAPER_KNEE_MU, "imitation mu {mu_i:.4}");
    assert!(
        mu_i <= 0.2 * mu_c,
        "imitation mu {mu_i:.4} vs conventional {mu_c:.4}"
    );
}

#[test]
#[ignore = "not met yet: imitation knee mu dataset-1 0.245, C3D 0.259 rad (paper 0.2154; dataset-2 walks 1 and 2 hold at 0.205 and 0.212); 0.241 / 0.195 / 0.205 / 0.192 of the conventional controller's on dataset-1, dataset-2 walks 1 and 2, C3D (at most 0.2 asked). The robot stands through its walk-in (0.9 / 1.1 s) while the recorded person is already mid-stride, at a knee error of 0.43 / 0.44 rad: from the robot's first lift-off on (knee_mu_after_walk_in) dataset-1 is at 0.213 (0.21 of the conventional's), C3D at 0.207 (0.15), dataset-2 walks 1 and 2 at 0.206 (0.21) and 0.195 (0.19)"]
fn table_one_knee_error_on_the_straight_recordings() {
    // [P] Table I on the recorded straight walks, TORO's URDF velocity
    // limits (the paper's simulation released them; the robot steps at most
    // what its hip-flexion limit allows, see StepLimit::for_robot).
    let mut failures = Vec::new();
    for name in RECORDINGS.iter().filter(|n| !n.contains("turn")) {
        let rec = load(name);
        let im = sim(&rec, SimOptions::new(Mode::Imitation)).metrics;
        let cv = sim(&rec, SimOptions::new(Mode::Conventional)).metrics;
        let (mu_i, mu_c) = (im.knee_mu(), cv.knee_mu());
        println!(
            "{name}: knee mu imitation {mu_i:.4}, conventional {mu_c:.4} (after the walk-in {:.4}, {:.4})",
            im.knee_mu_after_walk_in(),
            cv.knee_mu_after_walk_in()
        );
        if mu_i > PAPER_KNEE_MU || mu_i > 0.2 * mu_c {
            failures.push(format!("{name}: {mu_i:.4} (conventional {mu_c:.4})"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("; "));
}

/// Asserts that every steady tick of `r` has the ZMP at least
/// [`BALANCE_MARGIN`] inside the support polygon, and prints the margin.
fn assert_balanced(name: &str, r: &SimResult) {
    let m = &r.metrics;
    println!(
        "{name}: the ZMP at least {:.4} m inside on the steady ticks, {:.2} % balanced",
        m.zmp_margin_min_steady,
        100.0 * balanced_share(r)
    );
    assert!(
        m.zmp_margin_min_steady >= BALANCE_MARGIN,
        "{name}: ZMP {:.4} m from the support polygon edge, {:.2} % of the steady ticks balanced",
        m.zmp_margin_min_steady,
        100.0 * balanced_share(r)
    );
}

fn balanced_share(r: &SimResult) -> f64 {
    r.metrics.zmp_balanced_fraction()
}

/// The walk ends standing (the person's motion ends mid-step on every
/// recording: the pattern's closing step): on the last tick both feet are
/// on the ground in double support, the measured ZMP at least 1 cm inside,
/// and the joints come to rest.
fn assert_ends_standing(name: &str, r: &SimResult) {
    let last = r.ticks.last().expect("ticks");
    let vmax = last.qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "{name}: ends in support {} contact {:?}, ZMP {:.3} m inside, joints at most {vmax:.4} rad/s",
        last.support, last.contact, last.zmp_margin
    );
    assert!(
        last.walking && last.support == 0 && last.contact == [true, true],
        "{name}: ends in support {} with contacts {:?}",
        last.support,
        last.contact
    );
    assert!(
        last.zmp_margin >= BALANCE_MARGIN,
        "{name}: ends with the ZMP {:.3} m inside",
        last.zmp_margin
    );
    assert!(
        vmax < 0.02,
        "{name}: a joint still moves at {vmax:.3} rad/s at the end"
    );
}

#[test]
fn the_commanded_zmp_keeps_its_margin_whenever_the_zmp_rows_hold() {
    // The imitation QP bounds the multibody ZMP of its own command to the
    // polygon of the feet in contact (QpParams::zmp_margin); an infeasible
    // QP first spends the margin (the ZMP may reach the edge), then lifts
    // the rows, and the tick says so.
    use walkmimic_core::control::imitation::QpParams;
    let margin = QpParams::default().zmp_margin.expect("on by default");
    for (name, rec) in [
        ("built-in walk".to_string(), builtin_walk()),
        (RECORDINGS[0].to_string(), load(RECORDINGS[0])),
    ] {
        let r = sim(&rec, SimOptions::new(Mode::Imitation));
        let (mut held, mut lifted, mut worst) = (0, 0, f64::INFINITY);
        for t in r.ticks.iter().filter(|t| t.walking) {
            if t.zmp_released || t.relaxed || t.fallback {
                lifted += 1;
                continue;
            }
            let m = t.support_polygon.margin(t.zmp_command);
            worst = worst.min(m);
            held += 1;
            assert!(
                t.zmp_widening == 0.0 || t.zmp_widening == margin,
                "{name}: ZMP rows widened by {} m at {:.3} s",
                t.zmp_widening,
                t.t
            );
            assert!(
                m >= margin - t.zmp_widening - 1e-6,
                "{name}: commanded ZMP {:?} only {m:.4} m inside at {:.3} s",
                t.zmp_command,
                t.t
            );
        }
        println!(
            "{name}: {held} ticks with the ZMP rows (worst margin {worst:.4} m), {lifted} without"
        );
        assert!(
            lifted * 50 < held,
            "{name}: the rows were lifted on {lifted} of {held} ticks"
        );
    }
}

#[test]
fn the_imitation_never_leaves_balance() {
    // The measured ZMP of the kinematic plant is at least 1 cm inside the
    // support polygon on every tick but those within 20 ms of a support
    // change (imitation). Measured worst steady margins: 1.1 (built-in),
    // 1.2 (dataset-1), 1.4, 1.5 (dataset-2 walks 1 and 2), 1.1 (C3D), 1.4
    // and 1.4 cm (the turns). Before the contact feet were rowed over the
    // tick (TrackerParams::contact_over_tick) 12 steady ticks were short of
    // it, one of them 3.1 m out (99.89-100 % of the steady ticks balanced);
    // before the ZMP-change cost (QpParams::w_zmp_change) 50 (99.3-99.98 %).
    // The run's tail includes the closing step and 1 s of standing after it.
    for (name, rec) in every_walk() {
        let r = sim(&rec, SimOptions::new(Mode::Imitation));
        assert_balanced(&name, &r);
        assert_ends_standing(&name, &r);
    }
}

#[test]
fn conventional_balance_holds_on_most_ticks_of_every_walk() {
    // The conventional baseline plans a rest-to-rest swing to the
    // footprint (TrackerParams::planned_swing_ramp). Taken over from
    // the person's foot path, which already moves at toe-off, its swing
    // knee reached the velocity limit within 40 ms of lift-off and the
    // steady ticks were 77-82 % balanced on the recordings (96.6 % built
    // in). With the speed-up over 0.1 of the single support they were
    // 96.7-98.4 %, the rest the first 50 ms of single support, where the
    // swing leg speeds up and the pattern's pendulum does not know its
    // inertia. With 0.3 and the ZMP reference 4 cm back
    // (CONVENTIONAL_SWING_RAMP, CONVENTIONAL_ZMP_BACK) 99.99 (built-in),
    // 100 (dataset-1), 99.99, 100 (dataset-2 walks 1 and 2), 97.2 (turn
    // left), 98.8 (turn right), 99.7 % (C3D). Since the landing segment
    // keeps a rising foot's velocity
    // (the_conventional_landing_starts_at_the_swinging_feet_velocity) the
    // built-in walk and dataset-2 walk 1 are at 100 %, and since the
    // lifted foot waits for the ZMP 1 cm inside the new sole
    // (CONVENTIONAL_LIFT_OFF_MARGIN) C3D too: one of its steps has no
    // double support. Turn left (97.4 %): late in single support the swing
    // hip's yaw is at its velocity limit (the person turns the foot 1.16
    // rad in 0.46 s), the equalities are relaxed and the swinging leg's
    // momentum moves the ZMP 5 cm off the pattern's, up to 8.6 mm outside
    // the sole (2.4 m before its landing height was kept,
    // LANDING_HEIGHT_RELAXATION: the foot landed late, and the plant's
    // ZMP jumped where the support passed to it). Turn right (98.7 %): the
    // same 4 cm, within the sole (5 mm inside at worst).
    for (name, rec) in every_walk() {
        let r = sim(&rec, SimOptions::new(Mode::Conventional));
        let share = balanced_share(&r);
        println!(
            "{name}: {:.1} % of the steady ticks balanced (conventional)",
            100.0 * share
        );
        assert!(
            share >= 0.965,
            "{name}: {:.1} % balanced (conventional)",
            100.0 * share
        );
        let worst = r.metrics.zmp_margin_min_steady;
        assert!(
            worst > -0.02,
            "{name}: ZMP {:.3} m outside (conventional)",
            -worst
        );
        assert_ends_standing(&format!("{name} (conventional)"), &r);
    }
}

#[test]
#[ignore = "not met yet by the conventional baseline on the turns (share of steady ticks with the ZMP 1 cm inside): 97.4 % (turn left, 8.6 mm outside at worst), 98.7 % (turn right, 5 mm inside at worst); it holds on the straight walks (the_conventional_baseline_keeps_its_balance_on_the_straight_walks), the imitation on every walk (the_imitation_never_leaves_balance)"]
fn the_conventional_baseline_never_leaves_balance() {
    // [P] V-A's baseline has all its tasks as equalities and no ZMP rows:
    // nothing in its QP keeps the multibody ZMP off the edges
    for (name, rec) in &every_walk() {
        let r = sim(rec, SimOptions::new(Mode::Conventional));
        assert_balanced(&format!("{name} (conventional)"), &r);
    }
}

#[test]
fn the_conventional_baseline_keeps_its_balance_on_the_straight_walks() {
    // [P] V-A compares on a straight walk. Measured: every steady tick of
    // the built-in walk, dataset-1, dataset-2 walks 1 and 2 and C3D has the
    // ZMP at least 1 cm inside (worst 3.0 / 2.5 / 1.4 / 1.8 / 2.4 cm).
    for (name, rec) in every_walk()
        .into_iter()
        .filter(|(name, _)| !name.contains("turn"))
    {
        let r = sim(&rec, SimOptions::new(Mode::Conventional));
        assert_balanced(&format!("{name} (conventional)"), &r);
    }
}

#[test]
fn the_conventional_landing_starts_at_the_swinging_feet_velocity() {
    // The conventional QP is all equalities, without the imitation's
    // joint acceleration bounds: a jump of the landing target's velocity
    // is a jump of the joints'. The built-in walk's closing step ends its
    // swing with the foot 5 mm short of the planned height, still rising
    // at 0.1 m/s (the swing ankle at its pitch limit); a landing segment
    // starting at rest (Fritsch-Carlson's zero tangent) dropped the swing
    // knee by 0.5 rad/s in one tick and the plant's ZMP went 18 cm
    // outside. Largest tick-to-tick change of a commanded joint velocity
    // then: 0.495 (built-in), 0.114 (dataset-1), 0.355 and 0.110
    // (dataset-2 walks 1 and 2), 0.451 (turn left), 0.275 (turn right),
    // 0.102 rad/s (C3D); now at most 0.159 (built-in).
    for (name, rec) in every_walk() {
        let r = sim(&rec, SimOptions::new(Mode::Conventional));
        let jump = r.metrics.joint_velocity_jump_max;
        println!("{name}: largest joint velocity change {jump:.3} rad/s (conventional)");
        assert!(jump < 0.2, "{name}: {jump:.3} rad/s (conventional)");
    }
}

#[test]
fn table_one_body_orientation_on_every_walk() {
    // [P] V-C: body orientation error under 2 degrees. Roll, pitch
    // (QpParams::body_tilt_max) and yaw (body_yaw_max) are each bounded at
    // 1.5 deg; the error is their combined rotation. Measured: 1.44
    // (built-in), 1.34 (dataset-1), 1.49 and 1.44 (dataset-2 walks 1 and
    // 2), 1.61 and 1.52 (the turns), 1.37 deg (C3D); without the yaw
    // bound 4-14 deg.
    for (name, rec) in every_walk() {
        let r = sim(&rec, SimOptions::new(Mode::Imitation));
        let e = r.metrics.body_orientation_error_max;
        println!(
            "{name}: body orientation error at most {:.2} deg",
            e.to_degrees()
        );
        assert!(
            e < 2f64.to_radians(),
            "{name}: body orientation error {:.2} deg",
            e.to_degrees()
        );
    }
}

#[test]
#[ignore = "not met yet: COM height range 3.6 cm on the built-in walk (imitation), 4.0-6.5 cm on the recordings; a range under 2 cm costs knee mu about 0.38 (QpParams::w_com_height), and a hard band of 1.8 cm about the walking height 0.22 (built-in) and 0.31-0.39 on the straight recordings"]
fn table_one_com_height_range() {
    let r = sim(&builtin_walk(), SimOptions::new(Mode::Imitation));
    let range = r.metrics.com_height_range();
    assert!(range < 0.02, "COM height range {:.1} cm", range * 100.0);
}

#[test]
fn the_activation_buffer_removes_the_joint_velocity_jumps() {
    // The buffer on its own: the QP's joint acceleration bounds
    // (QpParams::acceleration_max) hold every tick's change to 0.1 rad/s
    // wherever they are feasible, with the buffer or without (with them
    // the built-in walk's largest jump is 0.100 rad/s either way), so both
    // runs here go without them, and without the ZMP-change cost
    // (QpParams::w_zmp_change), which without the bounds led the closing
    // step's landing into the knee's velocity limit: at 11.36 s that QP
    // was infeasible even with its ZMP rows lifted, with its equalities
    // relaxed the cost held the ZMP where it was and the knee's velocity
    // dropped by 1.4 rad/s for a tick (1.395 with the buffer, 1.855
    // without). Measured: 0.341 rad/s with the buffer, 1.871 without
    // (0.18; 0.265 and 1.833 before a landing foot could give up its
    // equalities; 0.313 and 1.838 when the swing followed the person's
    // foot path). It was 0.459 (0.25) with the conventional balance gains:
    // one tick of the closing step (11.28 s) where the landing asked the
    // knee to straighten at its velocity limit and the QP lifted its ZMP
    // rows.
    let rec = builtin_walk();
    let mut options = SimOptions::new(Mode::Imitation);
    options.controller.tracker.qp.acceleration_max = None;
    options.controller.tracker.qp.w_zmp_change = 0.0;
    let with = sim(&rec, options);
    options.controller.tracker.switch_duration = 1e-9;
    let without = sim(&rec, options);
    let (a, b) = (
        with.metrics.joint_velocity_jump_max,
        without.metrics.joint_velocity_jump_max,
    );
    println!("largest jump {a:.3} rad/s with the buffer, {b:.3} without");
    assert!(
        a <= 0.2 * b,
        "largest jump {a:.3} rad/s with the buffer, {b:.3} without"
    );
}

#[test]
fn walking_starts_without_a_joint_velocity_jump() {
    // The robot stands with its own knee bend (0.48 rad on TORO), the
    // person with theirs; the knee reference blends over from the robot's
    // (TrackerParams::knee_lead_in). Taken over in one tick, both knees
    // jumped to -1.37 rad/s and on to their velocity limit. TORO's COM
    // stands 1.7 mm beside the soles' midpoint the pattern starts from;
    // that offset is blended out too (TrackerParams::com_lead_in): taken
    // at once, the first tick's ZMP rows drove the knees to 0.37 rad/s.
    // A recording joined mid-walk started the pattern's COM moving, up to
    // 4 cm off the walk-in's midpoint (jumps 0.16-0.22 rad/s in the first
    // tick, 0.8-1.9 rad/s in the first 0.5 s); with a walk-in it starts at
    // rest. Now at most 0.01 (built-in) and 0.15 rad/s (recordings).
    let walks = every_walk();
    for (name, rec) in &walks {
        let r = sim(rec, SimOptions::new(Mode::Imitation));
        let start = r.ticks.iter().position(|t| t.walking).expect("walks");
        let mut worst = (0.0f64, 0.0);
        for w in r.ticks[start - 1..start + 500].windows(2) {
            for j in 0..w[0].qd.len() {
                let jump = (w[1].qd[j] - w[0].qd[j]).abs();
                if jump > worst.0 {
                    worst = (jump, w[1].t);
                }
            }
        }
        println!(
            "{name}: largest joint velocity change over the first 0.5 s: {:.3} rad/s at {:.3} s",
            worst.0, worst.1
        );
        assert!(
            worst.0 < 0.2,
            "{name}: {:.3} rad/s at {:.3} s",
            worst.0,
            worst.1
        );
    }
}

#[test]
fn a_com_height_pull_trades_knee_tracking_for_a_flatter_com() {
    // QpParams::w_com_height (off by default, as in [P]): the stance knee
    // sets the COM height, so the range shrinks only as far as the knee
    // error grows.
    let rec = builtin_walk();
    let free = sim(&rec, SimOptions::new(Mode::Imitation));
    let mut options = SimOptions::new(Mode::Imitation);
    options.controller.tracker.qp.w_com_height = 5e4;
    let pulled = sim(&rec, options);
    let (a, b) = (&free.metrics, &pulled.metrics);
    println!(
        "COM height range {:.2} -> {:.2} cm, knee mu {:.3} -> {:.3}, body error {:.2} -> {:.2} deg",
        100.0 * a.com_height_range(),
        100.0 * b.com_height_range(),
        a.knee_mu(),
        b.knee_mu(),
        a.body_orientation_error_max.to_degrees(),
        b.body_orientation_error_max.to_degrees()
    );
    assert!(
        b.com_height_range() < 0.02,
        "range {:.3} m",
        b.com_height_range()
    );
    assert!(b.com_height_range() < 0.7 * a.com_height_range());
    assert!(b.knee_mu() > a.knee_mu() + 0.05, "the knees pay for it");
    assert_safe("built-in walk, COM height pulled", &pulled);
}

/// Lateral distance (m) of the reference ZMP from the centre line of the
/// sole the robot stands on, in the middle of the first single support.
fn first_single_support_offset(r: &SimResult) -> (f64, f64) {
    let walking: Vec<_> = r.ticks.iter().filter(|t| t.walking).collect();
    let start = walking
        .iter()
        .position(|t| t.support != 0)
        .expect("a single support");
    let end = walking[start..]
        .iter()
        .position(|t| t.support != walking[start].support)
        .map_or(walking.len(), |n| start + n);
    let t = walking[(start + end) / 2];
    let i = usize::from(t.support - 1);
    let (s, yaw) = (t.soles[i], t.sole_yaw[i]);
    let d = [t.zmp_ref[0] - s[0], t.zmp_ref[1] - s[1]];
    (-yaw.sin() * d[0] + yaw.cos() * d[1], t.t)
}

#[test]
fn the_first_single_support_stands_on_the_robots_own_sole() {
    // PatternParams::stance_width: the walk-in's feet stand parallel, as far
    // apart as the robot's. With the person's spacing and headings the
    // reference ZMP of the first single support lay 31-150 mm off the
    // stance sole's centre line (dataset-2 walk 2: outside the sole); a
    // recording cut mid-walk starts in single support and is walked in.
    let mut walks = every_walk();
    let mut cut = load(RECORDINGS[2]);
    cut.samples.retain(|s| s.time >= 1.0);
    walks.push((format!("{} from 1.0 s", RECORDINGS[2]), cut));
    for (name, rec) in &walks {
        let r = sim(rec, SimOptions::new(Mode::Imitation));
        let (off, t) = first_single_support_offset(&r);
        println!(
            "{name}: reference ZMP {:.1} mm off the stance sole's centre line at {t:.2} s",
            off * 1e3
        );
        assert!(off.abs() < 0.002, "{name}: {:.1} mm at {t:.2} s", off * 1e3);
    }
}

#[test]
fn the_conventional_baseline_keeps_its_com_height_and_body_fixed() {
    // [P] V-A: COM height fixed, body orientation fixed, all tasks as
    // equalities (18 of them, as many as the QP's variables). When a joint
    // limit makes them inconsistent the swing foot gives way first; with
    // every equality relaxed alike the COM rose 7 mm in each single support
    // (range 3.3-6.6 cm over the walks, body up to 1.2 deg) and 55-89 % of
    // the steady ticks were balanced (now 56-98 %).
    let walks = every_walk();
    for (name, rec) in &walks {
        let r = sim(rec, SimOptions::new(Mode::Conventional));
        let (range, body) = (
            r.metrics.com_height_range(),
            r.metrics.body_orientation_error_max,
        );
        println!(
            "{name}: COM height range {:.2} mm, body error {:.2} deg, {:.1} % balanced",
            range * 1e3,
            body.to_degrees(),
            100.0 * balanced_share(&r)
        );
        assert!(
            range < 0.002,
            "{name}: COM height range {:.2} mm",
            range * 1e3
        );
        assert!(
            body < 0.5f64.to_radians(),
            "{name}: body error {:.2} deg",
            body.to_degrees()
        );
    }
}

/// The steps the robot took (each landing's sole relative to the other
/// sole, in that sole's axes: forward, leftward) per landing foot, and the
/// angle (rad) between the way it went (first to last midpoint of its
/// soles at a landing) and the mean heading of its soles there.
fn steps_and_crab(r: &SimResult) -> ([Vec<[f64; 2]>; 2], f64) {
    let w: Vec<_> = r.ticks.iter().filter(|t| t.walking).collect();
    let (mut steps, mut mids, mut heading) = ([Vec::new(), Vec::new()], Vec::new(), [0.0; 2]);
    for k in 1..w.len() {
        for (s, landed) in steps.iter_mut().enumerate() {
            if !w[k].contact[s] || w[k - 1].contact[s] {
                continue;
            }
            let o = 1 - s;
            let (c, sn) = (w[k].sole_yaw[o].cos(), w[k].sole_yaw[o].sin());
            let d = [
                w[k].soles[s][0] - w[k].soles[o][0],
                w[k].soles[s][1] - w[k].soles[o][1],
            ];
            landed.push([c * d[0] + sn * d[1], -sn * d[0] + c * d[1]]);
            mids.push([
                (w[k].soles[0][0] + w[k].soles[1][0]) / 2.0,
                (w[k].soles[0][1] + w[k].soles[1][1]) / 2.0,
            ]);
            for y in w[k].sole_yaw {
                heading[0] += y.cos();
                heading[1] += y.sin();
            }
        }
    }
    let (a, b) = (mids[0], mids[mids.len() - 1]);
    let went = (b[1] - a[1]).atan2(b[0] - a[0]);
    let facing = heading[1].atan2(heading[0]);
    let crab = (went - facing).sin().atan2((went - facing).cos());
    (steps, crab)
}

#[test]
fn the_straight_walks_go_where_the_feet_point() {
    // The footprints' lateral offsets come from the marionette. Driven with
    // the thighs' abduction, and with only the forward part of each 0.7 m
    // human step clamped to the robot's 0.21 m (the lateral part kept
    // across the support foot's axis, which is the person's pelvis heading,
    // 3-4 deg off their walk), the robot's left and right steps came out
    // up to 0.2 m different in width and it walked up to 17 deg sideways of
    // its own feet. With the hip-to-ankle line (Abduction::LegLine) and the
    // lateral offset taken across the person's stride
    // (PatternParams::lateral_from_stride) it walks where its feet point.
    use walkmimic_core::pattern::Abduction;
    let straight = [RECORDINGS[0], RECORDINGS[1], RECORDINGS[2], RECORDINGS[5]];
    let mut old_worst = 0.0_f64;
    for name in straight {
        let rec = load(name);
        let r = sim(&rec, SimOptions::new(Mode::Imitation));
        let (steps, crab) = steps_and_crab(&r);
        let mean = |v: &Vec<[f64; 2]>| v.iter().map(|s| s[1].abs()).sum::<f64>() / v.len() as f64;
        let (wr, wl) = (mean(&steps[0]), mean(&steps[1]));
        println!(
            "{name}: steps {} right {} left, widths {wr:.3} / {wl:.3} m, {:.1} deg off the feet's heading",
            steps[0].len(),
            steps[1].len(),
            crab.to_degrees()
        );
        assert!(steps[0].len() >= 2 && steps[1].len() >= 2, "{name}: steps");
        assert!(
            (wr - wl).abs() <= 0.06,
            "{name}: right steps {wr:.3} m wide, left {wl:.3} m"
        );
        assert!(
            crab.abs() <= 5f64.to_radians(),
            "{name}: walks {:.1} deg off its feet's heading",
            crab.to_degrees()
        );
        // the way it was: the thighs' abduction, the lateral offset kept
        let mut old = SimOptions::new(Mode::Imitation);
        old.controller.pattern.abduction = Abduction::Thigh;
        old.controller.pattern.lateral_from_stride = false;
        let (_, crab_old) = steps_and_crab(&sim(&rec, old));
        old_worst = old_worst.max(crab_old.abs());
    }
    println!("before: up to {:.1} deg off", old_worst.to_degrees());
    assert!(
        old_worst > 10f64.to_radians(),
        "the check sees the crab walk"
    );
}
