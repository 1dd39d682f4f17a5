//! COM–ZMP feedback balance control (\[P\] eq. 15, after Choi et al. 2007).
//!
//! # Problem
//! The QP of \[P\] eq. 4 makes the COM move with a commanded horizontal
//! velocity `u` (an equality `J_com,xy q̇ = u`). The pattern gives the
//! desired COM `c_d`, its velocity `ċ_d` and the desired ZMP `p_d`; the
//! robot's sensors give the real ZMP `p_r` (foot force/torque sensors) and
//! COM `c_r` (joint encoders). Per horizontal axis,
//! ```text
//! u = ċ_d − K_p e_p + K_c e_c,     e_p = p_d − p_r,   e_c = c_d − c_r      [P] (15)
//! ```
//!
//! # Stability condition (derived here from the LIPM)
//! With the linear inverted pendulum of height `c_z`, `ω² = g / c_z`,
//! `p = c − c̈ / ω²` (\[P\] eq. 2) holds for the reference and for the robot,
//! so `e_p = e_c − ë_c / ω²`. If the robot's COM velocity follows `u`,
//! `ė_c = ċ_d − u = K_p e_p − K_c e_c`, and substituting `e_p`:
//! ```text
//! (K_p / ω²) ë_c + ė_c + (K_c − K_p) e_c = 0.
//! ```
//! A second-order polynomial is Hurwitz iff all its coefficients have one
//! sign, so the error dynamics are exponentially stable iff
//! ```text
//! K_p > 0   and   K_c > K_p          (per axis)
//! ```
//! (`K_p = 0` degenerates to pure COM feedback, stable for `K_c > 0` but
//! blind to the ZMP). Choi et al. state their condition for the same law
//! as `K_c > ω` and `0 < K_p < ω`, which implies the one above; the
//! defaults satisfy both with margin. [`BalanceGains::validate`] checks
//! the derived condition and, because the real loop has sensor lag and the
//! ZMP can only move inside the sole, the stricter `0 < K_p < ω < K_c`.
//!
//! # The ZMP error filter
//! The ZMP responds to the COM *acceleration* at once (`p = c − c̈/ω²`),
//! and a real measurement arrives one control period `Δt` late. With the
//! raw error the discrete loop is `Δu_k ≈ −(K_p/ω²)(Δu_{k−1} − Δu_{k−2})/Δt`,
//! unstable as soon as `K_p/(ω² Δt) > 1` (about `K_p > 0.01` at 1 kHz).
//! So the ZMP error passes a first-order low-pass filter
//! `T_f ė_p,f = e_p − e_p,f` before `K_p` acts. In continuous time the loop
//! with the filter is
//! ```text
//! (T_f + K_p/ω²) ë_c + (1 + K_c T_f) ė_c + (K_c − K_p) e_c = 0,
//! ```
//! stable under the same condition `K_c > K_p > 0` for every `T_f ≥ 0`.
//! The one-tick delay asks in addition, as a guide, for `T_f > K_p / ω²`
//! (the filter slower than the ZMP's response to a velocity change) where
//! the commanded COM velocity moves the ZMP unbounded: the conventional
//! controller, whose COM velocity is an equality, went from 96-98 % of its
//! steady ticks balanced to 0.2-4 % on the kinematic plant with
//! `K_p = 1`, `T_f = 0.05 s` (`K_p / ω² = 0.094 s`). The imitation QP
//! bounds the ZMP of its own command to the support polygon and every
//! joint's acceleration, so the guide does not make it fall, and
//! [`BalanceGains::validate`] checks only the LIPM condition.
//!
//! Above the filter's corner the loop gain of the delayed loop is flat,
//! about `K_p / (ω² T_f)` (the filter's `1/ω` against the ZMP's `ω`), and
//! the loop rings where the phase turns over, at the Nyquist frequency: a
//! ZMP that alternates every tick. With the imitation gains
//! (`K_p / (ω² T_f) = 1.22`) the kinematic plant's ZMP jumped back and
//! forth by more than 5 cm on 75 % of the built-in walk's walking ticks
//! (each axis counted), the joint velocities with it. So the ZMP error
//! first becomes the mean of the last two readings, a zero at exactly that
//! frequency for half a tick of delay: on the built-in walk the ripple
//! (tick-to-tick reversals of more than 1 cm) went from 25 193 to 594, its
//! balanced share from 99.86 % to 99.97 %, on the six recordings 99.45-
//! 99.91 % from 99.45-99.89 %; on MuJoCo (14 walks × 13 `K_c` scales) no
//! walk fell, as before, with 1 % fewer ticks of the sensor ZMP outside the
//! polygon. A second filter stage instead (two stages of `T_f / 2`) took
//! the ripple out as well (60) but its lag at the loop's own frequencies
//! made 19 of those 182 MuJoCo walks fall.
//!
//! # External forces
//! The law reads every ZMP error as COM dynamics. A steady lateral force
//! `F` on the body at height `h` moves the real ZMP by `s = F h / (M g)`
//! with the COM at rest: `p_r = c_r + s`. In the steady state (`u = 0`,
//! standing, `p_d = c_d`) `K_p e_p = K_c e_c` with `e_p = e_c − s`, so
//! `e_c = −K_p s / (K_c − K_p)`: the COM settles `K_p / (K_c − K_p)` of
//! the shift further *with* the force (a quarter with the imitation
//! gains), where leaning into it would bring the ZMP back. Eq. 15 alone
//! is therefore not what keeps a pushed robot up.
//!
//! So the controller also *leans*. [`Balance::observe`] estimates the
//! shift as the measured ZMP's offset from the measured COM beyond the
//! one the pattern asks for, low-passed with `T_s`:
//! `T_s ŝ̇ = (p_r − c_r) − (p_d − c_d) − ŝ`, and the COM reference moves
//! by the lean `δ = −ŝ` (clamped to the lean limit). At rest under the
//! force the loop settles at `c_r = c_d − s`, `p_r = p_d`: both errors
//! vanish. The estimate runs only while the robot stands (both feet in
//! contact and the reference COM at rest, the controller's
//! `STANDING_COM_SPEED`); walking, the offset also carries the swing
//! leg's momentum the pattern does not model, and the estimate decays
//! with `T_s` (on the kinematic plant a lean while walking turned steady
//! margins of 1-13 mm into single-tick excursions of metres on the two
//! turns and the C3D walk). While the measured ZMP lies on the support
//! polygon's edge (`hip::HipParams::edge_margin`) the estimate holds: the
//! robot then pivots on that edge, and the offset measures the edge, not
//! a force (after a shove the lean leaned on it, and TORO tipped over the
//! other foot on the way back; `hip`'s module docs). With the COM
//! following `u` the loop with `ŝ`
//! and the ZMP filter is of third order:
//! `c₃ λ³ + c₂ λ² + c₁ λ + K` with `c₃ = (T_f + a) T_s − b T_f`,
//! `c₂ = T_f + a + (1 + K_c T_f) T_s − b`, `c₁ = 1 + K_c T_f + K T_s`,
//! `a = K_p / ω²`, `b = K_c / ω²` and `K = K_c − K_p`; stable (Routh)
//! when every coefficient is positive and `c₂ c₁ > c₃ K`
//! ([`BalanceGains::lean_stable`]): `T_s > 0.28 s` for the gains at
//! 1.0 m (the imitation's height), `0.26 s` at 0.92 m (the conventional
//! baseline's) ([`BalanceGains::lean_time_minimum`]).
//! The default `T_s = 2 s`, lean limit 8 cm. On MuJoCo, standing, with
//! the foot stabiliser stiffened while the robot stands (a push on the
//! pelvis rising over 2 s, held 4 s, falling over 2 s; `mujoco_push`)
//! TORO takes 110 N (imitation) and 120 N (conventional) with the
//! feedback and 85 N without it (108 / 119 N and 86 / 88 N, to 2 N,
//! since the estimate holds on the edge; 108 / 116 N since the
//! conventional controller balances with the imitation's gains, see
//! "Defaults"). `T_s = 1 s` took about as much
//! (108.8 / 120 N for a 1-2-1 s push) but after a 15 N s shove the
//! conventional controller rocked from foot to foot and fell 4.5 s later;
//! with the lean but the stabiliser as soft as walking TORO fell at 30 /
//! 37.5 N, the feet yielding to the steady torque.
//!
//! # Defaults
//! * Conventional ([`BalanceGains::CONVENTIONAL`], also `Default`): the
//!   imitation's gains, `K_p = 1.2`, `K_c = 6`, `T_f = 0.1 s`; at
//!   `c_z = 0.92 m` (`ω = 3.27/s`) the poles are `−3.76 ± 2.9 i`. Its own
//!   `K_p = 0.3`, `T_f = 0.05 s` (poles `−8.3 ± 1.9 i`) kept the kinematic
//!   plant's walks 93.1-98.1 % of their steady ticks balanced (now
//!   96.7-98.4 %), but on MuJoCo the stance sole rocked from edge to edge:
//!   the sensor ZMP left the support polygon on 3 655 steady ticks of the
//!   seven walks (the true centre of pressure 917). `K_p` 0.6: 3 134 and a
//!   fall; 0.9: 1 838; 1.2: 322 (146); 1.5: 247; 1.2 with `T_f = 0.12 s`:
//!   334. (The two-reading mean of the ZMP error keeps the delayed loop
//!   quiet although `T_f < K_p / ω²` = 0.11 s here.)
//! * Imitation ([`BalanceGains::IMITATION`]): `K_p = 1.2`, `K_c = 6`,
//!   `T_f = 0.1 s`; at `c_z = 1.0 m` (`ω = 3.13/s`) the poles are
//!   `−3.6 ± 2.9 i`. On the kinematic plant the balanced share is the
//!   same as with the conventional gains (within 1.3 points, both ways);
//!   on MuJoCo, where the stance foot rolls on its edge and the encoders
//!   do not see it, the ZMP feedback is what brings the COM back: with
//!   `K_p = 0.3` three of the seven walks fell (5.7, 5.8 and 4.6 s),
//!   with 0.6 three, with 1.0 one, with 1.2 none (1.35 or `T_f` 0.09 /
//!   0.12 s: one, dataset-2 walk 1 at 9.3 s; `T_f = 0.15 s`: two).
//!   Since the COM advance and the physical robot's own stabiliser
//!   settings none of the combinations tried fell (`K_p` 0.9-1.8, `T_f`
//!   0.07-0.16 s), and a physical robot's imitation takes `K_p = 1.5`,
//!   `T_f = 0.16 s` (`controller::PHYSICAL_IMITATION_K_P`).
use crate::model::SoleRect;
use nalgebra::Matrix3;

/// Gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

/// The gains of \[P\] eq. 15 (the same on both horizontal axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceGains {
    /// ZMP error gain `K_p` (1/s).
    pub k_p: f64,
    /// COM error gain `K_c` (1/s).
    pub k_c: f64,
    /// Each error is clamped to `±error_limit` (m) before the gains act, so
    /// a sensor spike or a large transient cannot command a violent COM
    /// velocity (default 0.05 m: half a sole width). The stability analysis
    /// holds inside the limit.
    pub error_limit: f64,
    /// Time constant `T_f` of the ZMP error filter (s, default 0.05).
    pub zmp_filter: f64,
    /// Time constant `T_s` of the lean's force estimate (s, default 2; 0:
    /// no lean). See "External forces" in the module docs.
    pub lean_time: f64,
    /// Largest lean `|δ|` per axis (m, default 0.08).
    pub lean_limit: f64,
}

impl Default for BalanceGains {
    fn default() -> Self {
        Self::CONVENTIONAL
    }
}

impl BalanceGains {
    /// The conventional controller's gains: the imitation's (see the
    /// module docs, "Defaults").
    pub const CONVENTIONAL: Self = Self::IMITATION;
    /// The imitation controller's gains (see the module docs).
    pub const IMITATION: Self = BalanceGains {
        k_p: 1.2,
        k_c: 6.0,
        error_limit: 0.05,
        zmp_filter: 0.1,
        lean_time: 2.0,
        lean_limit: 0.08,
    };
}

