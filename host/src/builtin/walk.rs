//! The walk: footprints, pelvis and foot targets over time, and the leg
//! inverse kinematics that turns them into segment poses and angles.
//!
//! Everything is a pure function of time ([`Walk::kinematics`]), so a
//! sample can be taken at any instant and velocities are central
//! differences of that function.
use super::body::{Body, mass};
use super::normative::{self as nv, NormativeCurve};
use super::{GaitError, GaitParams};
use walkmimic_core::human::rot::{self, Mat3};
use walkmimic_core::human::{self, SEGMENTS, Segment, SegmentPose};
use walkmimic_core::model::Side;

/// Toe off of a limb, fraction of its cycle (stance 60 %).
pub(crate) const TOE_OFF: f64 = 0.6;
/// Double support after each heel strike, fraction of the cycle.
pub(crate) const DOUBLE_SUPPORT: f64 = 0.1;
/// End of the heel rocker (foot flat), fraction of the cycle.
pub(crate) const FOOT_FLAT: f64 = 0.06;
/// Heel off, fraction of the cycle.
pub(crate) const HEEL_OFF: f64 = 0.42;
/// Knee flexion while standing (rad).
const KNEE_STAND: f64 = 2.0 * core::f64::consts::PI / 180.0;
/// Least knee flexion a supporting leg is given (rad).
const KNEE_MIN: f64 = 0.5 * core::f64::consts::PI / 180.0;
/// Width (m) of the soft minimum that keeps supporting legs reachable.
const SOFT_MIN: f64 = 0.0002;
/// Largest pitch (rad) of a foot rolling over its ball.
const MAX_PITCH: f64 = 80.0 * core::f64::consts::PI / 180.0;
/// How much slower (rad/s) the swing foot turns toes-down at heel strike
/// than the heel rocker that follows.
const STRIKE_PITCH_RATE: f64 = 1.0;
/// Where the hip is at heel strike: this fraction of the step behind the
/// leading footprint (midway).
const LEAD: f64 = 0.5;
/// The support passes to the landing leg over this time before heel
/// strike, in steps.
const HANDOVER: f64 = 0.15;
/// Excursion of the normative swing angles, from standing, in the first
/// and last swings (half a stride).
const HALF_STRIDE_AMPLITUDE: f64 = 0.75;
/// Swing foot clearance (m) kept at mid swing.
const CLEARANCE: f64 = 0.015;
/// Width (m) of the smooth onset of the clearance lift.
const CLEARANCE_SMOOTH: f64 = 0.002;
/// Lateral pelvis sway amplitude, fraction of height (0.025 m at 1.8 m).
const SWAY: f64 = 0.014;
/// Phase of the right leg's cycle at which the pelvis is furthest right.
const SWAY_PEAK: f64 = 0.3;
/// Shoulder flexion amplitude of the arm swing at full hip scale (deg).
const ARM_SWING_DEG: f64 = 10.0;
/// Elbow flexion (deg).
const ELBOW_DEG: f64 = 15.0;
/// Time step of the central differences (s).
pub(crate) const DIFF_STEP: f64 = 1e-4;
/// Largest distance (m) between an ankle target and where the leg puts it.
const REACH_TOLERANCE: f64 = 1e-6;

fn deg(v: f64) -> f64 {
    v.to_radians()
}

fn curve(c: &NormativeCurve, phase: f64) -> f64 {
    deg(c.fourier.eval(phase))
}

/// Quintic smoothstep on [0, 1] (zero first and second derivatives at the
/// ends), clamped outside.
pub(crate) fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

/// Integral of [`smooth`] from 0 to `x`.
fn smooth_integral(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        x - 0.5
    } else {
        x.powi(4) * (x * x - 3.0 * x + 2.5)
    }
}

/// `max(x, 0)` smoothed over `|x| < tau` (exactly 0 below `-tau`, exactly
/// `x` above `tau`, continuously differentiable).
fn smooth_positive(x: f64, tau: f64) -> f64 {
    if x <= -tau {
        0.0
    } else if x >= tau {
        x
    } else {
        (x + tau) * (x + tau) / (4.0 * tau)
    }
}

/// Cubic Hermite interpolation on [0, 1] between `start = [value, rate]`
/// at 0 and `end` at 1 (rates per unit `u`).
fn hermite(u: f64, start: [f64; 2], end: [f64; 2]) -> f64 {
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * start[0]
        + (u3 - 2.0 * u2 + u) * start[1]
        + (-2.0 * u3 + 3.0 * u2) * end[0]
        + (u3 - u2) * end[1]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    a.map(|v| v * s)
}

fn transpose(m: &Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// `R_z(yaw) R_y(pitch) R_x(roll)`.
fn zyx(yaw: f64, pitch: f64, roll: f64) -> Mat3 {
    rot::mat_mul(
        &rot::mat_mul(&rot::rz(yaw), &rot::ry(pitch)),
        &rot::rx(roll),
    )
}

/// Pitch (rad, toes down positive) of a frame's x axis against the
/// horizontal.
fn pitch_of(m: &Mat3) -> f64 {
    (-m[2][0]).atan2(m[0][0].hypot(m[1][0]))
}

fn sigma(side: Side) -> f64 {
    match side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    }
}

/// Smooth minimum of two values: exactly the minimum when they differ by
/// `tau` or more, at most `tau / 4` below it, continuously differentiable.
fn soft_min(a: f64, b: f64, tau: f64) -> f64 {
    let d = (a - b).abs();
    let m = a.min(b);
    if d >= tau {
        m
    } else {
        m - (tau - d) * (tau - d) / (4.0 * tau)
    }
}

