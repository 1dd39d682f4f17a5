//! # Human joint-angle adaptation (\[P\] III-A, eq. 1, Fig. 3)
//!
//! Each robot joint `j` follows its mapped human angle
//! `q_h = sign_j · q_human + offset_j` ([`crate::model::HumanMapping`])
//! through a *joint tracking system*: a first-order tracker plus the
//! repulsive velocity of a potential field near the limits, saturated at the
//! robot's velocity limit, then integrated at the control period `Δt`:
//!
//! ```text
//!   q̇_cmd = sat_{±q̇_max}( K (q_h − q) + q̇_re(q) )
//!   q⁺    = clamp( q + Δt q̇_cmd , q_min , q_max ),     q̇ = (q⁺ − q) / Δt
//! ```
//!
//! Near a limit (within `q0`) the repulsive field is stiff, and the
//! explicit step above would overshoot its equilibrium and chatter between
//! two values each tick; there the repulsion is taken implicitly
//! (`q⁺ = q + Δt sat(K (q_h − q) + q̇_re(q⁺))`, solved by bisection),
//! which settles smoothly.
//!
//! The repulsive velocity is \[P\] eq. 1 made continuous. As printed,
//! eq. 1 is `k1 exp(k2/(q − q_min))` for `q ≤ q_min + q0`, `0` inside and
//! `−k1 exp(k2/(q_max − q))` for `q ≥ q_max − q0`; it jumps from `0` to
//! `k1 e^{k2/q0}` at `q = q_min + q0` (and likewise at the upper side).
//! Here the value at the start distance is subtracted, so the field starts
//! from zero and grows without bound towards the limit:
//!
//! ```text
//!   q̇_re(q) =  k1 (e^{k2/(q − q_min)} − e^{k2/q0})   for q − q_min < q0
//!            − k1 (e^{k2/(q_max − q)} − e^{k2/q0})   for q_max − q < q0
//! ```
//!
//! (both terms are added when a joint's range is narrower than `2 q0`; at or
//! beyond a limit the term is infinite and the saturation makes it `±q̇_max`).
//!
//! The lower limit of each knee is `max(q_min, q_s)` with `q_s` = 5° by
//! default (\[P\] III-A and IV-C: the minimal, singularity-robust knee
//! angle). Because the field is infinite at the limit and the last step is a
//! clamp, the output never leaves `[q_min, q_max]` and `|q̇| ≤ q̇_max` for
//! any input, including jumps; a non-finite human angle is rejected, the
//! last good target is held and the joint is reported.
use crate::model::{Model, RobotInfo};

/// Parameters of the adaptation (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptParams {
    /// Tracking gain `K` (1/s).
    pub gain: f64,
    /// Start distance `q0` of the potential field (rad).
    pub q0: f64,
    /// Field amplitude `k1` (rad/s).
    pub k1: f64,
    /// Field steepness `k2` (rad).
    pub k2: f64,
    /// Minimal knee angle `q_s` (rad); \[P\]: 5°.
    pub knee_min: f64,
    /// Fraction of the robot's velocity limit used as saturation (0, 1].
    pub velocity_scale: f64,
}

impl AdaptParams {
    /// The defaults: `K` = 200 /s, `q0` = 0.1 rad, `k1` = 0.5 rad/s,
    /// `k2` = 0.05 rad, `q_s` = 5°, the full velocity limit.
    ///
    /// With these a human angle held beyond a limit settles about 0.02 rad
    /// inside it (where `K (q − q_h)` balances `q̇_re`).
    pub const DEFAULT: AdaptParams = AdaptParams {
        gain: 200.0,
        q0: 0.1,
        k1: 0.5,
        k2: 0.05,
        knee_min: 5.0 * core::f64::consts::PI / 180.0,
        velocity_scale: 1.0,
    };
}

impl Default for AdaptParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why the adaptation cannot be set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AdaptError {
    /// A parameter is out of its range (name, value).
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A joint's limits are unusable (lower ≥ upper after the knee limit,
    /// or a velocity limit that is not positive and finite).
    BadJointLimits {
        /// Joint index.
        joint: usize,
        /// Effective lower limit.
        lower: f64,
        /// Effective upper limit.
        upper: f64,
        /// Velocity limit.
        velocity: f64,
    },
}

/// Effective bounds of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointBounds {
    /// Lower position limit (rad), knee: `max(q_min, q_s)`.
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Velocity limit (rad/s), scaled.
    pub velocity: f64,
}