/// Gains that violate the stability condition, with the values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BalanceError {
    /// `K_p` must be positive and below `ω`.
    ZmpGain {
        /// The gain.
        k_p: f64,
        /// `ω = sqrt(g / c_z)`.
        omega: f64,
    },
    /// `K_c` must exceed `ω` (and `K_p`).
    ComGain {
        /// The gain.
        k_c: f64,
        /// `ω = sqrt(g / c_z)`.
        omega: f64,
    },
    /// The COM height must be positive and finite.
    ComHeight(f64),
    /// The error limit must be positive and finite.
    ErrorLimit(f64),
    /// The lean's time constant must exceed the stability bound (see the
    /// module docs), and its limit be finite and not negative.
    Lean {
        /// `T_s`.
        t_s: f64,
        /// The smallest stable `T_s`.
        minimum: f64,
        /// The limit.
        limit: f64,
    },
    /// The ZMP filter must be slower than `K_p / ω²`.
    ZmpFilter {
        /// `T_f`.
        t_f: f64,
        /// `K_p / ω²`.
        minimum: f64,
    },
}

impl core::fmt::Display for BalanceError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            BalanceError::ZmpGain { k_p, omega } => {
                write!(
                    f,
                    "balance gain K_p = {k_p} must lie in (0, ω = {omega:.3})"
                )
            }
            BalanceError::ComGain { k_c, omega } => {
                write!(
                    f,
                    "balance gain K_c = {k_c} must exceed ω = {omega:.3} and K_p"
                )
            }
            BalanceError::ComHeight(z) => write!(f, "COM height {z} must be positive"),
            BalanceError::ErrorLimit(l) => write!(f, "balance error limit {l} must be positive"),
            BalanceError::Lean {
                t_s,
                minimum,
                limit,
            } => write!(
                f,
                "lean time constant {t_s} s must be 0 or exceed {minimum:.3} s, and its limit {limit} m finite and not negative"
            ),
            BalanceError::ZmpFilter { t_f, minimum } => write!(
                f,
                "ZMP filter time constant {t_f} s must exceed K_p/ω² = {minimum:.4} s"
            ),
        }
    }
}

impl BalanceGains {
    /// Checks the stability condition for a pendulum of height `com_height`.
    pub fn validate(&self, com_height: f64) -> Result<(), BalanceError> {
        if !(com_height.is_finite() && com_height > 0.0) {
            return Err(BalanceError::ComHeight(com_height));
        }
        let omega = libm::sqrt(GRAVITY / com_height);
        if !(self.k_p > 0.0 && self.k_p < omega) {
            return Err(BalanceError::ZmpGain {
                k_p: self.k_p,
                omega,
            });
        }
        if !(self.k_c > omega && self.k_c > self.k_p && self.k_c.is_finite()) {
            return Err(BalanceError::ComGain {
                k_c: self.k_c,
                omega,
            });
        }
        let t_s = self.lean_time;
        if !(t_s == 0.0 || t_s.is_finite() && self.lean_stable(t_s, com_height))
            || !(self.lean_limit >= 0.0 && self.lean_limit.is_finite())
        {
            return Err(BalanceError::Lean {
                t_s,
                minimum: self.lean_time_minimum(com_height),
                limit: self.lean_limit,
            });
        }
        Ok(())
    }