/// One footprint: where a foot rests flat, and when it arrives and leaves.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Footprint {
    /// Ankle joint centre when the foot is flat (world).
    pub ankle: [f64; 3],
    /// Heading of the foot (rad about +Z).
    pub yaw: f64,
    /// Heel strike time; `None` for the initial stance.
    pub arrive: Option<f64>,
    /// Lift-off time; `None` for the final stance.
    pub leave: Option<f64>,
    /// Heel off and toe off times when it leaves rolling over the ball.
    pub heel_off: Option<(f64, f64)>,
    /// Pitch at toe off of the prescribed heel-rise profile (rad).
    pub rise: f64,
    /// Pitch at heel strike (rad, toes up negative; 0: lands flat).
    pub strike: f64,
    /// While rolling over the ball, the pitch passes from the prescribed
    /// profile to the one solved for the normative knee over this interval.
    pub solve: Option<(f64, f64)>,
    /// The limb's gait phase is `(t - t_ref) / stride` on this footprint.
    pub t_ref: f64,
}

/// Where one foot should be.
#[derive(Clone, Copy, Debug)]
struct FootTarget {
    ankle: [f64; 3],
    pitch: f64,
    yaw: f64,
    /// Toe segment pitch relative to the foot (rad, toes down positive).
    toe: f64,
}

impl FootTarget {
    fn rot(&self) -> Mat3 {
        rot::mat_mul(&rot::rz(self.yaw), &rot::ry(self.pitch))
    }
}

/// The pelvis at one instant.
#[derive(Clone, Copy, Debug)]
struct Pelvis {
    /// Midpoint of the hip joint centres (world).
    origin: [f64; 3],
    rot: Mat3,
    /// Heading of the path (rad).
    heading: f64,
    /// Pelvis yaw, tilt and roll (rad).
    yaw: f64,
    tilt: f64,
    roll: f64,
}

/// What a foot is doing at one instant.
#[derive(Clone, Copy, Debug)]
enum FootState {
    /// On footprint `i` of its side.
    Contact(usize),
    /// In the air from footprint `i` to `i + 1`.
    Swing(usize),
}

/// Everything computed at one instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kinematics {
    pub segments: [SegmentPose; SEGMENTS],
    pub legs: [[f64; 6]; 2],
    pub ankles: [[f64; 3]; 2],
    pub balls: [[f64; 3]; 2],
    pub com: [f64; 3],
}

/// The planned walk.
#[derive(Clone, Debug)]
pub(crate) struct Walk {
    pub body: Body,
    /// Step time (s).
    pub step_time: f64,
    /// Stride time (s), two steps.
    pub stride: f64,
    /// Mean walking speed (m/s).
    pub speed: f64,
    /// Path curvature (rad/m).
    pub curvature: f64,
    /// Scale of the normative sagittal hip curve.
    pub hip_scale: f64,
    /// Motion starts (end of the standing start).
    pub t_start: f64,
    /// First heel strike (right foot).
    pub t_first: f64,
    /// Last heel strike (feet side by side).
    pub t_last: f64,
    /// Motion ends.
    pub t_end: f64,
    /// Pelvis speed ramps: durations up and down, start of the ramp down.
    ramp_up: f64,
    ramp_down: f64,
    t_ramp_down: f64,
    /// Number of steps (the last brings the feet side by side).
    pub steps: usize,
    /// Footprints per side (`Side::index`), in time order.
    pub feet: [Vec<Footprint>; 2],
    /// Right-leg support weight keyframes `(t, w)`.
    weights: Vec<(f64, f64)>,
}

