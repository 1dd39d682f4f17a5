//! # Reference ZMP from the footprints (\[P\] III-C1)
//!
//! In the sole frame of a footprint (origin `f`, heading `yaw`) let
//! `m = (x_m, y_m)` be the middle of the sole rectangle and `x_f = x_max −`
//! [`ZmpParams::front_margin`] the furthest forward point allowed. The
//! nominal reference of a phase, in world coordinates
//! `p = f + R(yaw) (x, y)`, is
//!
//! ```text
//!   single support on S, begun at t_s:   (x, y) = (min(x_b + v (t − t_s), x_f), y_m)  on S
//!   double support:                      (x, y) = (x_b, y_m)  on its target foot
//! ```
//!
//! with the forward speed `v` = [`ZmpParams::speed`] along the foot's main
//! axis and no sideways motion (\[P\]), starting from `x_b = x_m −`
//! [`ZmpParams::back`] (default 0: \[P\]'s middle). The target foot of a double support
//! is the support foot of the single support that follows it (known here,
//! since the pattern runs behind the human; until then the foot that just
//! struck).
//!
//! \[P\] lets the ZMP *jump* to the new support foot at the start of the
//! double support. A jump cannot be followed by the cart-table model (its
//! ZMP is continuous) and leaves an error of about half the jump for tens
//! of milliseconds, so by default the move takes a short, smooth transition
//! instead: from the reference at the end of the previous phase to the
//! nominal, with weight `s(τ) = (1 − cos(π τ / T))/2`, `T = min(`
//! [`ZmpParams::shift_time`]`, phase duration)`, starting with the double
//! support. `shift_time = 0` gives \[P\]'s jump. The initial double support
//! (standing at the start) keeps the ZMP between both feet and shifts onto
//! the foot that stays during its last `T`. A single support that follows a
//! double support with another target (a step that was not taken) shifts
//! the same way at its start. The standing phase that ends a walk
//! ([`super::Pattern::finish`]) targets the middle between both feet,
//! shifting there the same way. The reference is continuous.
use super::footprints::{Footprint, Phase};
use super::ring::Ring;
use super::stance::Stance;
use crate::model::{Side, SoleRect};

/// Parameters of the reference ZMP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpParams {
    /// Forward speed `v` of the ZMP in single support (m/s).
    pub speed: f64,
    /// Distance of the furthest ZMP from the sole's front edge (m).
    pub front_margin: f64,
    /// Duration of the shift to a new support foot (s); 0: a jump.
    pub shift_time: f64,
    /// Shortest shift (s) when the phase is shorter than `shift_time`: the
    /// shift then runs on into the next phase (see the module docs).
    pub min_shift_time: f64,
    /// How far behind the sole's middle (m, default 0) the walking
    /// reference starts: a double support's target and the start of a
    /// single support lie at `x_m − back` (the controller's
    /// `IMITATION_ZMP_BACK` and `CONVENTIONAL_ZMP_BACK`, in
    /// `control::controller`). Standing phases keep the middle.
    pub back: f64,
}

impl ZmpParams {
    /// `v` = 0.15 m/s, 2 cm margin, 0.1 s shifts, at least 0.05 s.
    pub const DEFAULT: ZmpParams = ZmpParams {
        speed: 0.15,
        front_margin: 0.02,
        shift_time: 0.1,
        min_shift_time: 0.05,
        back: 0.0,
    };

    /// Checks the ranges.
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        crate::param::nonnegative(&[
            ("zmp speed", self.speed),
            ("zmp front_margin", self.front_margin),
            ("zmp shift_time", self.shift_time),
            ("zmp min_shift_time", self.min_shift_time),
            ("zmp back", self.back),
        ])
    }
}

impl Default for ZmpParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Capacity of the phase timeline.
pub const PHASES: usize = 64;

/// The phase timeline: oldest first, each phase ending where the next one
/// begins.
pub type Timeline = Ring<Phase, PHASES>;

fn world(fp: &Footprint, x: f64, y: f64) -> [f64; 2] {
    let (s, c) = (libm::sin(fp.yaw), libm::cos(fp.yaw));
    [
        fp.position[0] + c * x - s * y,
        fp.position[1] + s * x + c * y,
    ]
}

/// The reference ZMP over a timeline for the robot's soles (right, left).
#[derive(Clone, Copy, Debug)]
pub struct ZmpReference<'a> {
    /// The timeline.
    pub phases: &'a Timeline,
    /// Sole rectangles, right then left.
    pub soles: [SoleRect; 2],
    /// Parameters.
    pub params: ZmpParams,
}