    /// Whether the loop with the lean (see the module docs) is stable for
    /// `T_s = t_s` at `com_height`: Routh's conditions on its cubic.
    pub fn lean_stable(&self, t_s: f64, com_height: f64) -> bool {
        let w2 = GRAVITY / com_height;
        let (a, b, k, t_f) = (
            self.k_p / w2,
            self.k_c / w2,
            self.k_c - self.k_p,
            self.zmp_filter,
        );
        let c3 = (t_f + a) * t_s - b * t_f;
        let c2 = (t_f + a) + (1.0 + self.k_c * t_f) * t_s - b;
        let c1 = 1.0 + self.k_c * t_f + k * t_s;
        c3 > 0.0 && c2 > 0.0 && c1 > 0.0 && k > 0.0 && c2 * c1 > c3 * k
    }

    /// The smallest stable lean time constant `T_s` at `com_height`
    /// ([`BalanceGains::lean_stable`] holds above it; bisection to 1 ms
    /// over 0-10 s, 10 s when none is stable there).
    pub fn lean_time_minimum(&self, com_height: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 10.0);
        if !self.lean_stable(hi, com_height) {
            return hi;
        }
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if self.lean_stable(mid, com_height) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// The closed-loop error poles `(re, im)` of the LIPM loop with the ZMP
    /// filter (see the module docs), for documentation and tests.
    pub fn poles(&self, com_height: f64) -> [(f64, f64); 2] {
        let w2 = GRAVITY / com_height;
        let a = self.zmp_filter + self.k_p / w2;
        let b = (1.0 + self.k_c * self.zmp_filter) / a;
        let c = (self.k_c - self.k_p) / a;
        let disc = b * b - 4.0 * c;
        if disc >= 0.0 {
            let r = libm::sqrt(disc);
            [((-b + r) / 2.0, 0.0), ((-b - r) / 2.0, 0.0)]
        } else {
            let i = libm::sqrt(-disc) / 2.0;
            [(-b / 2.0, i), (-b / 2.0, -i)]
        }
    }
}

/// The balance controller's state: the filtered ZMP error and the last
/// ZMP error reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Balance {
    /// Gains.
    pub gains: BalanceGains,
    e_p: [f64; 2],
    /// The last clamped ZMP error (NaN: none yet).
    raw_prev: [f64; 2],
    /// The estimated ZMP shift of an external force, `ŝ`.
    shift: [f64; 2],
}

impl Balance {
    /// A balance controller with zero filtered error.
    pub const fn new(gains: BalanceGains) -> Self {
        Balance {
            gains,
            e_p: [0.0; 2],
            raw_prev: [f64::NAN; 2],
            shift: [0.0; 2],
        }
    }

    /// The lean `δ = −ŝ`, clamped to the lean limit: the offset of the
    /// COM reference that brings the ZMP of a robot under a steady
    /// external force back to the reference (see the module docs).
    pub fn lean(&self) -> [f64; 2] {
        let lim = self.gains.lean_limit;
        self.shift.map(|s| (-s).clamp(-lim, lim))
    }

    /// One tick of length `dt` of the force estimate `ŝ`, before
    /// [`Balance::command`]: the measured ZMP's offset from the measured
    /// COM beyond the one the pattern asks for, `(p_r − c_r) − (p_d −
    /// c_d)` (each axis clamped to twice the lean limit), low-passed with
    /// `T_s`. Without a measured ZMP (`p_r` `None`) the estimate decays
    /// with `T_s`. `c_d` is the COM reference without the lean. Returns
    /// [`Balance::lean`].
    pub fn observe(
        &mut self,
        dt: f64,
        p_d: [f64; 2],
        p_r: Option<[f64; 2]>,
        c_d: [f64; 2],
        c_r: [f64; 2],
    ) -> [f64; 2] {
        let t_s = self.gains.lean_time;
        if t_s.is_nan() || t_s <= 0.0 {
            self.shift = [0.0; 2];
            return [0.0; 2];
        }
        let a = (dt / t_s).clamp(0.0, 1.0);
        let lim = 2.0 * self.gains.lean_limit;
        for k in 0..2 {
            let z = match p_r {
                Some(p) => ((p[k] - c_r[k]) - (p_d[k] - c_d[k])).clamp(-lim, lim),
                None => 0.0,
            };
            if z.is_finite() {
                self.shift[k] += a * (z - self.shift[k]);
            }
        }
        self.lean()
    }

    /// The filtered ZMP error.
    pub fn zmp_error(&self) -> [f64; 2] {
        self.e_p
    }

    /// One tick of length `dt`: \[P\] eq. 15 with the filtered, clamped
    /// ZMP error (the mean of this and the last reading, then the
    /// low-pass) and the clamped COM error.
    pub fn command(
        &mut self,
        dt: f64,
        c_d_dot: [f64; 2],
        p_d: [f64; 2],
        p_r: [f64; 2],
        c_d: [f64; 2],
        c_r: [f64; 2],
    ) -> [f64; 2] {
        let lim = self.gains.error_limit;
        let a = (dt / self.gains.zmp_filter).clamp(0.0, 1.0);
        let mut u = [0.0; 2];
        for k in 0..2 {
            let raw = (p_d[k] - p_r[k]).clamp(-lim, lim);
            if raw.is_finite() {
                // the last two readings' mean: a zero at the Nyquist
                // frequency (see the module docs)
                let mean = if self.raw_prev[k].is_finite() {
                    0.5 * (raw + self.raw_prev[k])
                } else {
                    raw
                };
                self.raw_prev[k] = raw;
                self.e_p[k] += a * (mean - self.e_p[k]);
            }
            let e_c = (c_d[k] - c_r[k]).clamp(-lim, lim);
            u[k] = c_d_dot[k] - self.gains.k_p * self.e_p[k] + self.gains.k_c * e_c;
        }
        u
    }
}

