//! Joint positions (+ the source's own segment rotations) -> [`HumanSample`]s.
//!
//! Sources such as BVH and C3D give joint centres and segment rotations in
//! their own conventions. They are brought into the anatomical frames of
//! [`walkmimic_core::human`] in three steps:
//!
//! 1. *Target frames from positions*, per frame: pelvis with Y from the right
//!    to the left hip joint and Z as close to world up as that allows; thigh
//!    and shank with Z along the bone (distal to proximal) and Y the pelvis
//!    lateral axis made orthogonal to it; foot with Y lateral and X the
//!    ankle-to-ball direction lifted by the foot's standing pitch `φ0`
//!    (estimated as `asin((min ankle height - min ball height) / |ankle-ball|)`,
//!    both minima being reached in flat-foot stance), so that a flat foot is
//!    aligned with the world; toes like the foot; other segments like the
//!    pelvis.
//! 2. *Calibration*: when the source gives a rotation `W_j(t)` for the
//!    segment, a constant offset `C_j = argmin Σ_t |W_j(t) C - A_j(t)|` (the
//!    polar factor of `Σ_t W_j(t)^T A_j(t)`) is fitted over the whole
//!    recording and the segment frame is `W_j(t) C_j`: the frame then turns
//!    with the source's bone, axial rotation included, and agrees with the
//!    targets on average. Without source rotations the targets are used as
//!    they are (hip internal rotation is then not observable and stays near 0).
//!    Consequence: the zero of the axial rotations (hip internal rotation)
//!    is the recording's mean, not an anatomical zero. On the shared C3D walk
//!    the angles follow the file's Plug-in Gait angles with a standard
//!    deviation of 0.1-0.9 deg after constant offsets of 6 deg (hip flexion:
//!    PiG's tilted pelvis), 12 deg (hip rotation) and under 2 deg (hip
//!    abduction, ankle dorsiflexion); see the test
//!    `c3d_hip_and_ankle_follow_the_files_angles_up_to_an_offset`.
//! 3. *Angles*: hip and ankle from the frames (see
//!    [`walkmimic_core::human::leg_angles_from_orientations`]); knee flexion
//!    as the angle between thigh and shank from the joint centres
//!    ([`walkmimic_core::human::knee_flexion_from_points`]).
//!
//! Velocities of feet and toes: central differences of the positions after
//! a centred moving average over about 50 ms (3 samples at 30 Hz, 5 at
//! 100 Hz); the positions themselves are not filtered.
use super::RecordingError;
use nalgebra::Matrix3;
use walkmimic_core::human::rot::{self, Mat3};
use walkmimic_core::human::{
    self, HumanSample, PointState, SEGMENTS, Segment, SegmentPose, VelocitySource,
};
use walkmimic_core::model::Side;

/// One frame of a positional source.
#[derive(Clone, Debug)]
pub(crate) struct RawFrame {
    /// Time (s).
    pub time: f64,
    /// World position (Z-up, m) of each segment's origin (its proximal joint).
    pub origin: [Option<[f64; 3]>; SEGMENTS],
    /// The source's own world rotation of each segment, any convention.
    pub source_rot: [Option<Mat3>; SEGMENTS],
    /// Centre of mass, when the source gives it.
    pub com: Option<[f64; 3]>,
}

impl RawFrame {
    pub(crate) fn new(time: f64) -> Self {
        RawFrame {
            time,
            origin: [None; SEGMENTS],
            source_rot: [None; SEGMENTS],
            com: None,
        }
    }
}

const REQUIRED: [Segment; 9] = [
    Segment::Pelvis,
    Segment::RightUpperLeg,
    Segment::RightLowerLeg,
    Segment::RightFoot,
    Segment::RightToe,
    Segment::LeftUpperLeg,
    Segment::LeftLowerLeg,
    Segment::LeftFoot,
    Segment::LeftToe,
];

fn orth_lateral(y: [f64; 3], z: [f64; 3]) -> Option<[f64; 3]> {
    rot::unit(rot::sub(y, z.map(|v| v * rot::dot(y, z))))
}