impl Walk {
    /// Plans the walk of validated parameters.
    pub fn new(p: &GaitParams) -> Result<Walk, GaitError> {
        let body = Body::from_height(p.height);
        let step_time = 60.0 / p.cadence;
        let stride = 2.0 * step_time;
        let step_length = p.step_length;
        let speed = step_length / step_time;
        let curvature = p.turn_rate.to_radians() / speed;

        let hip_scale = fit_hip_scale(&body, step_length)?;
        let lead = LEAD;
        let pitch_strike = strike_pitch(hip_scale);
        let pitch_toe_off = toe_off_pitch(hip_scale);

        let t = step_time;
        let t_start = p.stand_start;
        let (ramp_up, ramp_down) = (2.0 * t, 1.4 * t);
        // The pelvis follows `s = v (t - t_start - ramp_up / 2)` once up to
        // speed; at the first heel strike it is `lead` steps behind the
        // right footprint (arc length L).
        let t_first = t_start + ramp_up / 2.0 + (1.0 - lead) * t;
        // It comes to rest over the last footprints `ramp_down / 2 - (1 -
        // lead) T` after the last heel strike.
        let tail = (0.5 * ramp_down - (1.0 - lead) * t).max(0.3 * t);
        let room = p.duration - p.stand_end - tail - t_first;
        let steps = if room >= t {
            (room / t + 1e-9).floor() as usize + 1
        } else {
            0
        };
        if steps < 2 {
            return Err(GaitError::TooShort {
                duration: p.duration,
                minimum: t_first + t + tail + p.stand_end,
            });
        }
        let t_last = t_first + (steps - 1) as f64 * t;
        let t_ramp_down = t_start + 0.5 * (ramp_up - ramp_down) + (steps - 1) as f64 * t;
        let t_end = t_last + tail;

        let half = 0.5 * p.step_width;
        let place = |s: f64, side: Side| -> ([f64; 3], f64) {
            let yaw = curvature * s;
            let c = path_point(curvature, s);
            let off = match side {
                Side::Left => half,
                Side::Right => -half,
            };
            (
                [
                    c[0] - yaw.sin() * off,
                    c[1] + yaw.cos() * off,
                    body.ankle_height,
                ],
                yaw,
            )
        };
        let mut feet: [Vec<Footprint>; 2] = [Vec::new(), Vec::new()];
        let t_lift_first = t_first - 0.8 * t;
        // The first swing foot rises on its toes once the left leg has
        // taken the support.
        let t_rise_first = t_lift_first - 0.35 * t;
        let regular_solve = |t_to: f64| {
            Some((
                t_to - DOUBLE_SUPPORT * stride - HANDOVER * t,
                t_to - 0.5 * DOUBLE_SUPPORT * stride,
            ))
        };
        for side in Side::BOTH {
            let (ankle, yaw) = place(0.0, side);
            let (leave, heel_off, solve, t_ref) = match side {
                Side::Right => (
                    t_lift_first,
                    t_rise_first,
                    Some((t_rise_first, t_lift_first - 0.05 * t)),
                    t_first - 2.0 * t,
                ),
                Side::Left => (
                    t_first + 0.2 * t,
                    t_first - t + HEEL_OFF * stride,
                    regular_solve(t_first + 0.2 * t),
                    t_first - t,
                ),
            };
            feet[side.index()].push(Footprint {
                ankle,
                yaw,
                arrive: None,
                leave: Some(leave),
                heel_off: Some((heel_off, leave)),
                // The first swing foot's rise is all solved.
                rise: if side == Side::Right {
                    0.0
                } else {
                    pitch_toe_off
                },
                strike: 0.0,
                solve,
                t_ref,
            });
        }
        for j in 1..=steps {
            let side = if j % 2 == 1 { Side::Right } else { Side::Left };
            let s = if j < steps {
                j as f64 * step_length
            } else {
                (steps - 1) as f64 * step_length
            };
            let (ankle, yaw) = place(s, side);
            let tj = t_first + (j - 1) as f64 * t;
            let leave = (j + 2 <= steps).then_some(tj + 1.2 * t);
            feet[side.index()].push(Footprint {
                ankle,
                yaw,
                arrive: Some(tj),
                leave,
                heel_off: leave.map(|l| (tj + HEEL_OFF * stride, l)),
                rise: pitch_toe_off,
                // The last step, beside the other foot, lands flatter.
                strike: if j < steps {
                    pitch_strike
                } else {
                    0.3 * pitch_strike
                },
                solve: leave.and_then(regular_solve),
                t_ref: tj,
            });
        }

        // Right-leg share of the support (sets the pelvis height).
        // The left leg takes the support before the right foot rolls off;
        // before each heel strike the support passes to the landing leg.
        let mut weights = vec![(t_start, 0.5), (t_rise_first, 0.0)];
        for j in 1..=steps {
            let tj = t_first + (j - 1) as f64 * t;
            let right_leads = j % 2 == 1;
            let before = if right_leads { 0.0 } else { 1.0 };
            weights.push((tj - HANDOVER * t, before));
            if j < steps {
                weights.push((tj, 1.0 - before));
            } else {
                weights.push((tj + tail.min(0.3 * t), 0.5));
            }
        }

        Ok(Walk {
            body,
            step_time,
            stride,
            speed,
            curvature,
            hip_scale,
            t_start,
            t_first,
            t_last,
            t_end,
            ramp_up,
            ramp_down,
            t_ramp_down,
            steps,
            feet,
            weights,
        })
    }

    /// Gait phase of the right leg (continuous; 0 at its first strike).
    fn phase_right(&self, t: f64) -> f64 {
        (t - self.t_first) / self.stride
    }

    /// 0 while standing, 1 while walking, smooth in between.
    fn envelope(&self, t: f64) -> f64 {
        let up = smooth((t - self.t_start) / (self.t_first - self.t_start));
        let t0 = self.t_last - 0.5 * self.step_time;
        let down = smooth((t - t0) / (self.t_end - t0));
        up * (1.0 - down)
    }

    /// Arc length of the pelvis along the path.
    fn arc(&self, t: f64) -> f64 {
        self.speed
            * (self.ramp_up * smooth_integral((t - self.t_start) / self.ramp_up)
                - self.ramp_down * smooth_integral((t - self.t_ramp_down) / self.ramp_down))
    }

    fn right_weight(&self, t: f64) -> f64 {
        let w = &self.weights;
        let Some(first) = w.first() else { return 0.5 };
        if t <= first.0 {
            return first.1;
        }
        for k in w.windows(2) {
            let (a, b) = (k[0], k[1]);
            if t < b.0 {
                let span = b.0 - a.0;
                return if span > 0.0 {
                    a.1 + (b.1 - a.1) * smooth((t - a.0) / span)
                } else {
                    b.1
                };
            }
        }
        w.last().map_or(0.5, |l| l.1)
    }

    fn foot_state(&self, side: Side, t: f64) -> FootState {
        let fps = &self.feet[side.index()];
        let mut i = 0;
        for (k, fp) in fps.iter().enumerate() {
            if fp.arrive.is_none_or(|a| a <= t) {
                i = k;
            }
        }
        match fps.get(i).and_then(|fp| fp.leave) {
            Some(l) if t >= l && i + 1 < fps.len() => FootState::Swing(i),
            _ => FootState::Contact(i),
        }
    }

    /// The foot on footprint `fp` at time `t` (formulas valid slightly
    /// outside the contact interval too, for derivatives).
    fn contact_target(&self, fp: &Footprint, t: f64) -> FootTarget {
        let phase = (t - fp.t_ref) / self.stride;
        let mut pitch = 0.0;
        if fp.arrive.is_some() && phase < FOOT_FLAT {
            let u = 1.0 - phase / FOOT_FLAT;
            pitch = fp.strike * u * u;
        } else if let Some((t0, t1)) = fp.heel_off.filter(|h| t > h.0) {
            let u = (t - t0) / (t1 - t0);
            pitch = fp.rise * u * u;
        }
        let yaw_rot = rot::rz(fp.yaw);
        let foot = rot::mat_mul(&yaw_rot, &rot::ry(pitch));
        let ankle = if pitch < 0.0 {
            // Rolling on the heel.
            let p = self.body.heel_point();
            let heel = add(fp.ankle, rot::mat_vec(&yaw_rot, p));
            rot::sub(heel, rot::mat_vec(&foot, p))
        } else if pitch > 0.0 {
            // Rolling over the ball, toes flat.
            let p = self.body.ball_point();
            let ball = add(fp.ankle, rot::mat_vec(&yaw_rot, p));
            rot::sub(ball, rot::mat_vec(&foot, p))
        } else {
            fp.ankle
        };
        FootTarget {
            ankle,
            pitch,
            yaw: fp.yaw,
            toe: if pitch > 0.0 { -pitch } else { 0.0 },
        }
    }