/// A force/torque reading of a foot sensor, reduced to the sole frame's
/// origin and expressed in world axes: `force` (N) and `torque` (N m)
/// that the ground exerts on the foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootWrench {
    /// Force on the foot, world axes.
    pub force: [f64; 3],
    /// Torque on the foot about the sole origin, world axes.
    pub torque: [f64; 3],
}

impl FootWrench {
    /// No load.
    pub const ZERO: FootWrench = FootWrench {
        force: [0.0; 3],
        torque: [0.0; 3],
    };

    /// The same wrench in other axes: `r` maps its axes into the new ones
    /// (`r f`, `r τ`; e.g. the sole's rotation, for sole axes to world,
    /// and its transpose the other way).
    pub fn rotated(&self, r: &Matrix3<f64>) -> FootWrench {
        let m = |v: &[f64; 3]| (r * nalgebra::Vector3::from(*v)).into();
        FootWrench {
            force: m(&self.force),
            torque: m(&self.torque),
        }
    }
}

/// The ground reaction `f` and the ZMP of a motion whose centroidal
/// momentum `h` (linear `l`, then angular `k` about the COM `c`; world
/// axes) changes at `ḣ`: `f = l̇ + M g e_z` and
/// `p_x = c_x − (c_z f_x + k̇_y) / f_z`, `p_y = c_y − (c_z f_y − k̇_x) / f_z`,
/// `c_z` the COM's height above the ground. `None` while `f_z ≤ 0` (no ZMP
/// in the air). The kinematic plant measures with it, and the tracker
/// reports its command's ZMP with it.
pub fn multibody_zmp(
    mass: f64,
    com: [f64; 3],
    ground_z: f64,
    h_dot: &[f64; 6],
) -> Option<([f64; 3], [f64; 2])> {
    let f = [h_dot[0], h_dot[1], h_dot[2] + mass * GRAVITY];
    let cz = com[2] - ground_z;
    (f[2] > 1e-6).then(|| {
        (
            f,
            [
                com[0] - (cz * f[0] + h_dot[4]) / f[2],
                com[1] - (cz * f[1] - h_dot[3]) / f[2],
            ],
        )
    })
}

/// Vertical force below which a foot counts as unloaded in
/// [`zmp_from_wrenches`] (N).
pub const MIN_NORMAL_FORCE: f64 = 10.0;

/// The ZMP (world x, y on the ground plane `z = ground_z`) of the ground
/// reaction on both feet, as a robot's foot F/T sensors give it. `sole`
/// holds each sole frame origin in the world (the point the wrenches are
/// reduced to). Returns `None` when the feet carry less than
/// [`MIN_NORMAL_FORCE`] together (no ZMP exists in the air).
///
/// For a wrench `(f, τ)` about point `s`, the moment about a ground point
/// `p` is `τ + (s − p) × f`; the ZMP is where its horizontal part
/// vanishes: `p_x = (Σ s_x f_z − (s_z − z) f_x − τ_y) / Σ f_z`,
/// `p_y = (Σ s_y f_z − (s_z − z) f_y + τ_x) / Σ f_z`.
pub fn zmp_from_wrenches(
    sole: [[f64; 3]; 2],
    wrench: [FootWrench; 2],
    ground_z: f64,
) -> Option<[f64; 2]> {
    let mut fz = 0.0;
    let mut nx = 0.0;
    let mut ny = 0.0;
    for (s, w) in sole.iter().zip(&wrench) {
        let h = s[2] - ground_z;
        fz += w.force[2];
        nx += s[0] * w.force[2] - h * w.force[0] - w.torque[1];
        ny += s[1] * w.force[2] - h * w.force[1] + w.torque[0];
    }
    if !(fz >= MIN_NORMAL_FORCE && nx.is_finite() && ny.is_finite()) {
        return None;
    }
    Some([nx / fz, ny / fz])
}

/// One edge of a [`SupportPolygon`], from vertex `a` to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// Its first vertex.
    pub a: [f64; 2],
    /// The vector to the next vertex.
    pub e: [f64; 2],
    /// Its length (> 0).
    pub len: f64,
    /// The inner unit normal (the polygon is counter-clockwise: `e` turned
    /// left).
    pub normal: [f64; 2],
}

impl Edge {
    /// Where on the edge `p` is nearest: the position `t` in `[0, 1]`
    /// from `a` to the next vertex, and the vector from `p` to that point.
    fn nearest(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        let (a, e) = (self.a, self.e);
        let t =
            (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (self.len * self.len)).clamp(0.0, 1.0);
        (t, [a[0] + t * e[0] - p[0], a[1] + t * e[1] - p[1]])
    }
}

