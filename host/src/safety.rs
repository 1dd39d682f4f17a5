//! The command shaper: the last stage before every joint interface. It
//! guarantees the position, velocity and acceleration limits of every joint
//! whatever the controller outputs (NaN included).
//!
//! # The problem
//!
//! Per joint, with the shaper's own state `(q, v)` (the last command and
//! its velocity), the period `Δt`, the limits `q_min ≤ q ≤ q_max`,
//! `|v| ≤ v_max`, `|a| ≤ a_max`, and a target `q*` (the previous one
//! `q*₋`, or `q` after a start or a brake): choose the next velocity `v⁺`
//! (the command is `q⁺ = q + v⁺ Δt`) as the desired velocity
//!
//! ```text
//!   v_des = (q* − q*₋)/Δt + sign(e) min(|e|/Δt, √(a_max |e|)),    e = q*₋ − q
//! ```
//!
//! (the target's own velocity, plus the lag closed as fast as the joint can
//! still stop at `a_max / 2`: a deadbeat `(q* − q)/Δt` once it lags behind a
//! moving target chatters at `±a_max` around it, which on the kinematic
//! plant put the ZMP more than 2 cm outside the feet on 95 % of the walking
//! ticks of a live run), clamped to
//!
//! ```text
//!   max(−v_max, v − a_max Δt, −V(q − q_min))  ≤  v⁺  ≤  min(v_max, v + a_max Δt, V(q_max − q))
//! ```
//!
//! where `V(D)` is the largest velocity from which the joint can still stop
//! within the distance `D` decelerating at `a_max` *in whole periods*: with
//! `n = ⌊v/(a_max Δt)⌋` the stopping distance of the sequence `v, v − a_max Δt,
//! …` is `d(v) = Δt [(n + 1) v − a_max Δt n(n + 1)/2]`, piecewise linear and
//! increasing, and `V = d⁻¹`: with `X = D/(a_max Δt²)`,
//! `k = ⌊(√(8X + 1) − 1)/2⌋`, `V(D) = (D/Δt + a_max Δt k(k+1)/2)/(k + 1)`.
//! Since `d(v − a_max Δt) = d(v) − v Δt`, a velocity allowed now leaves the
//! next period a non-empty interval: the bounds stay consistent tick after
//! tick (recursive feasibility), so the clamp never has to break one limit
//! to keep another. A non-finite target brakes that joint (`q* = q`, at most
//! `a_max`) and is reported.
//!
//! Within the limits the shaper is transparent: a reachable target is the
//! command (`q = q*₋` gives `v_des = (q* − q)/Δt`). It does not plan
//! towards a target (a step in the target is followed at about the
//! acceleration limit); smooth paths (the
//! move to the start pose, the stop) are planned by the
//! [`lifecycle`](crate::lifecycle) and pass through unchanged.
//!
//! # Acceleration limits
//!
//! URDFs carry no acceleration limits. The host sets one per joint:
//! [`DEFAULT_ACCELERATION`] (rad/s²) for every joint unless the command line
//! gives another (`walkmimic run --max-acceleration`).
use walkmimic_core::robot::{MODEL, NQ};

/// Default joint acceleration limit (rad/s²) for every joint: the
/// controller's own
/// ([`DEFAULT_JOINT_ACCELERATION`](walkmimic_core::control::imitation::DEFAULT_JOINT_ACCELERATION),
/// which the imitation QP bounds its command to).
pub const DEFAULT_ACCELERATION: f64 =
    walkmimic_core::control::imitation::DEFAULT_JOINT_ACCELERATION;

/// One joint's limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Velocity limit (rad/s, > 0).
    pub velocity: f64,
    /// Acceleration limit (rad/s², > 0).
    pub acceleration: f64,
}

/// Why limits or a shaper could not be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum SafetyError {
    /// A limit is not usable (non-finite, not positive, or lower ≥ upper).
    BadLimit {
        /// Joint index.
        joint: usize,
        /// Which limit.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The period is not positive and finite.
    BadPeriod(f64),
    /// A starting position is not finite.
    NotFinite {
        /// Joint index.
        joint: usize,
    },
}

impl std::fmt::Display for SafetyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SafetyError::BadLimit { joint, what, value } => {
                write!(f, "joint {joint}: {what} limit {value} is not usable")
            }
            SafetyError::BadPeriod(dt) => write!(f, "control period {dt} s is not positive"),
            SafetyError::NotFinite { joint } => {
                write!(f, "joint {joint}: starting position is not finite")
            }
        }
    }
}

