//! State-dependent foot control (\[P\] IV-E): the activation buffer of the
//! dynamic foot x/z targets (\[P\] eq. 14) and the landing trajectory.
//!
//! # Activation buffer
//! Instead of inserting or removing the foot x/z equality
//! `J_feet,xz q̇ = ẋ_xz`, the QP carries
//! ```text
//! J_feet,xz q̇ = h ẋ_xz + (1 − h) J_feet,xz q̇_static                  [P] (14)
//! ```
//! where `q̇_static` solves the QP with the static constraints only and
//! `h` moves between 0 and 1 along half a cosine wave (a "sinus form"):
//! `h(t) = h₀ + (h₁ − h₀)(1 − cos(π t / T))/2`, whose slope is zero at both
//! ends so the commanded joint velocities have no jump. [`Activation`]
//! holds `h` and its switch.
//!
//! # Landing trajectory
//! At the start of the landing phase (the second half of single support)
//! the foot's x and z targets become a cubic Hermite segment from the
//! foot's current position and velocity to the footprint (velocity zero),
//! limited by the Fritsch–Carlson condition: a start tangent towards the
//! goal is at most three times the secant, so the foot never overshoots
//! the footprint nor dips below the ground ([`MonotoneCubic`]). A start
//! tangent pointing away from the goal (a foot still rising, or still
//! moving back) is kept, limited the same way: the segment turns once,
//! within the first third, and then runs monotonically to the goal
//! without passing it, so the target's velocity does not jump where the
//! landing begins. Zeroing it, as Fritsch–Carlson does, made the
//! conventional controller's swing knee drop 0.5 rad/s in one tick where
//! its closing step's foot, held back by an ankle at its limit, was still
//! rising at 0.1 m/s when the landing began (the plant's ZMP then went
//! 18 cm outside for a tick).
use core::f64::consts::PI;

/// The activation parameter `h` of \[P\] eq. 14 with its sine-shaped switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Activation {
    from: f64,
    to: f64,
    elapsed: f64,
    duration: f64,
}

impl Activation {
    /// Constant `h` (0 or 1 normally).
    pub const fn constant(h: f64) -> Self {
        Activation {
            from: h,
            to: h,
            elapsed: 0.0,
            duration: 0.0,
        }
    }

    /// The current `h`.
    pub fn value(&self) -> f64 {
        if self.elapsed >= self.duration || self.duration <= 0.0 {
            return self.to;
        }
        let s = (1.0 - libm::cos(PI * self.elapsed / self.duration)) / 2.0;
        self.from + (self.to - self.from) * s
    }

    /// The target `h` of the current (or last) switch.
    pub fn target(&self) -> f64 {
        self.to
    }

    /// Starts moving `h` from its current value to `to` within `duration`
    /// seconds (immediately when `duration ≤ 0`). A switch to the current
    /// target is ignored.
    pub fn switch_to(&mut self, to: f64, duration: f64) {
        if to == self.to {
            return;
        }
        *self = Activation {
            from: self.value(),
            to,
            elapsed: 0.0,
            duration: if duration.is_finite() {
                duration.max(0.0)
            } else {
                0.0
            },
        };
    }

    /// Advances time by `dt`.
    pub fn advance(&mut self, dt: f64) {
        if self.elapsed < self.duration {
            self.elapsed = (self.elapsed + dt).min(self.duration);
        }
    }

    /// Whether `h` is strictly between its end values (a switch in
    /// progress: the cascaded QP is needed).
    pub fn is_switching(&self) -> bool {
        self.duration > 0.0 && self.elapsed < self.duration
    }
}

/// A monotone cubic Hermite segment `p(t)`, `t ∈ [0, duration]`, from `p0`
/// with velocity `v0` to `p1` at rest (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonotoneCubic {
    p0: f64,
    p1: f64,
    /// Start tangent in position units (velocity × duration), limited.
    m0: f64,
    duration: f64,
}