/// A convex support polygon in the ground plane (the convex hull of the
/// loaded soles' corners), at most 8 vertices, counter-clockwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportPolygon {
    /// Vertices (x, y), counter-clockwise; only the first `len` count.
    pub vertices: [[f64; 2]; 8],
    /// Number of vertices.
    pub len: usize,
}

impl SupportPolygon {
    /// The convex hull of the corners of the given soles, each given by its
    /// rectangle and its world x/y position and yaw.
    pub fn from_soles(soles: &[(SoleRect, [f64; 2], f64)]) -> SupportPolygon {
        let mut pts = [[0.0; 2]; 8];
        let mut n = 0;
        for (rect, pos, yaw) in soles.iter().take(2) {
            let (s, c) = (libm::sin(*yaw), libm::cos(*yaw));
            for (x, y) in [
                (rect.x_min, rect.y_min),
                (rect.x_max, rect.y_min),
                (rect.x_max, rect.y_max),
                (rect.x_min, rect.y_max),
            ] {
                pts[n] = [pos[0] + c * x - s * y, pos[1] + s * x + c * y];
                n += 1;
            }
        }
        // Andrew's monotone chain on ≤ 8 points (insertion sort, no alloc).
        let pts = &mut pts[..n];
        for i in 1..pts.len() {
            let mut j = i;
            while j > 0 && (pts[j - 1][0], pts[j - 1][1]) > (pts[j][0], pts[j][1]) {
                pts.swap(j - 1, j);
                j -= 1;
            }
        }
        let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
            (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
        };
        let mut hull = [[0.0; 2]; 17];
        let mut k = 0;
        for &p in pts.iter() {
            while k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0 {
                k -= 1;
            }
            hull[k] = p;
            k += 1;
        }
        let lower = k + 1;
        for &p in pts.iter().rev().skip(1) {
            while k >= lower && cross(hull[k - 2], hull[k - 1], p) <= 0.0 {
                k -= 1;
            }
            hull[k] = p;
            k += 1;
        }
        let len = k.saturating_sub(1).min(8);
        let mut vertices = [[0.0; 2]; 8];
        vertices[..len].copy_from_slice(&hull[..len]);
        SupportPolygon { vertices, len }
    }