impl ZmpReference<'_> {
    fn foot(&self, ph: &Phase, side: Side) -> Option<Footprint> {
        ph.feet.get(side.index()).copied().flatten()
    }

    fn sole(&self, side: Side) -> &SoleRect {
        &self.soles[side.index()]
    }

    fn middle_of(&self, ph: &Phase, side: Side) -> Option<[f64; 2]> {
        let fp = self.foot(ph, side)?;
        let (x, y) = self.sole(side).middle();
        Some(world(&fp, x, y))
    }

    /// Target foot of phase `i`.
    fn target(&self, i: usize) -> Option<Side> {
        let ph = self.phases.get(i)?;
        if ph.state.is_double() {
            match self.phases.get(i + 1) {
                Some(n) if !n.state.is_double() => Some(n.state.support()),
                _ => Some(ph.state.support()),
            }
        } else {
            Some(ph.state.support())
        }
    }

    /// Nominal reference of phase `i` at `t` (no transition).
    fn nominal(&self, i: usize, t: f64) -> Option<[f64; 2]> {
        let ph = self.phases.get(i)?;
        let side = self.target(i)?;
        if ph.standing
            && let (Some(r), Some(l)) = (
                self.middle_of(ph, Side::Right),
                self.middle_of(ph, Side::Left),
            )
        {
            return Some([0.5 * (r[0] + l[0]), 0.5 * (r[1] + l[1])]);
        }
        let fp = self.foot(ph, side)?;
        let sole = self.sole(side);
        let (xm, ym) = sole.middle();
        let xm = xm - self.params.back;
        if ph.state.is_double() {
            return Some(world(&fp, xm, ym));
        }
        let xf = sole.x_max - self.params.front_margin;
        let x = (xm + self.params.speed * (t - ph.t_start).max(0.0)).min(xf.max(xm));
        Some(world(&fp, x, ym))
    }

    /// Index of the phase containing `t` (the first phase for earlier times).
    pub fn phase_index(&self, t: f64) -> Option<usize> {
        let n = self.phases.len();
        if n == 0 {
            return None;
        }
        for i in (0..n).rev() {
            if self.phases.get(i).is_some_and(|p| p.t_start <= t) {
                return Some(i);
            }
        }
        Some(0)
    }

    /// The reference ZMP at `t` (None before any phase is known, or when a
    /// footprint it needs is missing).
    pub fn at(&self, t: f64) -> Option<[f64; 2]> {
        let i = self.phase_index(t)?;
        self.eval(i, t, 3)
    }

    /// Weight of a shift of length `big_t` after `tau`.
    fn weight(big_t: f64, tau: f64) -> f64 {
        if big_t <= 0.0 {
            1.0
        } else {
            let u = (tau / big_t).clamp(0.0, 1.0);
            0.5 - 0.5 * libm::cos(core::f64::consts::PI * u)
        }
    }

    /// The shift begun by phase `j`: `(begin, T)`, if it shifts.
    fn shift_of(&self, j: usize) -> Option<(f64, f64)> {
        let ph = self.phases.get(j)?;
        if ph.initial {
            return None;
        }
        let prev = j.checked_sub(1)?;
        let shifts = ph.state.is_double() || self.target(prev) != Some(ph.state.support());
        if !shifts {
            return None;
        }
        let dur = self
            .phases
            .get(j + 1)
            .map_or(f64::INFINITY, |p| p.t_start - ph.t_start);
        let big_t = self
            .params
            .shift_time
            .min(dur.max(self.params.min_shift_time));
        Some((ph.t_start, big_t))
    }

    /// The reference in phase `i` at `t`, looking back at most `depth`
    /// phases for where a shift starts.
    fn eval(&self, i: usize, t: f64, depth: u32) -> Option<[f64; 2]> {
        let ph = self.phases.get(i)?;
        let t = t.max(ph.t_start);
        let n = self.nominal(i, t)?;
        let end = self.phases.get(i + 1).map(|p| p.t_start);
        if ph.initial && ph.state.is_double() {
            // Between both feet, shifting onto the target at the end.
            let (Some(r), Some(l)) = (
                self.middle_of(ph, Side::Right),
                self.middle_of(ph, Side::Left),
            ) else {
                return Some(n);
            };
            let mid = [0.5 * (r[0] + l[0]), 0.5 * (r[1] + l[1])];
            let next_single = self.phases.get(i + 1).is_some_and(|p| !p.state.is_double());
            let Some(e) = end.filter(|_| next_single) else {
                return Some(mid);
            };
            let big_t = self.params.shift_time.min(e - ph.t_start);
            let w = Self::weight(big_t, t - (e - big_t));
            return Some([mid[0] + w * (n[0] - mid[0]), mid[1] + w * (n[1] - mid[1])]);
        }
        if depth == 0 {
            return Some(n);
        }
        // The shift begun by this phase, or one begun by the previous phase
        // that runs on into this one.
        let own = self.shift_of(i).map(|s| (i, s));
        let carried = || {
            let j = i.checked_sub(1)?;
            let (b, big_t) = self.shift_of(j)?;
            (t < b + big_t).then_some((j, (b, big_t)))
        };
        let Some((j, (begin, big_t))) = own.or_else(carried) else {
            return Some(n);
        };
        let Some(p0) = j
            .checked_sub(1)
            .and_then(|k| self.eval(k, begin, depth - 1))
        else {
            return Some(n);
        };
        let w = Self::weight(big_t, t - begin);
        Some([p0[0] + w * (n[0] - p0[0]), p0[1] + w * (n[1] - p0[1])])
    }

    /// Whether the ZMP can change at `t` when a phase is appended after
    /// phase `i`: returns the earliest time whose reference depends on the
    /// end of phase `i`.
    pub fn affected_from(&self, i: usize) -> Option<f64> {
        let ph = self.phases.get(i)?;
        Some(if ph.state.is_double() || ph.initial {
            ph.t_start
        } else {
            self.phases.get(i + 1).map_or(ph.t_start, |p| p.t_start)
        })
    }
}

/// Whether `state` has `side` on the ground.
pub fn supports(state: Stance, side: Side) -> bool {
    state.is_double() || state.support() == side
}