impl MonotoneCubic {
    /// The segment from `(p0, v0)` to `(p1, 0)` over `duration` seconds.
    pub fn new(p0: f64, v0: f64, p1: f64, duration: f64) -> Self {
        let duration = if duration.is_finite() && duration > 1e-6 {
            duration
        } else {
            1e-6
        };
        let delta = p1 - p0;
        let mut m0 = v0 * duration;
        if !m0.is_finite() || delta == 0.0 {
            m0 = 0.0;
        } else {
            // Fritsch–Carlson: with the end tangent zero, α = m0/δ ≤ 3
            // keeps the cubic monotone on the segment. For α < 0 the
            // velocity (1 − s)(m0 + (6δ − 3 m0) s) / T vanishes once inside
            // at s = α / (3α − 6) < 1/3, and p approaches p1 from p0's
            // side; α ≥ −3 bounds the excursion to 0.28 |δ| (at s = 0.2).
            m0 = m0.clamp(-3.0 * delta.abs(), 3.0 * delta.abs());
        }
        MonotoneCubic {
            p0,
            p1,
            m0,
            duration,
        }
    }

    /// Position and velocity at time `t` (clamped to the segment).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let p = h00 * self.p0 + h10 * self.m0 + h01 * self.p1;
        let d00 = 6.0 * s2 - 6.0 * s;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d01 = -6.0 * s2 + 6.0 * s;
        let v = if t >= self.duration {
            0.0
        } else {
            (d00 * self.p0 + d10 * self.m0 + d01 * self.p1) / self.duration
        };
        (p, v)
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }
}

/// The smooth 0 → 1 blend `(1 − cos(π s))/2` of `s ∈ [0, 1]` and its
/// derivative with respect to `s`.
pub fn cosine_blend(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        (1.0 - libm::cos(PI * s)) / 2.0,
        PI * libm::sin(PI * s) / 2.0,
    )
}

/// A rest-to-rest 0 → 1 blend of `s ∈ [0, 1]` whose rate speeds up along
/// a cosine over the first share `ramp` (in `(0, 0.5]`), holds, and slows
/// down over the last `ramp`: its value and its derivative with respect
/// to `s`. Rate and acceleration are zero at both ends; the peak rate is
/// `1 / (1 − ramp)` (a quintic's is 1.875), the peak acceleration
/// `π / (2 ramp (1 − ramp))`.
pub fn ramped_blend(s: f64, ramp: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let r = ramp.clamp(f64::EPSILON, 0.5);
    // the speed-up ramp at x in [0, r]: the rate is the cosine blend of
    // x / r, the value its integral
    let up = |x: f64| {
        let (rate, d) = cosine_blend(x / r);
        (x / 2.0 - r / (PI * PI) * d, rate)
    };
    let (g, gd) = if s < r {
        up(s)
    } else if s > 1.0 - r {
        let (a, b) = up(1.0 - s);
        (1.0 - r - a, b)
    } else {
        (s - r / 2.0, 1.0)
    };
    (g / (1.0 - r), gd / (1.0 - r))
}