    /// The edges of non-zero length, counter-clockwise (none below three
    /// vertices).
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        let n = if self.len < 3 {
            0
        } else {
            self.len.min(self.vertices.len())
        };
        (0..n).filter_map(move |i| {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = libm::sqrt(e[0] * e[0] + e[1] * e[1]);
            (len > 0.0).then_some(Edge {
                a,
                e,
                len,
                normal: [-e[1] / len, e[0] / len],
            })
        })
    }

    /// The unit direction out of the polygon at `p`'s nearest stretch of
    /// boundary: from the nearest boundary point to `p` when `p` lies
    /// outside (round a corner, the diagonal), else the outer normal of
    /// the nearest edge. `None` below three vertices or for a `p` that is
    /// not finite.
    pub fn outward(&self, p: [f64; 2]) -> Option<[f64; 2]> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        // (distance inside, outer normal) of the nearest edge line, and
        // (distance, direction) of the nearest segment outside
        let mut inside: Option<(f64, [f64; 2])> = None;
        let mut outside: Option<(f64, [f64; 2])> = None;
        for edge in self.edges() {
            let (a, n) = (edge.a, edge.normal);
            let d = n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]);
            let out = [-n[0], -n[1]];
            if d < 0.0 {
                // beside the edge its normal (exact even a rounding error
                // off the edge); round a corner from the corner
                let (t, q) = edge.nearest(p);
                let (dist, dir) = if t > 0.0 && t < 1.0 {
                    (-d, out)
                } else {
                    match libm::hypot(q[0], q[1]) {
                        dist if dist > 0.0 => (dist, [-q[0] / dist, -q[1] / dist]),
                        _ => (0.0, out),
                    }
                };
                if outside.is_none_or(|(o, _)| dist < o) {
                    outside = Some((dist, dir));
                }
            } else if inside.is_none_or(|(i, _)| d < i) {
                inside = Some((d, out));
            }
        }
        outside.or(inside).map(|(_, n)| n)
    }

    /// Signed distance of `p` to the polygon's boundary: positive inside
    /// (the margin to the nearest edge), negative outside.
    pub fn margin(&self, p: [f64; 2]) -> f64 {
        if self.len < 3 {
            return f64::NEG_INFINITY;
        }
        let mut inside = f64::INFINITY;
        let mut outside: f64 = 0.0;
        let mut is_inside = true;
        for edge in self.edges() {
            let (a, [ex, ey], l) = (edge.a, edge.e, edge.len);
            // distance to the edge's line, positive on the inner (left) side
            let d = (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / l;
            inside = inside.min(d);
            if d < 0.0 {
                is_inside = false;
                // distance to the segment
                let (_, [qx, qy]) = edge.nearest(p);
                let dist = libm::sqrt(qx * qx + qy * qy);
                outside = if outside == 0.0 {
                    dist
                } else {
                    outside.min(dist)
                };
            }
        }
        if is_inside { inside } else { -outside }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_default_gains_are_stable_with_the_documented_poles() {
        use crate::control::controller::{CONVENTIONAL_COM_HEIGHT, IMITATION_COM_HEIGHT};
        for (gains, c_z, re, im) in [
            (
                BalanceGains::CONVENTIONAL,
                CONVENTIONAL_COM_HEIGHT,
                -3.76,
                2.9,
            ),
            (BalanceGains::IMITATION, IMITATION_COM_HEIGHT, -3.6, 2.9),
        ] {
            assert_eq!(gains.validate(c_z), Ok(()));
            let [(r, i), (r2, i2)] = gains.poles(c_z);
            assert!((r - re).abs() < 0.05 && (i - im).abs() < 0.05, "{r} {i}");
            assert!(r2 < 0.0 && (i2 + i).abs() < 1e-12);
        }
        assert_eq!(BalanceGains::default(), BalanceGains::CONVENTIONAL);
    }

    #[test]
    fn the_delayed_loop_does_not_ring_at_the_nyquist_frequency() {
        // the kinematic plant's loop: the COM follows `u`, the ZMP answers
        // its acceleration at once, the reading arrives a tick late
        for gains in [BalanceGains::CONVENTIONAL, BalanceGains::IMITATION] {
            let (dt, w2) = (0.001, GRAVITY / 1.0);
            let mut b = Balance::new(gains);
            let (mut c, mut u_prev, mut p_read) = (0.0, 0.0, 0.0);
            let mut ripple = 0.0_f64;
            for k in 0..5_000 {
                // a 1 cm ZMP reading that alternates for the first 10 ticks
                let kick = if k < 10 {
                    0.01 * if k % 2 == 0 { 1.0 } else { -1.0 }
                } else {
                    0.0
                };
                let u = b.command(
                    dt,
                    [0.0; 2],
                    [0.0; 2],
                    [p_read + kick, 0.0],
                    [0.0; 2],
                    [c, 0.0],
                )[0];
                let p = c - (u - u_prev) / dt / w2;
                c += u * dt;
                u_prev = u;
                if k >= 4_000 {
                    ripple = ripple.max((p - p_read).abs());
                }
                p_read = p;
            }
            assert!(
                ripple < 1e-9,
                "{gains:?}: the ZMP still moves {ripple:.2e} m a tick"
            );
            assert!(c.abs() < 1e-6, "{gains:?}: the COM settled at {c}");
        }
    }

    /// The loop of the module docs with the lean, at 1 kHz for `ticks`:
    /// the COM follows `u`, the ZMP is the COM's plus a force's shift `s`
    /// (on y) less the COM acceleration over ω², read a tick late by the
    /// next command. Returns the last COM and ZMP and the largest `|c_y|`.
    fn leaning_loop(
        gains: BalanceGains,
        c_z: f64,
        s: f64,
        ticks: usize,
    ) -> ([f64; 2], [f64; 2], f64) {
        let (dt, w2) = (0.001, GRAVITY / c_z);
        let mut b = Balance::new(gains);
        let (mut c, mut u_prev, mut p) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let mut peak = 0.0_f64;
        for _ in 0..ticks {
            let lean = b.observe(dt, [0.0; 2], Some(p), [0.0; 2], c);
            let u = b.command(dt, [0.0; 2], [0.0; 2], p, lean, c);
            for k in 0..2 {
                let shift = if k == 1 { s } else { 0.0 };
                p[k] = c[k] + shift - (u[k] - u_prev[k]) / dt / w2;
                c[k] += u[k] * dt;
            }
            u_prev = u;
            peak = peak.max(c[1].abs());
        }
        (c, p, peak)
    }

    #[test]
    fn leaning_brings_the_zmp_of_a_steadily_pushed_robot_back() {
        // the robot leans `s` into the force, up to the limit
        for (gains, c_z) in [
            (BalanceGains::CONVENTIONAL, 0.92),
            (BalanceGains::IMITATION, 1.0),
        ] {
            assert!(gains.lean_time > gains.lean_time_minimum(c_z));
            for s in [0.03, -0.05, 0.12] {
                let (c, p, _) = leaning_loop(gains, c_z, s, 30_000);
                let lean = s.clamp(-gains.lean_limit, gains.lean_limit);
                assert!(c[0].abs() < 1e-9, "{gains:?} {s}: x moved to {}", c[0]);
                // inside the limit the ZMP returns to the reference; past
                // it eq. 15 takes the rest as before
                let settled = (gains.k_p * s - gains.k_c * lean) / (gains.k_c - gains.k_p);
                assert!(
                    (c[1] - settled).abs() < 1e-4,
                    "{gains:?} {s}: the COM settled at {} m, {settled} m expected",
                    c[1]
                );
                if s.abs() <= gains.lean_limit {
                    assert!(p[1].abs() < 1e-4, "{gains:?} {s}: ZMP at {}", p[1]);
                }
            }
        }
    }

    #[test]
    fn a_lean_time_below_the_stability_bound_is_refused() {
        let g = BalanceGains::IMITATION;
        let minimum = g.lean_time_minimum(1.0);
        assert!((minimum - 0.28).abs() < 0.01, "{minimum}");
        let conventional = BalanceGains::CONVENTIONAL.lean_time_minimum(0.92);
        assert!((conventional - 0.26).abs() < 0.01, "{conventional}");
        let slow = BalanceGains {
            lean_time: 0.9 * minimum,
            ..g
        };
        assert!(matches!(slow.validate(1.0), Err(BalanceError::Lean { .. })));
        let off = BalanceGains {
            lean_time: 0.0,
            ..g
        };
        assert_eq!(off.validate(1.0), Ok(()));
        let unbounded = BalanceGains {
            lean_limit: f64::INFINITY,
            ..g
        };
        assert!(matches!(
            unbounded.validate(1.0),
            Err(BalanceError::Lean { .. })
        ));
        // below the bound the loop of the test above diverges
        let fast = BalanceGains {
            lean_time: 0.5 * minimum,
            lean_limit: 1.0,
            error_limit: 1.0,
            ..g
        };
        let (_, _, peak) = leaning_loop(fast, 1.0, 0.01, 20_000);
        assert!(
            peak > 0.05,
            "T_s {} s stayed within {peak} m",
            0.5 * minimum
        );
    }

    #[test]
    fn a_steady_external_force_moves_the_com_with_it() {
        // the module docs' steady state: the ZMP shifted by `s` with the
        // COM at rest (`p_r = c_r + s`), the COM following `u` exactly
        let s = 0.01;
        for gains in [BalanceGains::CONVENTIONAL, BalanceGains::IMITATION] {
            let mut b = Balance::new(gains);
            let (dt, c_d) = (0.001, [0.0; 2]);
            let mut c = [0.0; 2];
            for _ in 0..20_000 {
                let p_r = [c[0], c[1] + s];
                let u = b.command(dt, [0.0; 2], c_d, p_r, c_d, c);
                c[0] += u[0] * dt;
                c[1] += u[1] * dt;
            }
            let expected = gains.k_p * s / (gains.k_c - gains.k_p);
            assert!(c[0].abs() < 1e-12, "{gains:?}: x moved to {}", c[0]);
            assert!(
                (c[1] - expected).abs() < 1e-6,
                "{gains:?}: the COM settled at {} m, {expected} m expected",
                c[1]
            );
        }
    }

    #[test]
    fn outward_points_out_through_the_nearest_boundary() {
        use crate::model::SoleRect;
        // one 0.2 × 0.1 m sole at the origin, and two side by side
        let rect = SoleRect {
            x_min: -0.1,
            x_max: 0.1,
            y_min: -0.05,
            y_max: 0.05,
        };
        let one = SupportPolygon::from_soles(&[(rect, [0.0, 0.0], 0.0)]);
        let near = |v: Option<[f64; 2]>, w: [f64; 2]| {
            v.is_some_and(|v| (v[0] - w[0]).abs() < 1e-12 && (v[1] - w[1]).abs() < 1e-12)
        };
        // inside, near an edge: that edge's outer normal
        assert!(near(one.outward([0.0, 0.048]), [0.0, 1.0]));
        assert!(near(one.outward([-0.097, 0.01]), [-1.0, 0.0]));
        // on the edge and outside it
        assert!(near(one.outward([0.1, 0.0]), [1.0, 0.0]));
        assert!(near(one.outward([0.0, -0.2]), [0.0, -1.0]));
        // beyond a corner: the diagonal from the corner
        let h = core::f64::consts::FRAC_1_SQRT_2;
        assert!(near(one.outward([0.11, 0.06]), [h, h]));
        // yawed by 90°: the long edges face ±x
        let turned =
            SupportPolygon::from_soles(&[(rect, [0.0, 0.0], core::f64::consts::FRAC_PI_2)]);
        assert!(near(turned.outward([0.049, 0.0]), [1.0, 0.0]));
        // two feet: between them the hull's edges, not a sole's
        let two = SupportPolygon::from_soles(&[(rect, [0.0, 0.1], 0.0), (rect, [0.0, -0.1], 0.0)]);
        assert!(near(two.outward([0.0, 0.148]), [0.0, 1.0]));
        assert!(near(two.outward([0.099, 0.0]), [1.0, 0.0]));
        // a rounding error off an edge of a yawed sole: still its normal
        let yawed = SupportPolygon::from_soles(&[(rect, [0.3, -0.2], 0.7)]);
        for edge in yawed.edges() {
            let mid = [edge.a[0] + 0.37 * edge.e[0], edge.a[1] + 0.37 * edge.e[1]];
            for off in [-1e-15, 0.0, 1e-15, 1e-9] {
                let p = [mid[0] - off * edge.normal[0], mid[1] - off * edge.normal[1]];
                assert!(
                    near(yawed.outward(p), [-edge.normal[0], -edge.normal[1]]),
                    "{p:?} ({off} m out)"
                );
            }
        }
        // exactly on a corner: one of its edges' outer normals
        let c = one.outward([0.1, 0.05]).expect("a direction");
        assert!(
            near(Some(c), [1.0, 0.0]) || near(Some(c), [0.0, 1.0]),
            "{c:?}"
        );
        // nothing to point out of, or nowhere to point from
        assert_eq!(one.outward([f64::NAN, 0.0]), None);
        assert_eq!(one.outward([f64::INFINITY, 0.0]), None);
        let line = SupportPolygon::from_soles(&[]);
        assert_eq!(line.outward([0.0, 0.0]), None);
    }
}
