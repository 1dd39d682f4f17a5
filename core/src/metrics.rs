//! Evaluation metrics of a walking run (\[P\] V), as allocation-free
//! accumulators fed once per tick.
//!
//! Knee similarity (\[P\] eq. 16, 17) with `e_i` the error of knee `i`
//! against the (delayed) human knee and `s(t) = Σ_i |e_i(t)|`:
//! ```text
//! μ = (1/T) ∫ s dt                                   [P] (16)
//! σ = (1/T) ∫ (μ − s)² dt      (as printed: a variance)  [P] (17)
//! ```
//! Both are accumulated from `∫ s dt` and `∫ s² dt`
//! (`σ = (1/T)∫ s² dt − μ²`); the standard deviation `sqrt(σ)` is reported
//! too, and μ per knee, and μ over the ticks from the robot's first
//! lift-off on ([`Metrics::knee_mu_after_walk_in`]). The other metrics are
//! extremes over the run.

use crate::control::FootPhase;

/// How far inside the support polygon the ZMP must stay to count as
/// balanced (m; the issue's 1 cm).
pub const BALANCE_MARGIN: f64 = 0.01;

/// Running extremes and integrals of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    time: f64,
    s_int: f64,
    s2_int: f64,
    per_knee_int: [f64; 2],
    stepping: bool,
    stepping_time: f64,
    stepping_s_int: f64,
    /// Smallest ZMP margin to the support polygon edge (m; negative:
    /// outside), over the whole run.
    pub zmp_margin_min: f64,
    /// The same, leaving out the ticks within the exclusion window of a
    /// support change (see [`Metrics::record_zmp`]).
    pub zmp_margin_min_steady: f64,
    /// Ticks outside the exclusion window with a ZMP margin.
    pub zmp_steady_ticks: u64,
    /// Of those, the ticks whose ZMP is at least [`BALANCE_MARGIN`] inside
    /// the support polygon.
    pub zmp_balanced_ticks: u64,
    /// Largest displacement of a foot in contact since its contact began (m).
    pub stance_slip_max: f64,
    /// Lowest COM height (m).
    pub com_height_min: f64,
    /// Highest COM height (m).
    pub com_height_max: f64,
    /// Largest body orientation error (rad).
    pub body_orientation_error_max: f64,
    /// Smallest knee angle commanded (rad).
    pub knee_min: f64,
    /// Smallest distance of any joint to its position limits (rad).
    pub joint_limit_margin_min: f64,
    /// Smallest `1 − |q̇| / q̇_max` over joints and ticks (1: never moved,
    /// 0: at the limit, negative: exceeded).
    pub velocity_limit_margin_min: f64,
    /// Largest tick-to-tick change of any commanded joint velocity (rad/s).
    pub joint_velocity_jump_max: f64,
    /// Ticks counted.
    pub ticks: u64,
    /// Ticks whose QP(s) did not end optimal (the safe fallback ran).
    pub qp_failures: u64,
    /// Ticks that solved the cascaded pair of QPs.
    pub cascaded_ticks: u64,
    /// Total QP iterations.
    pub qp_iterations: u64,
    /// Most QP iterations in one tick.
    pub qp_iterations_max: u32,
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    /// Empty accumulators.
    pub const fn new() -> Self {
        Metrics {
            time: 0.0,
            s_int: 0.0,
            s2_int: 0.0,
            per_knee_int: [0.0; 2],
            stepping: false,
            stepping_time: 0.0,
            stepping_s_int: 0.0,
            zmp_margin_min: f64::INFINITY,
            zmp_margin_min_steady: f64::INFINITY,
            zmp_steady_ticks: 0,
            zmp_balanced_ticks: 0,
            stance_slip_max: 0.0,
            com_height_min: f64::INFINITY,
            com_height_max: f64::NEG_INFINITY,
            body_orientation_error_max: 0.0,
            knee_min: f64::INFINITY,
            joint_limit_margin_min: f64::INFINITY,
            velocity_limit_margin_min: f64::INFINITY,
            joint_velocity_jump_max: 0.0,
            ticks: 0,
            qp_failures: 0,
            cascaded_ticks: 0,
            qp_iterations: 0,
            qp_iterations_max: 0,
        }
    }

    /// Adds the knee errors (robot minus human, rad, right then left) of a
    /// tick of length `dt`.
    pub fn record_knee_errors(&mut self, errors: [f64; 2], dt: f64) {
        if !(errors.iter().all(|e| e.is_finite()) && dt > 0.0) {
            return;
        }
        let s = libm::fabs(errors[0]) + libm::fabs(errors[1]);
        self.time += dt;
        self.s_int += s * dt;
        self.s2_int += s * s * dt;
        for (acc, e) in self.per_knee_int.iter_mut().zip(errors) {
            *acc += libm::fabs(e) * dt;
        }
        if self.stepping {
            self.stepping_time += dt;
            self.stepping_s_int += s * dt;
        }
    }

    /// The feet's phases of a tick: from the first tick with a foot off
    /// the ground (the robot's first lift-off) on, the knee errors count
    /// toward [`Metrics::knee_mu_after_walk_in`] too.
    pub fn record_foot_phases(&mut self, phases: &[FootPhase; 2]) {
        self.stepping |= phases.iter().any(|p| *p != FootPhase::Contact);
    }

    /// \[P\] eq. 16 over the ticks from the robot's first lift-off on
    /// (NaN before it). A person recorded from the middle of a walk is
    /// already striding while the robot stands through its walk-in
    /// ([`crate::pattern::PatternParams::walk_in`]) and shifts its weight
    /// for its first step; eq. 16 over the whole run counts those ticks in
    /// full (on dataset-1 and the C3D walk 0.9 and 1.1 s at a knee error
    /// of 0.43 and 0.44 rad).
    pub fn knee_mu_after_walk_in(&self) -> f64 {
        if self.stepping_time > 0.0 {
            self.stepping_s_int / self.stepping_time
        } else {
            f64::NAN
        }
    }

    /// \[P\] eq. 16.
    pub fn knee_mu(&self) -> f64 {
        if self.time > 0.0 {
            self.s_int / self.time
        } else {
            f64::NAN
        }
    }

    /// \[P\] eq. 17 as printed (the variance of `Σ|e_i|`).
    pub fn knee_sigma_printed(&self) -> f64 {
        if self.time > 0.0 {
            (self.s2_int / self.time - self.knee_mu() * self.knee_mu()).max(0.0)
        } else {
            f64::NAN
        }
    }

    /// The standard deviation of `Σ|e_i|`.
    pub fn knee_std(&self) -> f64 {
        libm::sqrt(self.knee_sigma_printed())
    }

    /// μ of one knee alone (`side` index 0 right, 1 left).
    pub fn knee_mu_of(&self, side: usize) -> f64 {
        match self.per_knee_int.get(side) {
            Some(v) if self.time > 0.0 => v / self.time,
            _ => f64::NAN,
        }
    }

    /// Time the knee metrics cover (s).
    pub fn knee_time(&self) -> f64 {
        self.time
    }

    /// A ZMP margin sample; `near_support_change` marks ticks inside the
    /// exclusion window around a support change.
    pub fn record_zmp(&mut self, margin: f64, near_support_change: bool) {
        if margin.is_nan() {
            return;
        }
        self.zmp_margin_min = self.zmp_margin_min.min(margin);
        if !near_support_change {
            self.zmp_margin_min_steady = self.zmp_margin_min_steady.min(margin);
            self.zmp_steady_ticks += 1;
            if margin >= BALANCE_MARGIN {
                self.zmp_balanced_ticks += 1;
            }
        }
    }

    /// Fraction of the steady ticks whose ZMP is at least
    /// [`BALANCE_MARGIN`] inside the support polygon (NaN without any).
    pub fn zmp_balanced_fraction(&self) -> f64 {
        if self.zmp_steady_ticks == 0 {
            f64::NAN
        } else {
            self.zmp_balanced_ticks as f64 / self.zmp_steady_ticks as f64
        }
    }

    /// A COM height sample (m above the ground).
    pub fn record_com_height(&mut self, z: f64) {
        if z.is_finite() {
            self.com_height_min = self.com_height_min.min(z);
            self.com_height_max = self.com_height_max.max(z);
        }
    }

    /// COM height range (m).
    pub fn com_height_range(&self) -> f64 {
        if self.com_height_max >= self.com_height_min {
            self.com_height_max - self.com_height_min
        } else {
            0.0
        }
    }

    /// Any other per-tick extreme.
    pub fn record_extremes(&mut self, slip: f64, body_error: f64, knee_min: f64) {
        self.stance_slip_max = self.stance_slip_max.max(slip);
        self.body_orientation_error_max = self.body_orientation_error_max.max(body_error);
        self.knee_min = self.knee_min.min(knee_min);
    }

    /// Joint margins of a tick: position margin (rad), velocity margin
    /// (fraction), largest velocity jump (rad/s).
    pub fn record_joint_margins(&mut self, position: f64, velocity: f64, jump: f64) {
        self.joint_limit_margin_min = self.joint_limit_margin_min.min(position);
        self.velocity_limit_margin_min = self.velocity_limit_margin_min.min(velocity);
        self.joint_velocity_jump_max = self.joint_velocity_jump_max.max(jump);
    }

    /// The QP outcome of a tick.
    pub fn record_qp(&mut self, ok: bool, cascaded: bool, iterations: u32) {
        self.ticks += 1;
        if !ok {
            self.qp_failures += 1;
        }
        if cascaded {
            self.cascaded_ticks += 1;
        }
        self.qp_iterations += u64::from(iterations);
        self.qp_iterations_max = self.qp_iterations_max.max(iterations);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_knee_error_after_the_walk_in_counts_from_the_first_lift_off() {
        let mut m = Metrics::new();
        // standing: 0.4 rad in all for 1 s
        for _ in 0..1000 {
            m.record_knee_errors([0.3, -0.1], 0.001);
        }
        m.record_foot_phases(&[FootPhase::Contact; 2]);
        assert!(m.knee_mu_after_walk_in().is_nan());
        m.record_foot_phases(&[FootPhase::Contact, FootPhase::Swing]);
        m.record_foot_phases(&[FootPhase::Contact; 2]);
        // walking: 0.2 rad for 3 s, a tick without a reference skipped
        for _ in 0..3000 {
            m.record_knee_errors([-0.05, 0.15], 0.001);
        }
        m.record_knee_errors([f64::NAN, 0.0], 0.001);
        assert!((m.knee_mu_after_walk_in() - 0.2).abs() < 1e-12);
        assert!((m.knee_mu() - (0.4 + 3.0 * 0.2) / 4.0).abs() < 1e-12);
        assert!((m.knee_time() - 4.0).abs() < 1e-9);
    }
}