/// What one adaptation step saw in its input.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AdaptReport {
    /// Bit `j`: joint `j`'s target was not finite and the last good one was
    /// held.
    pub rejected: u64,
    /// The first rejected joint and its value.
    pub first_rejected: Option<(usize, f64)>,
    /// Bit `j`: joint `j`'s velocity was saturated this step.
    pub saturated: u64,
}

/// Continuous repulsive velocity of \[P\] eq. 1 (see the module docs).
pub fn repulsive_velocity(q: f64, b: &JointBounds, p: &AdaptParams) -> f64 {
    let offset = libm::exp(p.k2 / p.q0);
    let mut v = 0.0;
    let d_lo = q - b.lower;
    if d_lo < p.q0 {
        v += if d_lo > 0.0 {
            p.k1 * (libm::exp(p.k2 / d_lo) - offset)
        } else {
            f64::INFINITY
        };
    }
    let d_hi = b.upper - q;
    if d_hi < p.q0 {
        v -= if d_hi > 0.0 {
            p.k1 * (libm::exp(p.k2 / d_hi) - offset)
        } else {
            f64::INFINITY
        };
    }
    if v.is_nan() { 0.0 } else { v }
}

/// The joint tracking systems of all `NQ` joints.
#[derive(Clone, Copy, Debug)]
pub struct Adapter<const NQ: usize> {
    params: AdaptParams,
    dt: f64,
    bounds: [JointBounds; NQ],
    /// Per joint: `(sign, offset, leg side index, dof index)`.
    map: [(f64, f64, usize, usize); NQ],
    target: [f64; NQ],
    q: [f64; NQ],
    qd: [f64; NQ],
    started: bool,
}

impl<const NQ: usize> Adapter<NQ> {
    /// An adapter that is not set up: [`Adapter::init`] must run first.
    pub const EMPTY: Self = Adapter {
        params: AdaptParams::DEFAULT,
        dt: 0.001,
        bounds: [JointBounds {
            lower: 0.0,
            upper: 0.0,
            velocity: 0.0,
        }; NQ],
        map: [(0.0, 0.0, 0, 0); NQ],
        target: [0.0; NQ],
        q: [0.0; NQ],
        qd: [0.0; NQ],
        started: false,
    };

    /// Sets the adapter up for `model`/`robot` at control period `dt`.
    pub fn init(
        &mut self,
        model: &Model<NQ>,
        robot: &RobotInfo<NQ>,
        params: &AdaptParams,
        dt: f64,
    ) -> Result<(), AdaptError> {
        crate::param::positive(&[
            ("gain", params.gain),
            ("q0", params.q0),
            ("k1", params.k1),
            ("k2", params.k2),
            ("dt", dt),
        ])
        .map_err(|(name, value)| AdaptError::BadParameter { name, value })?;
        if params.gain * dt >= 1.0 {
            return Err(AdaptError::BadParameter {
                name: "gain * dt (must be < 1)",
                value: params.gain * dt,
            });
        }
        if !(params.knee_min.is_finite()) {
            return Err(AdaptError::BadParameter {
                name: "knee_min",
                value: params.knee_min,
            });
        }
        if !(params.velocity_scale > 0.0 && params.velocity_scale <= 1.0) {
            return Err(AdaptError::BadParameter {
                name: "velocity_scale",
                value: params.velocity_scale,
            });
        }
        for (j, (joint, b)) in model.joints.iter().zip(self.bounds.iter_mut()).enumerate() {
            let knee = robot.legs.iter().any(|l| l.knee == j);
            let lower = if knee {
                joint.limits.lower.max(params.knee_min)
            } else {
                joint.limits.lower
            };
            let upper = joint.limits.upper;
            let velocity = joint.limits.velocity * params.velocity_scale;
            if lower.is_nan()
                || upper.is_nan()
                || lower >= upper
                || !(velocity.is_finite() && velocity > 0.0)
            {
                return Err(AdaptError::BadJointLimits {
                    joint: j,
                    lower,
                    upper,
                    velocity,
                });
            }
            *b = JointBounds {
                lower,
                upper,
                velocity,
            };
        }
        for (j, (m, hm)) in self.map.iter_mut().zip(robot.human_map.iter()).enumerate() {
            let side = robot
                .legs
                .iter()
                .find(|l| l.joints.contains(&j))
                .map(|l| l.side.index());
            *m = match side {
                Some(s) => (hm.sign, hm.offset, s, crate::human::dof_index(hm.human)),
                // A joint outside the legs keeps its offset (held still).
                None => (0.0, hm.offset, 0, 0),
            };
        }
        self.params = *params;
        self.dt = dt;
        self.started = false;
        self.q = [0.0; NQ];
        self.qd = [0.0; NQ];
        self.target = [0.0; NQ];
        Ok(())
    }