/// The bump `64 (s (1 − s))³` of `s ∈ [0, 1]`, 0 at both ends with zero
/// rate and acceleration, 1 at `s = 1/2`, and its derivative with
/// respect to `s`.
pub fn swing_bump(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let u = s * (1.0 - s);
    (64.0 * u * u * u, 192.0 * u * u * (1.0 - 2.0 * s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The derivatives of `f`'s value and rate at `s` (central differences).
    fn numeric(f: impl Fn(f64) -> (f64, f64), s: f64) -> (f64, f64) {
        let h = 1e-6;
        (
            (f(s + h).0 - f(s - h).0) / (2.0 * h),
            (f(s + h).1 - f(s - h).1) / (2.0 * h),
        )
    }

    #[test]
    fn ramped_blend_goes_from_rest_to_rest_with_its_documented_peaks() {
        for ramp in [0.05, 0.1, 0.25, 0.5] {
            let f = |s| ramped_blend(s, ramp);
            assert_eq!(f(0.0), (0.0, 0.0));
            let (end, end_rate) = f(1.0);
            assert!(
                (end - 1.0).abs() < 1e-12 && end_rate.abs() < 1e-12,
                "{ramp}: {end} {end_rate}"
            );
            let (mut rate_max, mut acc_max, mut prev) = (0.0f64, 0.0f64, 0.0);
            for k in 1..2000 {
                let s = k as f64 / 2000.0;
                let (v, rate) = f(s);
                assert!(v >= prev, "{ramp}: not monotone at {s}");
                prev = v;
                let (d, acc) = numeric(f, s);
                assert!((d - rate).abs() < 1e-5, "{ramp}: rate {rate} vs {d} at {s}");
                rate_max = rate_max.max(rate);
                acc_max = acc_max.max(acc.abs());
            }
            assert!(
                (rate_max - 1.0 / (1.0 - ramp)).abs() < 1e-6,
                "{ramp}: peak rate {rate_max}"
            );
            let acc = PI / (2.0 * ramp * (1.0 - ramp));
            assert!(
                (acc_max - acc).abs() < 1e-3 * acc,
                "{ramp}: peak acceleration {acc_max} vs {acc}"
            );
            // zero acceleration at both ends
            assert!(
                numeric(f, 1e-5).1.abs() < 1e-3 * acc
                    && numeric(f, 1.0 - 1e-5).1.abs() < 1e-3 * acc
            );
        }
    }

    #[test]
    fn a_landing_segment_starts_at_the_feet_velocity_and_never_passes_its_goal() {
        let (p0, p1, t) = (0.035, 0.0, 0.25);
        // towards the goal, at rest, and away from it (still rising)
        for v0 in [-0.3, -0.1, 0.0, 0.05, 0.106, 0.3] {
            let c = MonotoneCubic::new(p0, v0, p1, t);
            let (p, v) = c.eval(0.0);
            assert!(
                (p - p0).abs() < 1e-15 && (v - v0).abs() < 1e-12,
                "{v0}: {v}"
            );
            assert_eq!(c.eval(t), (p1, 0.0));
            let (mut turns, mut prev_v, mut top) = (0, v0, p0);
            for k in 1..=1000 {
                let s = k as f64 / 1000.0;
                let (p, v) = c.eval(s * t);
                assert!(p >= p1 - 1e-15, "{v0}: below the goal at {s}: {p}");
                if v * prev_v < 0.0 {
                    turns += 1;
                    assert!(s < 1.0 / 3.0 + 1e-3, "{v0}: turns at {s}");
                }
                if v != 0.0 {
                    prev_v = v;
                }
                top = top.max(p);
            }
            // a tangent towards the goal within 3δ: monotone; away: one turn
            assert_eq!(turns, usize::from(v0 > 0.0), "{v0}");
            assert!(top - p0 <= 0.28 * (p0 - p1) + 1e-12, "{v0}: up to {top}");
        }
        // faster than three times the secant either way: limited to it (at
        // 3δ away, the excursion is the largest)
        let c = MonotoneCubic::new(p0, 1.0, p1, t);
        let top = (0..=1000)
            .map(|k| c.eval(k as f64 * t / 1000.0).0)
            .fold(p0, f64::max);
        assert!((top - p0 - 0.28 * p0).abs() < 1e-6, "{top}");
        for v0 in [-1.0, 1.0] {
            let c = MonotoneCubic::new(p0, v0, p1, t);
            let (_, v) = c.eval(0.0);
            assert!((v.abs() - 3.0 * p0 / t).abs() < 1e-12, "{v0}: {v}");
            assert_eq!(v.signum(), v0.signum());
        }
        // no way to go: stay
        assert_eq!(MonotoneCubic::new(0.1, 0.5, 0.1, t).eval(0.1), (0.1, 0.0));
        assert_eq!(
            MonotoneCubic::new(0.1, f64::NAN, 0.0, t).eval(0.0),
            (0.1, 0.0)
        );
    }

    #[test]
    fn swing_bump_rises_to_one_and_back_from_rest() {
        assert_eq!(swing_bump(0.0), (0.0, 0.0));
        assert_eq!(swing_bump(1.0), (0.0, 0.0));
        assert!((swing_bump(0.5).0 - 1.0).abs() < 1e-12 && swing_bump(0.5).1.abs() < 1e-12);
        for k in 1..1000 {
            let s = k as f64 / 1000.0;
            let (v, rate) = swing_bump(s);
            assert!((0.0..=1.0).contains(&v));
            let (d, _) = numeric(swing_bump, s);
            assert!((d - rate).abs() < 1e-5, "rate {rate} vs {d} at {s}");
        }
        assert!(
            numeric(swing_bump, 1e-5).1.abs() < 1e-2
                && numeric(swing_bump, 1.0 - 1e-5).1.abs() < 1e-2
        );
    }
}