impl std::error::Error for SafetyError {}

/// The limits of all joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyLimits {
    /// Per joint, controller order.
    pub joints: [JointLimit; NQ],
}

impl SafetyLimits {
    /// The robot model's position and velocity limits with `acceleration`
    /// (rad/s²) for every joint.
    pub fn from_model(acceleration: f64) -> Result<Self, SafetyError> {
        let mut joints = [JointLimit {
            lower: 0.0,
            upper: 0.0,
            velocity: 0.0,
            acceleration: 0.0,
        }; NQ];
        for (l, j) in joints.iter_mut().zip(MODEL.joints.iter()) {
            *l = JointLimit {
                lower: j.limits.lower,
                upper: j.limits.upper,
                velocity: j.limits.velocity,
                acceleration,
            };
        }
        let s = SafetyLimits { joints };
        s.validate()?;
        Ok(s)
    }

    /// Checks every limit.
    pub fn validate(&self) -> Result<(), SafetyError> {
        for (joint, l) in self.joints.iter().enumerate() {
            let bad = |what, value| Err(SafetyError::BadLimit { joint, what, value });
            if !l.lower.is_finite() {
                return bad("lower position", l.lower);
            }
            if !(l.upper.is_finite() && l.upper > l.lower) {
                return bad("upper position", l.upper);
            }
            if !(l.velocity.is_finite() && l.velocity > 0.0) {
                return bad("velocity", l.velocity);
            }
            if !(l.acceleration.is_finite() && l.acceleration > 0.0) {
                return bad("acceleration", l.acceleration);
            }
        }
        Ok(())
    }
}

/// The largest velocity from which a joint stops within `distance`
/// decelerating at `a` in whole periods `dt` (see the [module docs](self)).
pub fn stopping_velocity(distance: f64, a: f64, dt: f64) -> f64 {
    let d = distance.max(0.0);
    let x = d / (a * dt * dt);
    let k = (((8.0 * x + 1.0).sqrt() - 1.0) / 2.0).floor().max(0.0);
    // guard the floor against rounding: k(k+1)/2 ≤ x
    let k = if k * (k + 1.0) / 2.0 > x {
        (k - 1.0).max(0.0)
    } else {
        k
    };
    (d / dt + a * dt * k * (k + 1.0) / 2.0) / (k + 1.0)
}

/// The distance a joint at velocity `v ≥ 0` needs to stop, decelerating at
/// `a` in whole periods `dt` (the inverse of [`stopping_velocity`]).
pub fn stopping_distance(v: f64, a: f64, dt: f64) -> f64 {
    let v = v.max(0.0);
    let n = (v / (a * dt)).floor();
    dt * ((n + 1.0) * v - a * dt * n * (n + 1.0) / 2.0)
}

/// Bit masks (bit `j` = joint `j`) of what the shaper changed this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Shaped {
    /// The target was not finite (the joint brakes).
    pub not_finite: u32,
    /// Slowed to the velocity limit.
    pub velocity: u32,
    /// Held to the acceleration limit.
    pub acceleration: u32,
    /// Braked to stay within the position limits.
    pub position: u32,
}

impl Shaped {
    /// Whether anything was changed.
    pub fn any(&self) -> bool {
        self.not_finite | self.velocity | self.acceleration | self.position != 0
    }
}

/// The command shaper (see the [module docs](self)).
#[derive(Clone, Copy, Debug)]
pub struct CommandShaper {
    limits: SafetyLimits,
    dt: f64,
    q: [f64; NQ],
    v: [f64; NQ],
    /// The previous target (None after a start or a brake).
    target_prev: Option<[f64; NQ]>,
}