    /// The foot on footprint `fp` at `t` with the pelvis at `pelvis`: as
    /// [`Walk::contact_target`], except that in the double support before
    /// toe off the pitch of the rising foot moves over to the one that gives
    /// the leg its normative knee flexion (solved by bisection).
    fn contact_target_at(&self, side: Side, fp: &Footprint, t: f64, pelvis: &Pelvis) -> FootTarget {
        let prescribed = self.contact_target(fp, t);
        let Some((r0, r1)) = fp.solve else {
            return prescribed;
        };
        let r = smooth((t - r0) / (r1 - r0));
        if r <= 0.0 {
            return prescribed;
        }
        let phase = (t - fp.t_ref) / self.stride;
        let hip = add(
            pelvis.origin,
            rot::mat_vec(&pelvis.rot, self.hip_offset(side)),
        );
        let ankle_at = |pitch: f64| self.ball_roll_ankle(fp, pitch);
        // The pitch at which the hip-ankle distance is `l` (clamped to the
        // pitch range).
        let pitch_for = |l: f64| {
            let excess = |pitch: f64| rot::norm(rot::sub(hip, ankle_at(pitch))) - l;
            let (mut lo, mut hi) = (0.0, MAX_PITCH);
            if excess(lo) <= 0.0 {
                return lo;
            }
            if excess(hi) >= 0.0 {
                return hi;
            }
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if excess(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let solved = pitch_for(self.body.leg_length(curve(&nv::KNEE_FLEXION, phase)));
        let mut pitch = prescribed.pitch + r * (solved - prescribed.pitch);
        // While the blend is under way the leg must still reach its foot
        // (a kink, not a jump, where this acts: before the blend the
        // prescribed pitch reaches).
        pitch = pitch.max(pitch_for(self.body.leg_length(KNEE_MIN)));
        FootTarget {
            ankle: ankle_at(pitch),
            pitch,
            yaw: fp.yaw,
            toe: -pitch,
        }
    }

    /// The ankle of the foot on `fp` rolled over its ball to `pitch`.
    fn ball_roll_ankle(&self, fp: &Footprint, pitch: f64) -> [f64; 3] {
        let yaw_rot = rot::rz(fp.yaw);
        let p = self.body.ball_point();
        let ball = add(fp.ankle, rot::mat_vec(&yaw_rot, p));
        let foot = rot::mat_mul(&yaw_rot, &rot::ry(pitch));
        rot::sub(ball, rot::mat_vec(&foot, p))
    }

    /// Knee flexion (rad) the supporting leg on `fp` is given at `t`.
    fn knee_target(&self, fp: &Footprint, t: f64) -> f64 {
        let mut phase = ((t - fp.t_ref) / self.stride).clamp(0.0, TOE_OFF);
        if fp.leave.is_none() {
            phase = phase.min(0.35);
        }
        let mut e = self.envelope(t);
        if let Some((t0, t1)) = fp.heel_off {
            // Pre-swing flexion comes with the heel rise, even at the start.
            e += (1.0 - e) * smooth(3.0 * (t - t0) / (t1 - t0));
        }
        KNEE_STAND + e * (curve(&nv::KNEE_FLEXION, phase) - KNEE_STAND)
    }

    /// Pelvis orientation and ground position (height still unknown).
    fn pelvis_plan(&self, t: f64) -> Pelvis {
        let s = self.arc(t);
        let heading = self.curvature * s;
        let c = path_point(self.curvature, s);
        let ph = self.phase_right(t);
        let e = self.envelope(t);
        let sway = -e * SWAY * self.body.height * (core::f64::consts::TAU * (ph - SWAY_PEAK)).cos();
        let yaw = heading + e * self.hip_scale.min(1.0) * curve(&nv::PELVIC_ROTATION, ph);
        let tilt = e * curve(&nv::PELVIC_TILT, ph);
        let roll = -e * curve(&nv::PELVIC_OBLIQUITY, ph);
        Pelvis {
            origin: [
                c[0] - heading.sin() * sway,
                c[1] + heading.cos() * sway,
                0.0,
            ],
            rot: zyx(yaw, tilt, roll),
            heading,
            yaw,
            tilt,
            roll,
        }
    }

    fn hip_offset(&self, side: Side) -> [f64; 3] {
        [0.0, sigma(side) * 0.5 * self.body.hip_separation, 0.0]
    }

    /// The pelvis at `t`, its height set by the supporting legs.
    ///
    /// Each leg with a share of the support asks for the height at which
    /// it has its knee target: on the ground from its (prescribed) foot
    /// target, in the last moments of a swing from where it will land
    /// (extrapolated linearly back from heel strike), so that it lands with
    /// the normative heel-strike flexion. The asks are blended by the
    /// support shares, then kept below the height of a 0.5° knee of every
    /// leg on the ground.
    fn pelvis(&self, t: f64) -> Pelvis {
        let mut pelvis = self.pelvis_plan(t);
        let w_right = self.right_weight(t);
        let mut z = 0.0;
        let mut caps = [f64::INFINITY; 2];
        for side in Side::BOTH {
            let weight = match side {
                Side::Right => w_right,
                Side::Left => 1.0 - w_right,
            };
            let off = rot::mat_vec(&pelvis.rot, self.hip_offset(side));
            let height_for = |ankle: [f64; 3], knee: f64| {
                let dx = pelvis.origin[0] + off[0] - ankle[0];
                let dy = pelvis.origin[1] + off[1] - ankle[1];
                let l = self.body.leg_length(knee);
                ankle[2] + (l * l - dx * dx - dy * dy).max(1e-8).sqrt() - off[2]
            };
            let fps = &self.feet[side.index()];
            match self.foot_state(side, t) {
                FootState::Contact(i) => {
                    let Some(fp) = fps.get(i) else { continue };
                    let target = self.contact_target(fp, t);
                    let ankle = target.ankle;
                    if weight > 0.0 {
                        z += weight * height_for(ankle, self.knee_target(fp, t));
                    }
                    // A foot whose pitch is being solved reaches as high as
                    // its largest pitch allows.
                    let reach = match fp.solve {
                        Some((r0, r1)) if t > r0 => {
                            let r = smooth((t - r0) / (r1 - r0));
                            self.ball_roll_ankle(fp, target.pitch + r * (MAX_PITCH - target.pitch))
                        }
                        _ => ankle,
                    };
                    caps[side.index()] = height_for(reach, KNEE_MIN);
                }
                FootState::Swing(i) => {
                    if weight <= 0.0 {
                        continue;
                    }
                    let Some(b) = fps.get(i + 1) else { continue };
                    let Some(t1) = b.arrive else { continue };
                    let h = DIFF_STEP;
                    let a0 = self.contact_target(b, t1).ankle;
                    let am = self.contact_target(b, t1 - h).ankle;
                    let ap = self.contact_target(b, t1 + h).ankle;
                    let ankle = [0, 1, 2].map(|k| a0[k] + (t - t1) * (ap[k] - am[k]) / (2.0 * h));
                    let phase = (t - b.t_ref) / self.stride;
                    let knee = KNEE_STAND
                        + self.envelope(t) * (curve(&nv::KNEE_FLEXION, phase) - KNEE_STAND);
                    z += weight * height_for(ankle, knee);
                }
            }
        }
        for cap in caps {
            if cap.is_finite() {
                z = soft_min(z, cap, SOFT_MIN);
            }
        }
        pelvis.origin[2] = z;
        pelvis
    }

    /// The normative leg angles of the swing at gait phase `phase`
    /// (sagittal hip scaled, see [`Walk::hip_scale`]), their excursion
    /// from standing scaled by `amplitude`.
    fn nominal_angles(&self, phase: f64, amplitude: f64) -> [f64; 6] {
        let full = [
            self.hip_scale
                * (curve(&nv::HIP_FLEXION, phase) - deg(nv::HIP_FLEXION_STANDING_OFFSET_DEG)),
            -curve(&nv::HIP_ADDUCTION, phase),
            curve(&nv::HIP_INTERNAL_ROTATION, phase),
            curve(&nv::KNEE_FLEXION, phase),
            curve(&nv::ANKLE_DORSIFLEXION, phase),
            0.0,
        ];
        let mut a = full.map(|v| amplitude * v);
        a[3] += (1.0 - amplitude) * KNEE_STAND;
        a
    }

    /// The angles that put the foot of `side` on footprint `fp` at `t`.
    fn contact_angles(&self, side: Side, fp: &Footprint, t: f64) -> [f64; 6] {
        let pelvis = self.pelvis(t);
        let hip = add(
            pelvis.origin,
            rot::mat_vec(&pelvis.rot, self.hip_offset(side)),
        );
        let target = self.contact_target_at(side, fp, t, &pelvis);
        leg_ik(
            side,
            &self.body,
            &pelvis.rot,
            hip,
            target.ankle,
            &target.rot(),
        )
    }

    /// The swing leg of `side` between footprints `i` and `i + 1` at `t`:
    /// the normative angles plus, per angle, a cubic Hermite correction
    /// that matches the angles and rates of the supporting leg at toe off
    /// and at the next heel strike. Returns the angles and the swing
    /// progress `u` (0 at toe off, 1 at heel strike).
    fn swing_angles(&self, side: Side, i: usize, t: f64) -> Option<([f64; 6], f64)> {
        let fps = &self.feet[side.index()];
        let (a, b) = (fps.get(i)?, fps.get(i + 1)?);
        let (t0, t1) = (a.leave?, b.arrive?);
        let span = (t1 - t0).max(1e-6);
        let u = ((t - t0) / span).clamp(0.0, 1.0);
        let phase_of = |tt: f64| TOE_OFF + (1.0 - TOE_OFF) * (tt - t0) / span;
        // The first and last swings cover half a stride, from and to
        // standing: they swing less.
        let stride = rot::norm(rot::sub(b.ankle, a.ankle));
        let amplitude = if stride < 1.5 * self.speed * self.step_time {
            HALF_STRIDE_AMPLITUDE
        } else {
            1.0
        };
        let h = DIFF_STEP;
        let ends = |fp: &Footprint, te: f64| {
            let (c0, cm, cp) = (
                self.contact_angles(side, fp, te),
                self.contact_angles(side, fp, te - h),
                self.contact_angles(side, fp, te + h),
            );
            let (n0, nm, np) = (
                self.nominal_angles(phase_of(te), amplitude),
                self.nominal_angles(phase_of(te - h), amplitude),
                self.nominal_angles(phase_of(te + h), amplitude),
            );
            let mut d = [[0.0; 2]; 6];
            for (k, dk) in d.iter_mut().enumerate() {
                *dk = [
                    c0[k] - n0[k],
                    ((cp[k] - cm[k]) - (np[k] - nm[k])) / (2.0 * h) * span,
                ];
            }
            d
        };
        let mut d0 = ends(a, t0);
        // The foot leaves the floor turning at the normative ankle rate:
        // matching the faster roll over the ball would carry it on into a
        // deep plantarflexion early in the swing.
        d0[4][1] = 0.0;
        let mut d1 = ends(b, t1);
        // The foot comes down onto its heel: it arrives turning toes-down
        // more slowly than the heel rocker continues, so the heel descends
        // onto the floor (at about heel distance × this rate).
        if b.strike < 0.0 {
            d1[4][1] += STRIKE_PITCH_RATE * span;
        }
        let mut angles = self.nominal_angles(phase_of(t), amplitude);
        for (k, v) in angles.iter_mut().enumerate() {
            *v += hermite(u, d0[k], d1[k]);
        }
        Some((angles, u))
    }

    /// Swing angles kept clear of the floor by `CLEARANCE · sin²(π u)`:
    /// toe tips too low are raised at the toe joint, the ball of the foot by
    /// dorsiflexing the ankle, the heel by raising the ankle (foot
    /// orientation kept, leg solved again). Each correction starts smoothly
    /// and none acts at toe off or heel strike. Returns angles and toe
    /// pitch.
    fn clear(
        &self,
        side: Side,
        pelvis: &Pelvis,
        angles: [f64; 6],
        toe: f64,
        u: f64,
    ) -> ([f64; 6], f64) {
        let b = &self.body;
        let hip = add(
            pelvis.origin,
            rot::mat_vec(&pelvis.rot, self.hip_offset(side)),
        );
        let wanted = CLEARANCE * (core::f64::consts::PI * u).sin().powi(2) - CLEARANCE_SMOOTH;
        let fk = |angles: &[f64; 6]| {
            let (thigh, shank, foot) =
                human::leg_orientations_from_angles(side, &pelvis.rot, angles);
            let ankle = add(
                add(hip, rot::mat_vec(&thigh, [0.0, 0.0, -b.thigh])),
                rot::mat_vec(&shank, [0.0, 0.0, -b.shank]),
            );
            (ankle, foot)
        };
        let horizontal = |a: [f64; 3], p: [f64; 3]| (p[0] - a[0]).hypot(p[1] - a[1]).max(0.03);
        let mut angles = angles;
        let mut toe = toe;
        // Toe tip, by the toe joint.
        let (ankle, foot) = fk(&angles);
        let ball = add(ankle, rot::mat_vec(&foot, b.ball_point()));
        let tip = add(
            ball,
            rot::mat_vec(&rot::mat_mul(&foot, &rot::ry(toe)), b.toe_tip_in_toe()),
        );
        let lift = smooth_positive(wanted - tip[2], CLEARANCE_SMOOTH);
        toe -= lift / horizontal(ball, tip);
        // Ball of the foot, by the ankle.
        let sole = add(ankle, rot::mat_vec(&foot, b.ball_sole_point()));
        let lift = smooth_positive(wanted - sole[2], CLEARANCE_SMOOTH);
        angles[4] += lift / horizontal(ankle, sole);
        // Heel, by raising the ankle.
        let (ankle, foot) = fk(&angles);
        let heel = add(ankle, rot::mat_vec(&foot, b.heel_point()));
        let lift = smooth_positive(wanted - heel[2], CLEARANCE_SMOOTH);
        if lift > 0.0 {
            angles = leg_ik(
                side,
                b,
                &pelvis.rot,
                hip,
                add(ankle, [0.0, 0.0, lift]),
                &foot,
            );
        }
        (angles, toe)
    }

    /// The leg angles of `side` at `t` (pelvis `pelvis`), the toe pitch,
    /// and the ankle target when the foot is on the ground.
    fn leg(&self, side: Side, t: f64, pelvis: &Pelvis) -> ([f64; 6], f64, Option<[f64; 3]>) {
        let fps = &self.feet[side.index()];
        let contact = |i: usize| {
            let fp = fps.get(i).or(fps.first())?;
            let target = self.contact_target_at(side, fp, t, pelvis);
            let hip = add(
                pelvis.origin,
                rot::mat_vec(&pelvis.rot, self.hip_offset(side)),
            );
            let angles = leg_ik(
                side,
                &self.body,
                &pelvis.rot,
                hip,
                target.ankle,
                &target.rot(),
            );
            Some((angles, target.toe, Some(target.ankle)))
        };
        let plan = match self.foot_state(side, t) {
            FootState::Contact(i) => contact(i),
            FootState::Swing(i) => self
                .swing_angles(side, i, t)
                .map(|(angles, u)| {
                    // The toes leave the floor flat and turn into line with
                    // the foot over the first 40 % of the swing.
                    let (_, _, foot) =
                        human::leg_orientations_from_angles(side, &pelvis.rot, &angles);
                    let toe = -pitch_of(&foot) * (1.0 - smooth(u / 0.4));
                    let (angles, toe) = self.clear(side, pelvis, angles, toe, u);
                    (angles, toe, None)
                })
                .or_else(|| contact(i)),
        };
        plan.unwrap_or(([0.0; 6], 0.0, None))
    }

    /// Which parts of each foot touch the floor at `t`:
    /// `[side.index()][0 = heel, 1 = toe]` (the heel while rolling on it or
    /// flat, the toes while flat or rolling over the ball).
    pub fn contacts(&self, t: f64) -> [[bool; 2]; 2] {
        let mut c = [[false; 2]; 2];
        let pelvis = self.pelvis(t);
        for side in Side::BOTH {
            if let FootState::Contact(i) = self.foot_state(side, t)
                && let Some(fp) = self.feet[side.index()].get(i)
            {
                let pitch = self.contact_target_at(side, fp, t, &pelvis).pitch;
                c[side.index()] = [pitch <= 0.0, pitch >= 0.0];
            }
        }
        c
    }

    /// Segment poses, leg angles, feet and centre of mass at `t`.
    pub fn kinematics(&self, t: f64) -> Result<Kinematics, GaitError> {
        let b = &self.body;
        let hgt = b.height;
        let pelvis = self.pelvis(t);
        let mut seg = [SegmentPose::IDENTITY; SEGMENTS];
        let mut put = |s: Segment, position: [f64; 3], m: &Mat3| {
            seg[s.index()] = SegmentPose {
                position,
                orientation: rot::mat_to_quat(m),
            };
        };
        put(Segment::Pelvis, pelvis.origin, &pelvis.rot);

        let mut legs = [[0.0; 6]; 2];
        let mut ankles = [[0.0; 3]; 2];
        let mut balls = [[0.0; 3]; 2];
        let mut com = [0.0; 3];
        let mut add_mass = |m: f64, p: [f64; 3]| {
            for k in 0..3 {
                com[k] += m * p[k];
            }
        };
        for side in Side::BOTH {
            let (angles, toe_pitch, target) = self.leg(side, t, &pelvis);
            let hip = add(
                pelvis.origin,
                rot::mat_vec(&pelvis.rot, self.hip_offset(side)),
            );
            let (thigh, shank, foot) =
                human::leg_orientations_from_angles(side, &pelvis.rot, &angles);
            let knee = add(hip, rot::mat_vec(&thigh, [0.0, 0.0, -b.thigh]));
            let ankle = add(knee, rot::mat_vec(&shank, [0.0, 0.0, -b.shank]));
            if let Some(target) = target {
                let miss = rot::norm(rot::sub(ankle, target));
                if miss.is_nan() || miss > REACH_TOLERANCE {
                    return Err(GaitError::Unreachable {
                        time: t,
                        side,
                        miss,
                    });
                }
            }
            let ball = add(ankle, rot::mat_vec(&foot, b.ball_point()));
            let toe = rot::mat_mul(&foot, &rot::ry(toe_pitch));
            put(Segment::upper_leg(side), hip, &thigh);
            put(Segment::lower_leg(side), knee, &shank);
            put(Segment::foot(side), ankle, &foot);
            put(Segment::toe(side), ball, &toe);
            legs[side.index()] = angles;
            ankles[side.index()] = ankle;
            balls[side.index()] = ball;
            add_mass(
                mass::THIGH,
                add(hip, scale(rot::sub(knee, hip), mass::LEG_COM)),
            );
            add_mass(
                mass::SHANK,
                add(knee, scale(rot::sub(ankle, knee), mass::LEG_COM)),
            );
            add_mass(mass::FOOT, add(ankle, scale(rot::sub(ball, ankle), 0.5)));
        }

        // Trunk, head and arms: the lumbar segments share the pelvis
        // motion decreasingly, the thorax counter-rotates by half the
        // pelvic rotation, neck and head face the path.
        let e = self.envelope(t);
        let dyaw = pelvis.yaw - pelvis.heading;
        let part = |f: f64| zyx(pelvis.heading + f * dyaw, f * pelvis.tilt, f * pelvis.roll);
        let chain: [(Segment, Mat3, f64); 6] = [
            (Segment::L5, part(0.75), 0.05),
            (Segment::L3, part(0.5), 0.05),
            (Segment::T12, part(0.25), 0.05),
            (Segment::T8, part(-0.5), 0.06),
            (Segment::Neck, rot::rz(pelvis.heading), 0.08),
            (Segment::Head, rot::rz(pelvis.heading), 0.05),
        ];
        let mut pos = pelvis.origin;
        let mut below = pelvis.rot;
        let mut t8 = (pelvis.origin, pelvis.rot);
        let mut head = (pelvis.origin, pelvis.rot);
        for (s, m, len) in chain {
            pos = add(pos, rot::mat_vec(&below, [0.0, 0.0, len * hgt]));
            put(s, pos, &m);
            if s == Segment::T8 {
                t8 = (pos, m);
            }
            if s == Segment::Head {
                head = (pos, m);
            }
            below = m;
        }
        let swing = e
            * self.hip_scale.min(1.0)
            * deg(ARM_SWING_DEG)
            * (core::f64::consts::TAU * self.phase_right(t)).cos();
        let mut shoulders = [[0.0; 3]; 2];
        for side in Side::BOTH {
            let (shoulder, upper, fore, hand) = match side {
                Side::Right => (
                    Segment::RightShoulder,
                    Segment::RightUpperArm,
                    Segment::RightForeArm,
                    Segment::RightHand,
                ),
                Side::Left => (
                    Segment::LeftShoulder,
                    Segment::LeftUpperArm,
                    Segment::LeftForeArm,
                    Segment::LeftHand,
                ),
            };
            let sg = sigma(side);
            // Right arm back when the right leg is forward (phase 0).
            let flex = if side == Side::Right { -swing } else { swing };
            let sc = add(
                t8.0,
                rot::mat_vec(&t8.1, [0.0, sg * 0.02 * hgt, 0.07 * hgt]),
            );
            let gh = add(
                t8.0,
                rot::mat_vec(&t8.1, [0.0, sg * 0.10 * hgt, 0.07 * hgt]),
            );
            let r_upper = rot::mat_mul(&t8.1, &rot::ry(-flex));
            let r_fore = rot::mat_mul(&r_upper, &rot::ry(-deg(ELBOW_DEG)));
            let elbow = add(gh, rot::mat_vec(&r_upper, [0.0, 0.0, -b.upper_arm]));
            let wrist = add(elbow, rot::mat_vec(&r_fore, [0.0, 0.0, -b.forearm]));
            put(shoulder, sc, &t8.1);
            put(upper, gh, &r_upper);
            put(fore, elbow, &r_fore);
            put(hand, wrist, &r_fore);
            shoulders[side.index()] = gh;
            add_mass(
                mass::UPPER_ARM,
                add(gh, scale(rot::sub(elbow, gh), mass::UPPER_ARM_COM)),
            );
            add_mass(
                mass::FOREARM,
                add(elbow, scale(rot::sub(wrist, elbow), mass::FOREARM_COM)),
            );
            add_mass(
                mass::HAND,
                add(
                    wrist,
                    rot::mat_vec(&r_fore, [0.0, 0.0, -mass::HAND_COM * 0.108 * hgt]),
                ),
            );
        }
        let mid_shoulder = scale(add(shoulders[0], shoulders[1]), 0.5);
        add_mass(mass::TRUNK, scale(add(pelvis.origin, mid_shoulder), 0.5));
        add_mass(
            mass::HEAD_NECK,
            add(head.0, rot::mat_vec(&head.1, [0.0, 0.0, 0.04 * hgt])),
        );
        Ok(Kinematics {
            segments: seg,
            legs,
            ankles,
            balls,
            com,
        })
    }
}

/// Point of the path at arc length `s` for curvature `k` (starts at the
/// origin heading +X).
pub(crate) fn path_point(k: f64, s: f64) -> [f64; 2] {
    if (k * s).abs() < 1e-12 {
        return [s, 0.0];
    }
    let a = k * s;
    [a.sin() / k, 2.0 * (0.5 * a).sin().powi(2) / k]
}

/// The six leg angles that put the ankle of `side` at `ankle` with the foot
/// orientation `foot`, hip at `hip`, pelvis orientation `pelvis` (exact:
/// knee from the hip-ankle distance, ankle angles from the hip direction in
/// the foot frame, hip angles from the remaining rotation). An unreachable
/// target straightens the knee.
pub(crate) fn leg_ik(
    side: Side,
    body: &Body,
    pelvis: &Mat3,
    hip: [f64; 3],
    ankle: [f64; 3],
    foot: &Mat3,
) -> [f64; 6] {
    let sg = sigma(side);
    let (lt, ls) = (body.thigh, body.shank);
    let r = rot::mat_tvec(foot, rot::sub(hip, ankle));
    let n2 = rot::dot(r, r);
    let cos_k = ((n2 - lt * lt - ls * ls) / (2.0 * lt * ls)).clamp(-1.0, 1.0);
    let knee = cos_k.acos();
    let w = [-lt * knee.sin(), 0.0, ls + lt * knee.cos()];
    // r = R_x(beta) R_y(d) w
    let beta = (-r[1]).atan2(r[2]);
    let zp = r[1].hypot(r[2]);
    let dorsi = r[0].atan2(zp) - w[0].atan2(w[2]);
    let ankle_rot = rot::mat_mul(&rot::ry(-dorsi), &rot::rx(-beta));
    let shank = rot::mat_mul(foot, &transpose(&ankle_rot));
    let thigh = rot::mat_mul(&shank, &rot::ry(-knee));
    let (hy, hx, hz) = rot::cardan_yxz(&rot::mat_tmul(pelvis, &thigh));
    [-hy, sg * hx, -sg * hz, knee, dorsi, sg * beta]
}

/// Ankle (x forward, z up) relative to the hip and foot pitch (toes down
/// positive) of the sagittal normative leg at `phase`, hip scaled.
fn sagittal_fk(body: &Body, phase: f64, hip_scale: f64) -> (f64, f64, f64) {
    let h = hip_scale * (curve(&nv::HIP_FLEXION, phase) - deg(nv::HIP_FLEXION_STANDING_OFFSET_DEG));
    let k = curve(&nv::KNEE_FLEXION, phase);
    let a = curve(&nv::ANKLE_DORSIFLEXION, phase);
    let x = body.thigh * h.sin() + body.shank * (h - k).sin();
    let z = -body.thigh * h.cos() - body.shank * (h - k).cos();
    (x, z, k - h - a)
}

fn strike_pitch(hip_scale: f64) -> f64 {
    let h = hip_scale * (curve(&nv::HIP_FLEXION, 0.0) - deg(nv::HIP_FLEXION_STANDING_OFFSET_DEG));
    (curve(&nv::KNEE_FLEXION, 0.0) - h - curve(&nv::ANKLE_DORSIFLEXION, 0.0)).min(deg(-2.0))
}

fn toe_off_pitch(hip_scale: f64) -> f64 {
    let p = TOE_OFF;
    let h = hip_scale * (curve(&nv::HIP_FLEXION, p) - deg(nv::HIP_FLEXION_STANDING_OFFSET_DEG));
    (curve(&nv::KNEE_FLEXION, p) - h - curve(&nv::ANKLE_DORSIFLEXION, p)).max(deg(5.0))
}

/// x of the flat-foot ankle when the foot at pitch `pitch` with ankle at x
/// rolls about the point `p` (foot frame) back to flat.
fn flat_x(x: f64, pitch: f64, p: [f64; 3]) -> f64 {
    x + (pitch.cos() * p[0] + pitch.sin() * p[2]) - p[0]
}

/// Step length of the normative leg pair with the hip scaled by `s`, and
/// the leading footprint's distance ahead of the hip at heel strike.
fn fk_step(body: &Body, s: f64) -> (f64, f64) {
    let (xl, _, _) = sagittal_fk(body, 0.0, s);
    let lead = flat_x(xl, strike_pitch(s), body.heel_point());
    let (xt, _, _) = sagittal_fk(body, 0.5, s);
    let u = (0.5 - HEEL_OFF) / (TOE_OFF - HEEL_OFF);
    let trail = flat_x(xt, toe_off_pitch(s) * u * u, body.ball_point());
    (lead - trail, lead)
}

/// The hip scale whose normative step (see [`fk_step`]) is `step`.
fn fit_hip_scale(body: &Body, step: f64) -> Result<f64, GaitError> {
    let (mut lo, mut hi) = (0.02, 2.0);
    let (s_max, _) = fk_step(body, hi);
    let (s_min, _) = fk_step(body, lo);
    if step < s_min {
        // Shorter than the normative knee and ankle alone make: the swing
        // correction covers the difference.
        return Ok(lo);
    }
    if step.is_nan() || step > s_max {
        return Err(GaitError::OutOfRange {
            name: "step_length",
            unit: "m",
            value: step,
            min: s_min,
            max: s_max,
        });
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if fk_step(body, mid).0 < step {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    Ok(s)
}
