//! The built-in human's walk: step length, cadence, slip, knee features,
//! turning, angle consistency, floor clearance, standing phases, measured
//! from the generated samples.
mod builtin_common;

use builtin_common::*;
use walkmimic::builtin::{BuiltinHuman, GaitParams, generate, normative};
use walkmimic::recording::{Format, Recording};
use walkmimic_core::human::{self, SEGMENTS, Segment, rot};
use walkmimic_core::model::{HumanDof, Side};

const STILL: f64 = 1e-3;

fn walk(p: &GaitParams) -> (BuiltinHuman, Recording) {
    let h = BuiltinHuman::new(p).expect("valid parameters");
    let rec = h.recording().expect("generated");
    (h, rec)
}

/// Footprints in walking order (the two standing feet first, right then
/// left), with every stretch of rest on them.
fn footprints(rec: &Recording) -> Vec<Rest> {
    let r = rests(rec, STILL, 10);
    assert!(r.len() >= 4, "fewer than four rests: {r:?}");
    r
}

#[test]
fn default_walk_is_a_recording() {
    let (h, rec) = walk(&GaitParams::default());
    assert_eq!(rec.format, Format::Builtin);
    assert_eq!(rec.rate_hz, 100.0);
    assert_eq!(rec.samples.len(), 1200);
    for (i, s) in rec.samples.iter().enumerate() {
        assert!((s.time - i as f64 / 100.0).abs() < 1e-12);
        assert!(s.is_finite(), "sample {i} not finite");
        assert_eq!(s.segments_present, (1 << SEGMENTS) - 1);
        assert!(s.com.is_some());
    }
    assert!(h.steps() >= 8, "{} steps", h.steps());
    assert_eq!(
        generate(&GaitParams::default()).unwrap().samples,
        rec.samples
    );
}

#[test]
fn step_length_cadence_and_slip_match() {
    for p in [
        GaitParams::default(),
        GaitParams {
            step_length: 0.6,
            cadence: 100.0,
            ..GaitParams::default()
        },
        GaitParams {
            step_length: 0.2,
            cadence: 60.0,
            duration: 15.0,
            rate_hz: 120.0,
            ..GaitParams::default()
        },
    ] {
        let (h, rec) = walk(&p);
        let fps = footprints(&rec);
        // Standing feet, one rest per footprint, nothing else.
        assert_eq!(fps.len(), h.steps() + 2, "{fps:?}");
        assert_eq!((fps[0].side, fps[1].side), (Side::Right, Side::Left));
        for w in fps[1..].windows(2) {
            assert_ne!(w[0].side, w[1].side, "feet do not alternate");
        }
        let slip = fps.iter().map(|f| f.slip).fold(0.0, f64::max);
        assert!(slip < 0.005, "slip {slip} m");
        // Steps: from the standing left foot to each next footprint; the
        // last one closes beside the other foot.
        let steps: Vec<f64> = fps[1..fps.len() - 1]
            .windows(2)
            .map(|w| w[1].ankle[0] - w[0].ankle[0])
            .collect();
        for s in &steps {
            assert!(
                (s - p.step_length).abs() < 0.05 * p.step_length,
                "step {s} m vs {} m",
                p.step_length
            );
        }
        let closing = fps[fps.len() - 1].ankle[0] - fps[fps.len() - 2].ankle[0];
        assert!(closing.abs() < 0.01, "closing step {closing}");
        let onsets: Vec<f64> = fps[2..].iter().map(|f| rec.samples[f.first].time).collect();
        let mean = (onsets[onsets.len() - 1] - onsets[0]) / (onsets.len() - 1) as f64;
        let cadence = 60.0 / mean;
        assert!(
            (cadence - p.cadence).abs() < 0.05 * p.cadence,
            "cadence {cadence} vs {}",
            p.cadence
        );
        let mean_step = steps.iter().sum::<f64>() / steps.len() as f64;
        println!(
            "step {} m, cadence {}: measured step {:.4} m (min {:.4}, max {:.4}), cadence {:.2}/min, \
             slip {:.2e} m over {} rests",
            p.step_length,
            p.cadence,
            mean_step,
            steps.iter().copied().fold(f64::INFINITY, f64::min),
            steps.iter().copied().fold(0.0, f64::max),
            cadence,
            slip,
            fps.len()
        );
    }
}