impl CommandShaper {
    /// A shaper at rest at `q` (the robot's measured position, which may lie
    /// outside the limits: the command then never moves further out, and a
    /// target within the limits brings it back in, within the velocity and
    /// acceleration limits).
    pub fn new(limits: SafetyLimits, dt: f64, q: &[f64; NQ]) -> Result<Self, SafetyError> {
        limits.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SafetyError::BadPeriod(dt));
        }
        if let Some(joint) = q.iter().position(|v| !v.is_finite()) {
            return Err(SafetyError::NotFinite { joint });
        }
        Ok(CommandShaper {
            limits,
            dt,
            q: *q,
            v: [0.0; NQ],
            target_prev: None,
        })
    }

    /// The last command.
    pub fn q(&self) -> &[f64; NQ] {
        &self.q
    }

    /// Its velocity.
    pub fn v(&self) -> &[f64; NQ] {
        &self.v
    }

    /// The limits.
    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// The period.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Whether every joint is at rest.
    pub fn at_rest(&self) -> bool {
        self.v.iter().all(|&v| v == 0.0)
    }

    /// The next command towards `target`; what was changed is reported.
    pub fn step(&mut self, target: &[f64; NQ]) -> ([f64; NQ], Shaped) {
        let mut v_des = [0.0; NQ];
        let mut bad = 0u32;
        let dt = self.dt;
        for j in 0..NQ {
            if target[j].is_finite() {
                // the target's own velocity, plus a correction of the lag
                // behind the previous target that the joint closes
                // decelerating at half its limit (so the acceleration clamp
                // never cuts the approach short; deadbeat for lags under
                // a Δt²): a shaper that fell behind does not chatter at
                // ±a_max around a moving target
                let prev = self.target_prev.map_or(self.q[j], |t| t[j]);
                let lag = prev - self.q[j];
                let a = self.limits.joints[j].acceleration;
                let catch_up = (lag.abs() / dt).min((a * lag.abs()).sqrt());
                v_des[j] = (target[j] - prev) / dt + catch_up.copysign(lag);
            } else {
                bad |= 1 << j;
            }
            if !v_des[j].is_finite() {
                v_des[j] = 0.0;
                bad |= 1 << j;
            }
        }
        let (q, mut s) = self.advance(&v_des, Some(target));
        s.not_finite = bad;
        let mut prev = *target;
        for j in 0..NQ {
            if bad & (1 << j) != 0 {
                prev[j] = q[j];
            }
        }
        self.target_prev = Some(prev);
        (q, s)
    }

    /// Decelerates every joint at its acceleration limit (the stop).
    pub fn brake(&mut self) -> [f64; NQ] {
        self.target_prev = None;
        self.advance(&[0.0; NQ], None).0
    }

    fn advance(&mut self, v_des: &[f64; NQ], target: Option<&[f64; NQ]>) -> ([f64; NQ], Shaped) {
        let dt = self.dt;
        let mut s = Shaped::default();
        for j in 0..NQ {
            let l = &self.limits.joints[j];
            let (q, v) = (self.q[j], self.v[j]);
            let dv = l.acceleration * dt;
            let up = stopping_velocity(l.upper - q, l.acceleration, dt);
            let down = stopping_velocity(q - l.lower, l.acceleration, dt);
            let want = v_des[j];
            let mut hi = l.velocity;
            let mut lo = -l.velocity;
            let mut vn = want;
            // (a command a rounding error above the limit is not reported)
            let tol = 1e-9 * l.velocity;
            if vn > hi {
                if vn > hi + tol {
                    s.velocity |= 1 << j;
                }
                vn = hi;
            } else if vn < lo {
                if vn < lo - tol {
                    s.velocity |= 1 << j;
                }
                vn = lo;
            }
            hi = v + dv;
            lo = v - dv;
            if vn > hi {
                vn = hi;
                s.acceleration |= 1 << j;
            } else if vn < lo {
                vn = lo;
                s.acceleration |= 1 << j;
            }
            // position last: it wins over rounding in the others
            if vn > up {
                vn = up;
                s.position |= 1 << j;
            } else if vn < -down {
                vn = -down;
                s.position |= 1 << j;
            }
            let mut qn = q + vn * dt;
            // exact target when this step reached it (no rounding drift)
            if let Some(t) = target
                && s.velocity & (1 << j) == 0
                && s.acceleration & (1 << j) == 0
                && s.position & (1 << j) == 0
                && t[j].is_finite()
                && (qn - t[j]).abs() <= 1e-12 * (1.0 + t[j].abs())
            {
                qn = t[j];
            }
            let qn = qn.clamp(l.lower.min(q), l.upper.max(q));
            self.v[j] = (qn - q) / dt;
            self.q[j] = qn;
        }
        (self.q, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> SafetyLimits {
        SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap()
    }

    #[test]
    fn stopping_velocity_inverts_the_stopping_distance() {
        let (a, dt) = (100.0, 1e-3);
        for i in 0..2000 {
            let v = i as f64 * 0.0017;
            let d = stopping_distance(v, a, dt);
            let back = stopping_velocity(d, a, dt);
            assert!((back - v).abs() < 1e-9, "v {v} d {d} back {back}");
        }
        assert_eq!(stopping_velocity(0.0, a, dt), 0.0);
        assert_eq!(stopping_velocity(-1.0, a, dt), 0.0);
        // one period: v dt
        assert!((stopping_velocity(5e-5, a, dt) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_shaper_that_fell_behind_catches_up_without_chattering() {
        // A target moving at constant speed, 0.2 rad ahead of the shaper:
        // the lag is closed, the acceleration never flips sign more than
        // once, and the target is then followed exactly.
        let mut q0 = [0.0; NQ];
        for (q, l) in q0.iter_mut().zip(limits().joints.iter()) {
            *q = 0.5 * (l.lower + l.upper);
        }
        let mut s = CommandShaper::new(limits(), 1e-3, &q0).unwrap();
        let speed = 0.5;
        let (mut flips, mut last_a, mut v_prev) = (0, 0.0_f64, 0.0);
        let mut caught = None;
        for k in 0..2000 {
            let t = q0.map(|q| q + 0.2 + speed * k as f64 * 1e-3);
            let (q, _) = s.step(&t);
            let a = (s.v()[0] - v_prev) / 1e-3;
            v_prev = s.v()[0];
            if a.abs() > 1.0 && last_a.abs() > 1.0 && a.signum() != last_a.signum() {
                flips += 1;
            }
            if a.abs() > 1.0 {
                last_a = a;
            }
            if caught.is_none() && q == t {
                caught = Some(k);
            }
        }
        let k = caught.expect("the shaper catches up");
        assert!(flips <= 1, "{flips} sign flips of the acceleration");
        assert!(k < 500, "caught up after {k} ticks");
    }

    #[test]
    fn reachable_targets_pass_unchanged() {
        let q0 = [0.1; NQ].map(|x: f64| x.min(0.3));
        let mut q0 = q0;
        for (q, l) in q0.iter_mut().zip(limits().joints.iter()) {
            *q = q.clamp(l.lower + 0.2, l.upper - 0.2);
        }
        let mut s = CommandShaper::new(limits(), 1e-3, &q0).unwrap();
        let mut t = q0;
        t[0] += 1e-5;
        let (q, r) = s.step(&t);
        assert_eq!(q, t);
        assert!(!r.any());
    }

    #[test]
    fn nan_brakes_and_is_reported() {
        let mut q0 = [0.0; NQ];
        for (q, l) in q0.iter_mut().zip(limits().joints.iter()) {
            *q = 0.5 * (l.lower + l.upper);
        }
        let mut s = CommandShaper::new(limits(), 1e-3, &q0).unwrap();
        let mut t = q0;
        t[3] = f64::NAN;
        let (q, r) = s.step(&t);
        assert_eq!(r.not_finite, 1 << 3);
        assert_eq!(q, q0);
        assert!(CommandShaper::new(limits(), 0.0, &q0).is_err());
        let mut bad = q0;
        bad[2] = f64::INFINITY;
        assert_eq!(
            CommandShaper::new(limits(), 1e-3, &bad).unwrap_err(),
            SafetyError::NotFinite { joint: 2 }
        );
    }

    #[test]
    fn a_target_beyond_the_limit_stops_at_the_limit() {
        let l = limits();
        let mut q0 = [0.0; NQ];
        for (q, l) in q0.iter_mut().zip(l.joints.iter()) {
            *q = 0.5 * (l.lower + l.upper);
        }
        let mut s = CommandShaper::new(l, 1e-3, &q0).unwrap();
        let t = [1e6; NQ];
        let mut prev_v = [0.0; NQ];
        for _ in 0..5000 {
            let (q, _) = s.step(&t);
            for j in 0..NQ {
                let lj = &l.joints[j];
                assert!(q[j] <= lj.upper && q[j] >= lj.lower);
                assert!(s.v()[j].abs() <= lj.velocity * (1.0 + 1e-12));
                assert!((s.v()[j] - prev_v[j]).abs() <= lj.acceleration * 1e-3 * (1.0 + 1e-9));
            }
            prev_v = *s.v();
        }
        for j in 0..NQ {
            assert!((s.q()[j] - l.joints[j].upper).abs() < 1e-9, "joint {j}");
            assert_eq!(s.v()[j], 0.0);
        }
    }
}