    /// The effective joint bounds.
    pub fn bounds(&self) -> &[JointBounds; NQ] {
        &self.bounds
    }

    /// Adapted joint angles (rad).
    pub fn q(&self) -> &[f64; NQ] {
        &self.q
    }

    /// Adapted joint velocities (rad/s) of the last step.
    pub fn qd(&self) -> &[f64; NQ] {
        &self.qd
    }

    /// Whether a first finite target has been seen.
    pub fn started(&self) -> bool {
        self.started
    }

    /// The mapped robot targets `sign · q_human + offset` of a human leg
    /// angle set (`legs[side][dof]`, as in [`crate::human::HumanSample`]).
    pub fn map_human(&self, legs: &[[f64; 6]; 2]) -> [f64; NQ] {
        let mut out = [0.0; NQ];
        for (o, &(sign, offset, side, dof)) in out.iter_mut().zip(self.map.iter()) {
            let h = legs
                .get(side)
                .and_then(|l| l.get(dof))
                .copied()
                .unwrap_or(0.0);
            *o = if sign == 0.0 {
                offset
            } else {
                sign * h + offset
            };
        }
        out
    }

    /// One control period with the human leg angles `legs` (rad).
    pub fn step_human(&mut self, legs: &[[f64; 6]; 2]) -> AdaptReport {
        let t = self.map_human(legs);
        self.step(&t)
    }

    /// One control period with robot-joint targets `q_h` (rad).
    pub fn step(&mut self, q_h: &[f64; NQ]) -> AdaptReport {
        let mut report = AdaptReport::default();
        for (j, (&x, t)) in q_h.iter().zip(self.target.iter_mut()).enumerate() {
            if x.is_finite() {
                *t = x;
            } else {
                if j < 64 {
                    report.rejected |= 1 << j;
                }
                if report.first_rejected.is_none() {
                    report.first_rejected = Some((j, x));
                }
            }
        }
        if !self.started {
            if report.rejected != 0 {
                // No good value to hold yet: stay unstarted.
                return report;
            }
            for ((q, t), b) in self.q.iter_mut().zip(&self.target).zip(&self.bounds) {
                let m = (0.5 * self.params.q0).min(0.25 * (b.upper - b.lower));
                *q = t.clamp(b.lower + m, b.upper - m);
            }
            self.qd = [0.0; NQ];
            self.started = true;
            return report;
        }
        for j in 0..NQ {
            let (Some(q), Some(qd), Some(&t), Some(b)) = (
                self.q.get_mut(j),
                self.qd.get_mut(j),
                self.target.get(j),
                self.bounds.get(j),
            ) else {
                continue;
            };
            let p = &self.params;
            let field = |x: f64| {
                let raw = p.gain * (t - x) + repulsive_velocity(x, b, p);
                if raw.is_nan() { 0.0 } else { raw }
            };
            let raw = field(*q);
            let v = raw.clamp(-b.velocity, b.velocity);
            if v != raw && j < 64 {
                report.saturated |= 1 << j;
            }
            let mut next = (*q + self.dt * v).clamp(b.lower, b.upper);
            let near = |x: f64| x - b.lower < p.q0 || b.upper - x < p.q0;
            if near(*q) || near(next) {
                // The field is stiff near a limit: an explicit step would
                // jump across the equilibrium and chatter. Take the
                // repulsion implicitly (the tracking term stays explicit):
                // `x = q + Δt sat(K (q_h − q) + q̇_re(x))` has one root,
                // because the right side falls as x grows; bisect for it
                // (bounded, 24 halvings).
                let (mut lo, mut hi) = (
                    (*q - self.dt * b.velocity).max(b.lower),
                    (*q + self.dt * b.velocity).min(b.upper),
                );
                let track = p.gain * (t - *q);
                let g = |x: f64| {
                    let v = track + repulsive_velocity(x, b, p);
                    let v = if v.is_nan() { 0.0 } else { v };
                    x - *q - self.dt * v.clamp(-b.velocity, b.velocity)
                };
                if g(lo) >= 0.0 {
                    next = lo;
                } else if g(hi) <= 0.0 {
                    next = hi;
                } else {
                    for _ in 0..24 {
                        let mid = 0.5 * (lo + hi);
                        if g(mid) > 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    next = 0.5 * (lo + hi);
                }
            }
            *qd = ((next - *q) / self.dt).clamp(-b.velocity, b.velocity);
            *q = next;
        }
        report
    }
}