#[test]
fn heel_strikes_from_the_samples_agree_with_the_plan() {
    let (h, rec) = walk(&GaitParams::default());
    let body = *h.body();
    let measured = heel_strikes(&rec, body.heel_point(), STILL);
    let planned = h.heel_strikes();
    assert_eq!(measured.len(), planned.len(), "{measured:?} vs {planned:?}");
    for (m, p) in measured.iter().zip(&planned) {
        assert_eq!(m.1, p.1);
        assert!(
            (m.0 - p.0).abs() <= 0.011,
            "strike at {} vs planned {}",
            m.0,
            p.0
        );
    }
}

#[test]
fn knee_has_its_normative_features() {
    let (h, rec) = walk(&GaitParams::default());
    let strikes = h.heel_strikes();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &rec.samples {
        for side in Side::BOTH {
            let k = s.angle(side, HumanDof::KneeFlexion).to_degrees();
            lo = lo.min(k);
            hi = hi.max(k);
        }
    }
    println!("knee range {lo:.2} .. {hi:.2} deg");
    assert!((0.0..3.0).contains(&lo), "knee min {lo}");
    assert!(hi > 58.0 && hi < 66.0, "knee max {hi}");
    let stride = 2.0 * 60.0 / 75.0;
    let mut checked = 0;
    for side in Side::BOTH {
        let ics: Vec<f64> = strikes
            .iter()
            .filter(|s| s.1 == side)
            .map(|s| s.0)
            .collect();
        // Strides with a full step before and after (not the first or
        // last ones of that foot).
        for w in ics.windows(2).skip(1).take(ics.len().saturating_sub(3)) {
            let (t0, t1) = (w[0], w[1]);
            assert!((t1 - t0 - stride).abs() < 1e-9);
            let knee = |ph: f64| {
                at(&rec, t0 + ph * stride, |s| {
                    s.angle(side, HumanDof::KneeFlexion).to_degrees()
                })
            };
            let grid: Vec<(f64, f64)> = (0..=200)
                .map(|i| i as f64 / 200.0)
                .map(|ph| (ph, knee(ph)))
                .collect();
            let max_in = |a: f64, b: f64| {
                grid.iter().filter(|g| g.0 >= a && g.0 <= b).copied().fold(
                    (0.0, f64::NEG_INFINITY),
                    |m, g| if g.1 > m.1 { g } else { m },
                )
            };
            let min_in = |a: f64, b: f64| {
                grid.iter()
                    .filter(|g| g.0 >= a && g.0 <= b)
                    .copied()
                    .fold((0.0, f64::INFINITY), |m, g| if g.1 < m.1 { g } else { m })
            };
            let k0 = knee(0.0);
            let lr = max_in(0.0, 0.3);
            let ms = min_in(0.25, 0.5);
            let to = knee(0.6);
            let sw = max_in(0.6, 0.95);
            println!(
                "{side:?} stride at {t0:.2} s: strike {k0:.1}, loading peak {:.1} at {:.0}%, \
                 stance min {:.1} at {:.0}%, toe off {to:.1}, swing peak {:.1} at {:.0}%",
                lr.1,
                lr.0 * 100.0,
                ms.1,
                ms.0 * 100.0,
                sw.1,
                sw.0 * 100.0
            );
            assert!((3.0..9.0).contains(&k0), "knee at heel strike {k0}");
            assert!(
                (15.0..22.0).contains(&lr.1) && (0.08..0.2).contains(&lr.0),
                "loading response {lr:?}"
            );
            assert!(
                ms.1 < 8.0 && (0.3..0.48).contains(&ms.0),
                "stance minimum {ms:?}"
            );
            assert!((30.0..42.0).contains(&to), "knee at toe off {to}");
            assert!(
                (55.0..66.0).contains(&sw.1) && (0.66..0.8).contains(&sw.0),
                "swing peak {sw:?}"
            );
            // While the leg carries the body, the knee is the normative curve.
            for &(ph, k) in &grid {
                if ph <= 0.42 || (0.55..=0.6).contains(&ph) {
                    let n = normative::KNEE_FLEXION.fourier.eval(ph);
                    assert!(
                        (k - n).abs() < 0.5,
                        "{side:?} at {ph}: knee {k} vs normative {n}"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} strides checked");
}

#[test]
fn stance_and_double_support_take_their_share() {
    let p = GaitParams::default();
    let h = BuiltinHuman::new(&p).unwrap();
    let (t_first, t_last) = h.heel_strike_span();
    let stride = 2.0 * 60.0 / p.cadence;
    // A steady stride of the right foot, sampled finely.
    let t0 = t_first + stride;
    assert!(t0 + stride < t_last);
    let n = 4000;
    let (mut stance, mut double) = (0, 0);
    for k in 0..n {
        let c = h.foot_contacts(t0 + stride * (k as f64 + 0.5) / n as f64);
        let on = |i: usize| c[i][0] || c[i][1];
        if on(0) {
            stance += 1;
        }
        if on(0) && on(1) {
            double += 1;
        }
    }
    let stance = stance as f64 / n as f64;
    let double = double as f64 / n as f64;
    println!("stance {stance:.4} of the cycle, double support {double:.4}");
    assert!((stance - 0.6).abs() < 0.002, "stance {stance}");
    assert!((double - 0.2).abs() < 0.002, "double support {double}");
}

#[test]
fn turning_changes_the_heading_by_rate_times_time() {
    for rate in [10.0, -20.0, 4.0] {
        let p = GaitParams {
            turn_rate: rate,
            duration: 14.0,
            ..GaitParams::default()
        };
        let (h, rec) = walk(&p);
        let strikes = heel_strikes(&rec, h.body().heel_point(), STILL);
        let span = strikes[strikes.len() - 1].0 - strikes[0].0;
        let first = &rec.samples[0];
        let last = &rec.samples[rec.samples.len() - 1];
        let turned = |seg: Segment| {
            let mut d = yaw_of(last, seg) - yaw_of(first, seg);
            while d > std::f64::consts::PI {
                d -= std::f64::consts::TAU;
            }
            while d < -std::f64::consts::PI {
                d += std::f64::consts::TAU;
            }
            d.to_degrees()
        };
        let expected = rate * span;
        for seg in [Segment::Pelvis, Segment::RightFoot, Segment::LeftFoot] {
            let got = turned(seg);
            println!(
                "turn {rate} deg/s over {span:.2} s: {seg:?} turned {got:.2} deg (expected {expected:.2})"
            );
            assert!(
                (got - expected).abs() < 2.0,
                "{seg:?} turned {got} vs {expected}"
            );
        }
        // The foot still rests without slipping, and each footprint turns
        // by rate x step time.
        let fps = footprints(&rec);
        let slip = fps.iter().map(|f| f.slip).fold(0.0, f64::max);
        assert!(slip < 0.005, "slip {slip}");
        let step_time = 60.0 / p.cadence;
        for w in fps[1..fps.len() - 1].windows(2) {
            let dyaw = (w[1].yaw - w[0].yaw).to_degrees();
            assert!(
                (dyaw - rate * step_time).abs() < 0.5,
                "footprint yaw step {dyaw}"
            );
            let mid = 0.5 * (w[0].yaw + w[1].yaw);
            let d = [w[1].ankle[0] - w[0].ankle[0], w[1].ankle[1] - w[0].ankle[1]];
            let along = d[0] * mid.cos() + d[1] * mid.sin();
            assert!(
                (along - p.step_length).abs() < 0.05 * p.step_length,
                "step {along}"
            );
        }
    }
}

#[test]
fn leg_angles_agree_with_segment_orientations() {
    for p in [
        GaitParams::default(),
        GaitParams {
            turn_rate: -15.0,
            step_length: 0.5,
            cadence: 90.0,
            ..GaitParams::default()
        },
    ] {
        let (_, rec) = walk(&p);
        let mut worst: f64 = 0.0;
        for s in &rec.samples {
            let m = |seg: Segment| rot::quat_to_mat(s.segment(seg).orientation);
            for side in Side::BOTH {
                let back = human::leg_angles_from_orientations(
                    side,
                    &m(Segment::Pelvis),
                    &m(Segment::upper_leg(side)),
                    &m(Segment::lower_leg(side)),
                    &m(Segment::foot(side)),
                );
                for (a, b) in back.iter().zip(&s.legs[side.index()]) {
                    worst = worst.max((a - b).abs());
                }
                let i = side.index();
                assert_eq!(s.feet[i].position, s.segment(Segment::foot(side)).position);
                assert_eq!(s.toes[i].position, s.segment(Segment::toe(side)).position);
            }
            for seg in Segment::ALL {
                let q = s.segment(seg).orientation;
                let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((n - 1.0).abs() < 1e-9, "{seg:?} quaternion norm {n}");
            }
        }
        println!("largest leg angle difference: {worst:.2e} rad");
        assert!(worst < 1e-6, "angles differ by {worst} rad");
    }
}

#[test]
fn segment_lengths_stay_fixed() {
    let (h, rec) = walk(&GaitParams {
        turn_rate: 12.0,
        ..GaitParams::default()
    });
    let b = *h.body();
    for s in &rec.samples {
        for side in Side::BOTH {
            let hip = s.segment(Segment::upper_leg(side)).position;
            let knee = s.segment(Segment::lower_leg(side)).position;
            let ankle = s.segment(Segment::foot(side)).position;
            assert!((dist(hip, knee) - b.thigh).abs() < 1e-9);
            assert!((dist(knee, ankle) - b.shank).abs() < 1e-9);
            let pelvis = s.segment(Segment::Pelvis).position;
            assert!((dist(hip, pelvis) - 0.5 * b.hip_separation).abs() < 1e-9);
        }
    }
}

#[test]
fn feet_stay_above_the_floor() {
    for p in [
        GaitParams::default(),
        GaitParams {
            step_length: 0.7,
            cadence: 110.0,
            ..GaitParams::default()
        },
        GaitParams {
            step_length: 0.15,
            cadence: 50.0,
            duration: 16.0,
            ..GaitParams::default()
        },
    ] {
        let (h, rec) = walk(&p);
        let b = *h.body();
        let mut lowest = f64::INFINITY;
        let mut highest_ankle: f64 = 0.0;
        for s in &rec.samples {
            for side in Side::BOTH {
                let f = s.segment(Segment::foot(side));
                let mf = rot::quat_to_mat(f.orientation);
                let t = s.segment(Segment::toe(side));
                let mt = rot::quat_to_mat(t.orientation);
                let z = |o: [f64; 3], m: &rot::Mat3, p: [f64; 3]| {
                    o[2] + m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2]
                };
                for h in [
                    z(f.position, &mf, b.heel_point()),
                    z(f.position, &mf, b.ball_sole_point()),
                    z(t.position, &mt, b.toe_tip_in_toe()),
                ] {
                    lowest = lowest.min(h);
                }
                highest_ankle = highest_ankle.max(f.position[2]);
            }
        }
        println!(
            "step {} m: lowest foot point {lowest:.4} m, highest ankle {highest_ankle:.3} m",
            p.step_length
        );
        assert!(lowest > -0.003, "a foot goes {lowest} m into the floor");
        assert!(highest_ankle < 0.35, "ankle rises to {highest_ankle} m");
    }
}

#[test]
fn stands_still_before_and_after() {
    let p = GaitParams::default();
    let (h, rec) = walk(&p);
    let (start, end) = h.motion_span();
    assert!((start - p.stand_start).abs() < 1e-12);
    assert!(
        p.duration - end >= p.stand_end - 1e-9,
        "motion ends at {end}"
    );
    let first = &rec.samples[0];
    for s in &rec.samples {
        if s.time < start - 1e-3 || s.time > end + 1e-3 {
            for i in 0..2 {
                assert!(speed(s.feet[i].velocity) < 1e-9 && speed(s.toes[i].velocity) < 1e-9);
            }
            assert!(
                speed(s.com.unwrap().velocity) < 1e-9,
                "com moves at {}",
                s.time
            );
            if s.time < start {
                assert_eq!(s.legs, first.legs);
            }
        }
    }
    // Both feet flat side by side, the step width apart, knees nearly
    // straight.
    let (r, l) = (first.feet[0].position, first.feet[1].position);
    assert!((l[1] - r[1] - p.step_width).abs() < 1e-9 && (l[0] - r[0]).abs() < 1e-9);
    assert!((r[2] - h.body().ankle_height).abs() < 1e-9);
    for side in Side::BOTH {
        let k = first.angle(side, HumanDof::KneeFlexion).to_degrees();
        assert!((1.0..3.0).contains(&k), "standing knee {k}");
    }
}

#[test]
fn velocities_are_the_derivatives_of_the_positions() {
    let (_, rec) = walk(&GaitParams::default());
    let dt = 1.0 / rec.rate_hz;
    let mut worst: f64 = 0.0;
    let mut fastest: f64 = 0.0;
    for k in 1..rec.samples.len() - 1 {
        let (a, s, b) = (&rec.samples[k - 1], &rec.samples[k], &rec.samples[k + 1]);
        for i in 0..2 {
            for (pa, ps, pb) in [
                (a.feet[i], s.feet[i], b.feet[i]),
                (a.toes[i], s.toes[i], b.toes[i]),
            ] {
                let fd = [0, 1, 2].map(|d| (pb.position[d] - pa.position[d]) / (2.0 * dt));
                worst = worst.max(dist(fd, ps.velocity));
                fastest = fastest.max(speed(ps.velocity));
            }
        }
    }
    println!(
        "feet: fastest {fastest:.3} m/s, largest |v - central difference at 100 Hz| {worst:.4} m/s"
    );
    assert!(fastest > 0.5 && fastest < 3.0, "fastest foot {fastest} m/s");
    assert!(
        worst < 0.1,
        "velocity differs from the positions' by {worst} m/s"
    );
}

#[test]
fn a_range_of_parameters_generates() {
    let cases = [
        (0.1, 40.0, 0.0, 1.55),
        (0.25, 60.0, 20.0, 1.7),
        (0.45, 90.0, -30.0, 1.8),
        (0.7, 120.0, 5.0, 1.9),
        (0.75, 140.0, 0.0, 1.8),
        (0.55, 100.0, 0.0, 2.1),
        (0.3, 75.0, 45.0, 1.25),
    ];
    for (step, cadence, turn, height) in cases {
        let p = GaitParams {
            step_length: step,
            cadence,
            turn_rate: turn,
            height,
            duration: 14.0,
            ..GaitParams::default()
        };
        let (h, rec) = walk(&p);
        let fps = rests(&rec, STILL, 10);
        let slip = fps.iter().map(|f| f.slip).fold(0.0, f64::max);
        let knee = rec
            .samples
            .iter()
            .flat_map(|s| [s.legs[0][3], s.legs[1][3]])
            .fold(0.0, f64::max)
            .to_degrees();
        println!(
            "{p:?}: {} steps, {} rests, slip {slip:.1e}, knee max {knee:.1}",
            h.steps(),
            fps.len()
        );
        assert_eq!(fps.len(), h.steps() + 2, "{p:?}");
        assert!(slip < 0.005, "{p:?}: slip {slip}");
        assert!(knee < 75.0, "{p:?}: knee {knee}");
    }
}