fn frame_from_zy(z: [f64; 3], y_hint: [f64; 3]) -> Option<Mat3> {
    let y = orth_lateral(y_hint, z)?;
    let x = rot::cross(y, z);
    Some(rot::from_columns(x, y, z))
}

fn polar(m: &Mat3) -> Mat3 {
    let a = Matrix3::from_fn(|i, j| m[i][j]);
    let svd = a.svd(true, true);
    let (Some(mut u), Some(v_t)) = (svd.u, svd.v_t) else {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    };
    if (u * v_t).determinant() < 0.0 {
        let c = -u.column(2);
        u.set_column(2, &c);
    }
    let r = u * v_t;
    [
        [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
        [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
    ]
}

fn get(f: &RawFrame, s: Segment) -> [f64; 3] {
    f.origin[s.index()].unwrap_or([0.0; 3])
}

/// Builds the samples (see the module docs).
pub(crate) fn build_samples(
    frames: &[RawFrame],
    rate_hz: f64,
) -> Result<Vec<HumanSample>, RecordingError> {
    if frames.is_empty() {
        return Err(RecordingError::NoFrames);
    }
    for (i, f) in frames.iter().enumerate() {
        for s in REQUIRED {
            match f.origin[s.index()] {
                Some(p) if p.iter().all(|v| v.is_finite()) => {}
                _ => {
                    return Err(RecordingError::MissingSegment {
                        segment: s.name(),
                        frame: i,
                    });
                }
            }
        }
    }
    // Foot standing pitch per side.
    let mut phi0 = [0.0; 2];
    for side in Side::BOTH {
        let min_z = |s: Segment| {
            frames
                .iter()
                .map(|f| get(f, s)[2])
                .fold(f64::INFINITY, f64::min)
        };
        let mut lens: Vec<f64> = frames
            .iter()
            .map(|f| {
                rot::norm(rot::sub(
                    get(f, Segment::toe(side)),
                    get(f, Segment::foot(side)),
                ))
            })
            .collect();
        lens.sort_by(f64::total_cmp);
        let len = lens[lens.len() / 2];
        let dz = min_z(Segment::foot(side)) - min_z(Segment::toe(side));
        phi0[side.index()] = if len > 1e-6 {
            (dz / len).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };
    }
    // Target frames.
    let up = [0.0, 0.0, 1.0];
    let mut targets: Vec<[Mat3; SEGMENTS]> = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        let bad = |segment: Segment| RecordingError::DegenerateFrame {
            segment: segment.name(),
            frame: i,
        };
        let y_p = rot::unit(rot::sub(
            get(f, Segment::LeftUpperLeg),
            get(f, Segment::RightUpperLeg),
        ))
        .ok_or(bad(Segment::Pelvis))?;
        let z_p = orth_lateral(up, y_p).ok_or(bad(Segment::Pelvis))?;
        let pelvis = rot::from_columns(rot::cross(y_p, z_p), y_p, z_p);
        let mut t = [pelvis; SEGMENTS];
        for side in Side::BOTH {
            let hip = get(f, Segment::upper_leg(side));
            let knee = get(f, Segment::lower_leg(side));
            let ankle = get(f, Segment::foot(side));
            let ball = get(f, Segment::toe(side));
            let zt = rot::unit(rot::sub(hip, knee)).ok_or(bad(Segment::upper_leg(side)))?;
            t[Segment::upper_leg(side).index()] =
                frame_from_zy(zt, y_p).ok_or(bad(Segment::upper_leg(side)))?;
            let zs = rot::unit(rot::sub(knee, ankle)).ok_or(bad(Segment::lower_leg(side)))?;
            t[Segment::lower_leg(side).index()] =
                frame_from_zy(zs, y_p).ok_or(bad(Segment::lower_leg(side)))?;
            let fv = rot::unit(rot::sub(ball, ankle)).ok_or(bad(Segment::foot(side)))?;
            let y = orth_lateral(y_p, fv).ok_or(bad(Segment::foot(side)))?;
            let p = phi0[side.index()];
            let fxy = rot::cross(fv, y);
            let x = [0, 1, 2].map(|k| p.cos() * fv[k] + p.sin() * fxy[k]);
            let foot = rot::from_columns(x, y, rot::cross(x, y));
            t[Segment::foot(side).index()] = foot;
            t[Segment::toe(side).index()] = foot;
        }
        targets.push(t);
    }
    // Calibration offsets.
    let mut offsets: [Option<Mat3>; SEGMENTS] = [None; SEGMENTS];
    for (j, off) in offsets.iter_mut().enumerate() {
        if frames.iter().all(|f| f.source_rot[j].is_some()) {
            let mut acc = [[0.0; 3]; 3];
            for (f, t) in frames.iter().zip(&targets) {
                let w = f.source_rot[j].unwrap_or(t[j]);
                let m = rot::mat_tmul(&w, &t[j]);
                for (a, b) in acc.iter_mut().flatten().zip(m.iter().flatten()) {
                    *a += b;
                }
            }
            *off = Some(polar(&acc));
        }
    }
    let mut out = Vec::with_capacity(frames.len());
    for (i, (f, t)) in frames.iter().zip(&targets).enumerate() {
        let mut s = HumanSample::zero(f.time);
        let mut m = [[[0.0; 3]; 3]; SEGMENTS];
        for seg in Segment::ALL {
            let j = seg.index();
            m[j] = match (f.source_rot[j], offsets[j]) {
                (Some(w), Some(c)) => rot::mat_mul(&w, &c),
                _ => t[j],
            };
            if let Some(p) = f.origin[j] {
                s.set_segment(
                    seg,
                    SegmentPose {
                        position: p,
                        orientation: rot::mat_to_quat(&m[j]),
                    },
                );
            }
        }
        for side in Side::BOTH {
            let k = side.index();
            let mut a = human::leg_angles_from_orientations(
                side,
                &m[Segment::Pelvis.index()],
                &m[Segment::upper_leg(side).index()],
                &m[Segment::lower_leg(side).index()],
                &m[Segment::foot(side).index()],
            );
            let thigh = m[Segment::upper_leg(side).index()];
            let lateral = [thigh[0][1], thigh[1][1], thigh[2][1]];
            a[3] = human::knee_flexion_from_points(
                get(f, Segment::upper_leg(side)),
                get(f, Segment::lower_leg(side)),
                get(f, Segment::foot(side)),
                lateral,
            )
            .ok_or(RecordingError::DegenerateFrame {
                segment: Segment::lower_leg(side).name(),
                frame: i,
            })?;
            s.legs[k] = a;
            s.feet[k].position = get(f, Segment::foot(side));
            s.toes[k].position = get(f, Segment::toe(side));
        }
        s.com = f.com.map(|c| PointState {
            position: c,
            velocity: [0.0; 3],
        });
        out.push(s);
    }
    fill_velocities(&mut out, rate_hz);
    Ok(out)
}

/// Whole-body centre of mass estimated from segment origins with the
/// segment mass fractions and centre-of-mass positions of de Leva (1996,
/// male adults): trunk 43.46 % at 44.86 % from the neck base (MVN `Neck`
/// origin) to the pelvis origin; head 6.94 % at the `Head` origin continued
/// by half the neck-to-head distance; upper arm 2.71 % at 57.72 % from
/// shoulder to elbow; forearm 1.62 % at 45.74 % from elbow to wrist; hand
/// 0.61 % at the wrist; thigh 14.16 % at 40.95 % from hip to knee; shank
/// 4.33 % at 44.59 % from knee to ankle; foot 1.37 % midway between ankle
/// and ball. `None` unless every one of those segments is present. An
/// estimate (a few cm), not a measurement.
pub(crate) fn estimate_com(origin: &[Option<[f64; 3]>; SEGMENTS]) -> Option<[f64; 3]> {
    let o = |s: Segment| origin[s.index()];
    let along = |a: Segment, b: Segment, f: f64| -> Option<[f64; 3]> {
        let (a, b) = (o(a)?, o(b)?);
        Some([0, 1, 2].map(|k| a[k] + f * (b[k] - a[k])))
    };
    let mut parts: Vec<(f64, [f64; 3])> = vec![
        (0.4346, along(Segment::Neck, Segment::Pelvis, 0.4486)?),
        (0.0694, along(Segment::Neck, Segment::Head, 1.5)?),
    ];
    for side in Side::BOTH {
        let (ua, fa, ha) = match side {
            Side::Right => (
                Segment::RightUpperArm,
                Segment::RightForeArm,
                Segment::RightHand,
            ),
            Side::Left => (
                Segment::LeftUpperArm,
                Segment::LeftForeArm,
                Segment::LeftHand,
            ),
        };
        parts.push((0.0271, along(ua, fa, 0.5772)?));
        parts.push((0.0162, along(fa, ha, 0.4574)?));
        parts.push((0.0061, o(ha)?));
        parts.push((
            0.1416,
            along(Segment::upper_leg(side), Segment::lower_leg(side), 0.4095)?,
        ));
        parts.push((
            0.0433,
            along(Segment::lower_leg(side), Segment::foot(side), 0.4459)?,
        ));
        parts.push((0.0137, along(Segment::foot(side), Segment::toe(side), 0.5)?));
    }
    let m: f64 = parts.iter().map(|(m, _)| m).sum();
    let mut c = [0.0; 3];
    for (w, p) in &parts {
        for k in 0..3 {
            c[k] += w * p[k] / m;
        }
    }
    Some(c)
}

/// Centred moving average of `x` with half-width `h` (shrinking at the ends).
fn smooth(x: &[[f64; 3]], h: usize) -> Vec<[f64; 3]> {
    (0..x.len())
        .map(|i| {
            let w = h.min(i).min(x.len() - 1 - i); // symmetric, shrinking at the ends
            let (lo, hi) = (i - w, i + w);
            let n = (hi - lo + 1) as f64;
            let mut s = [0.0; 3];
            for p in &x[lo..=hi] {
                for k in 0..3 {
                    s[k] += p[k] / n;
                }
            }
            s
        })
        .collect()
}

fn central_diff(x: &[[f64; 3]], times: &[f64]) -> Vec<[f64; 3]> {
    let n = x.len();
    (0..n)
        .map(|i| {
            if n < 2 {
                return [0.0; 3];
            }
            let (a, b) = if i == 0 {
                (0, 1)
            } else if i == n - 1 {
                (n - 2, n - 1)
            } else {
                (i - 1, i + 1)
            };
            let dt = times[b] - times[a];
            if dt <= 0.0 {
                return [0.0; 3];
            }
            [0, 1, 2].map(|k| (x[b][k] - x[a][k]) / dt)
        })
        .collect()
}

/// Velocities of feet, toes and COM by central differences after a ~50 ms
/// centred moving average (see the module docs).
pub(crate) fn fill_velocities(samples: &mut [HumanSample], rate_hz: f64) {
    let h = ((0.025 * rate_hz).round() as usize).max(1);
    let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
    for k in 0..2 {
        let feet: Vec<[f64; 3]> = samples.iter().map(|s| s.feet[k].position).collect();
        let toes: Vec<[f64; 3]> = samples.iter().map(|s| s.toes[k].position).collect();
        let vf = central_diff(&smooth(&feet, h), &times);
        let vt = central_diff(&smooth(&toes, h), &times);
        for (s, (a, b)) in samples.iter_mut().zip(vf.into_iter().zip(vt)) {
            s.feet[k].velocity = a;
            s.toes[k].velocity = b;
        }
    }
    if samples.iter().all(|s| s.com.is_some()) {
        let com: Vec<[f64; 3]> = samples
            .iter()
            .map(|s| s.com.map(|c| c.position).unwrap_or_default())
            .collect();
        let v = central_diff(&smooth(&com, h), &times);
        for (s, v) in samples.iter_mut().zip(v) {
            if let Some(c) = s.com.as_mut() {
                c.velocity = v;
            }
        }
    }
    for s in samples.iter_mut() {
        s.velocity_source = VelocitySource::CentralDifference;
    }
}
