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
//! made monotone by the Fritsch–Carlson condition: the start tangent is
//! set to zero when it points away from the goal and limited to three
//! times the secant slope, so the foot never overshoots the footprint nor
//! dips below the ground ([`MonotoneCubic`]).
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
        if !m0.is_finite() || delta == 0.0 || m0 * delta <= 0.0 {
            m0 = 0.0;
        } else if m0 / delta > 3.0 {
            // Fritsch–Carlson: with the end tangent zero, α ≤ 3 keeps the
            // cubic monotone on the segment.
            m0 = 3.0 * delta;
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
