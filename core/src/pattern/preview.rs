//! # COM by ZMP preview control (\[P\] III-C2, eq. 2; Kajita et al. 2003)
//!
//! The cart-table model of \[P\] eq. 2, `p = c − (c_z / g) c̈`, per horizontal
//! axis, discretised at the control period `Δt` with the COM jerk `u` as
//! input:
//!
//! ```text
//!   x_{k+1} = A x_k + B u_k,    p_k = C x_k,      x = [c, ċ, c̈]ᵀ
//!   A = [1 Δt Δt²/2; 0 1 Δt; 0 0 1],  B = [Δt³/6; Δt²/2; Δt],  C = [1 0 −c_z/g]
//! ```
//!
//! Kajita's preview servo minimises
//! `J = Σ_k Q_e e_k² + Δx_kᵀ Q_x Δx_k + R Δu_k²` with `e_k = p_k − p_ref,k`
//! on the augmented (incremental) system
//!
//! ```text
//!   Ã = [1  C A; 0  A],   B̃ = [C B; B],   Q̃ = diag(Q_e, Q_x)
//!   P = Ãᵀ P Ã − Ãᵀ P B̃ (R + B̃ᵀ P B̃)⁻¹ B̃ᵀ P Ã + Q̃        (discrete Riccati)
//!   [G_i  G_x] = (R + B̃ᵀ P B̃)⁻¹ B̃ᵀ P Ã
//!   G_p(1) = −G_i,   X_1 = −Ã_cᵀ P Ĩ,   G_p(j) = (R + B̃ᵀ P B̃)⁻¹ B̃ᵀ X_{j−1},
//!   X_j = Ã_cᵀ X_{j−1},   Ã_c = Ã − B̃ [G_i G_x],   Ĩ = [1 0 0 0]ᵀ
//! ```
//!
//! and the control law is
//!
//! ```text
//!   u_k = −G_i Σ_{i≤k} e_i − G_x x_k − Σ_{j=1}^{N} G_p(j) p_ref,k+j
//! ```
//!
//! with `N` = [`PREVIEW`] samples (1.6 s at 1 kHz). The Riccati equation is
//! solved at start-up by fixed-point iteration from `P = Q̃`, at most
//! [`PreviewParams::max_iterations`] times, until the largest change is
//! below [`PreviewParams::tolerance`] of the largest entry (about 7000
//! iterations at 1 kHz with Kajita's weights `Q_e = 1`, `R = 10⁻⁶`).
//!
//! ## Tracking (tested in `tests/tests/pattern_preview.rs` and
//! `pattern_recordings.rs`)
//! On Kajita's synthetic walk (0.3 m steps, 0.8 s each) with the pattern's
//! 0.1 s ZMP shifts the cart-table ZMP stays within 3.8 mm of the reference
//! (rms 1.7 mm); with \[P\]'s jumps the error peaks at half a jump for a
//! few milliseconds (rms 1.2 cm, 90 % of the time below 3.3 mm). On the
//! recorded walks (human double supports of 30 to 90 ms, robot steps of
//! about 0.65 m) the steady-walking error is rms 0.3 to 0.6 cm, 95th
//! percentile 0.6 to 0.9 cm, with peaks of 3.6 to 6.3 cm at the shifts.
//! The truncated preview is not translation invariant (see
//! [`PreviewGains::gp_tail`]); after each shift the integral term takes
//! about 0.5 s to remove the last centimetre. Figure (`walkmimic pattern
//! dataset-2_walk_normal_001.bvh --plot`):
//! [core/doc/pattern_walk.png](../../../doc/pattern_walk.png) — footprints,
//! reference and cart-table ZMP and COM from above, the tracking error and
//! the lateral ZMP/COM against time.
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// Number of preview samples `N` (1.6 s at 1 kHz).
pub const PREVIEW: usize = 1600;

/// Parameters of the preview controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreviewParams {
    /// COM height `c_z` of the cart-table model (m); TORO walks with
    /// 0.92 m (\[P\] V).
    pub com_height: f64,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
    /// Weight `Q_e` of the ZMP error.
    pub q_e: f64,
    /// Weight `Q_x` of the state increments (the same on `c`, `ċ`, `c̈`).
    pub q_x: f64,
    /// Weight `R` of the jerk increment.
    pub r: f64,
    /// Iteration cap of the Riccati solve.
    pub max_iterations: usize,
    /// Relative convergence tolerance of the Riccati solve.
    pub tolerance: f64,
}

impl PreviewParams {
    /// Kajita's weights (`Q_e` = 1, `Q_x` = 0, `R` = 10⁻⁶), `c_z` = 0.92 m,
    /// `g` = 9.81 m/s², at most 50 000 iterations to a relative change of
    /// 10⁻¹³.
    pub const DEFAULT: PreviewParams = PreviewParams {
        com_height: 0.92,
        gravity: 9.81,
        q_e: 1.0,
        q_x: 0.0,
        r: 1e-6,
        max_iterations: 50_000,
        tolerance: 1e-13,
    };
}

impl Default for PreviewParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why the preview gains could not be computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PreviewError {
    /// A parameter is out of range.
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The Riccati iteration did not converge within the cap.
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last relative change.
        residual: f64,
    },
}

/// The gains of the preview servo (shared by both axes).
#[derive(Clone, Copy, Debug)]
pub struct PreviewGains {
    /// Discrete `A`.
    pub a: Matrix3<f64>,
    /// Discrete `B`.
    pub b: Vector3<f64>,
    /// Output row `C`.
    pub c: Vector3<f64>,
    /// Integral gain `G_i`.
    pub gi: f64,
    /// State gain `G_x`.
    pub gx: Vector3<f64>,
    /// `gp[j - 1]` = `G_p(j)`, `j = 1..=N`.
    pub gp: [f64; PREVIEW],
    /// `Σ_{j>N} G_p(j)`, applied to the last previewed sample.
    pub gp_tail: f64,
    /// Riccati iterations used.
    pub iterations: usize,
    /// Control period (s).
    pub dt: f64,
}

impl PreviewGains {
    /// Zero gains (not computed yet).
    pub const ZERO: PreviewGains = PreviewGains {
        a: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        b: Vector3::new(0.0, 0.0, 0.0),
        c: Vector3::new(0.0, 0.0, 0.0),
        gi: 0.0,
        gx: Vector3::new(0.0, 0.0, 0.0),
        gp: [0.0; PREVIEW],
        gp_tail: 0.0,
        iterations: 0,
        dt: 0.0,
    };

    /// Computes the gains in place for period `dt` (see the module docs).
    pub fn compute(&mut self, p: &PreviewParams, dt: f64) -> Result<(), PreviewError> {
        let bad = |(name, value)| PreviewError::BadParameter { name, value };
        crate::param::positive(&[
            ("com_height", p.com_height),
            ("gravity", p.gravity),
            ("q_e", p.q_e),
            ("r", p.r),
            ("dt", dt),
            ("tolerance", p.tolerance),
        ])
        .map_err(bad)?;
        crate::param::nonnegative(&[("q_x", p.q_x)]).map_err(bad)?;
        let a = Matrix3::new(1.0, dt, dt * dt / 2.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let b = Vector3::new(dt * dt * dt / 6.0, dt * dt / 2.0, dt);
        let c = Vector3::new(1.0, 0.0, -p.com_height / p.gravity);
        let ca = a.transpose() * c; // (C A)ᵀ
        let cb = c.dot(&b);
        let mut at = Matrix4::zeros();
        at[(0, 0)] = 1.0;
        for j in 0..3 {
            at[(0, 1 + j)] = ca[j];
            for i in 0..3 {
                at[(1 + i, 1 + j)] = a[(i, j)];
            }
        }
        let bt = Vector4::new(cb, b[0], b[1], b[2]);
        let q = Matrix4::from_diagonal(&Vector4::new(p.q_e, p.q_x, p.q_x, p.q_x));
        let mut pm = q;
        let mut iterations = 0;
        let mut residual = f64::INFINITY;
        while iterations < p.max_iterations {
            iterations += 1;
            let pb = pm * bt;
            let s = p.r + bt.dot(&pb);
            let pa = pm * at;
            let k = (bt.transpose() * pa) / s; // 1x4
            let next = at.transpose() * pa - (at.transpose() * pb) * k + q;
            let next = (next + next.transpose()) * 0.5;
            let scale = next.amax();
            residual = (next - pm).amax() / if scale > 0.0 { scale } else { 1.0 };
            pm = next;
            if !residual.is_finite() {
                break;
            }
            if residual < p.tolerance {
                break;
            }
        }
        if residual.is_nan() || residual >= p.tolerance {
            return Err(PreviewError::NotConverged {
                iterations,
                residual,
            });
        }
        let s = p.r + bt.dot(&(pm * bt));
        let k = (bt.transpose() * pm * at) / s;
        let gi = k[(0, 0)];
        let gx = Vector3::new(k[(0, 1)], k[(0, 2)], k[(0, 3)]);
        let ac = at - bt * k;
        let mut x = -(ac.transpose() * pm * Vector4::new(1.0, 0.0, 0.0, 0.0));
        for (j, g) in self.gp.iter_mut().enumerate() {
            if j == 0 {
                *g = -gi;
            } else {
                *g = bt.dot(&x) / s;
                x = ac.transpose() * x;
            }
        }
        // Σ_{j>N} G_p(j), for information: the truncated law is not
        // translation invariant (G_x,0 + Σ_{j≥1} G_p(j) = 0 only with the
        // whole tail), the integral term absorbs the difference (see
        // `CartTable::settle_integral`). Applying the tail to the newest
        // sample instead was tried: it amplifies the provisional reference at
        // the front of the window (about -2700 against -9 for G_p(N)).
        let mut tail = 0.0;
        for _ in 0..p.max_iterations {
            let g = bt.dot(&x) / s;
            tail += g;
            x = ac.transpose() * x;
            if g.abs() <= 1e-16 * gi.abs() {
                break;
            }
        }
        self.gp_tail = tail;
        self.a = a;
        self.b = b;
        self.c = c;
        self.gi = gi;
        self.gx = gx;
        self.iterations = iterations;
        self.dt = dt;
        Ok(())
    }
}

/// The cart-table state of both axes under preview control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartTable {
    /// `[c, ċ, c̈]` per axis (x, y).
    pub x: [Vector3<f64>; 2],
    /// Accumulated ZMP error `Σ e` per axis.
    pub error_sum: [f64; 2],
}

/// One preview step's result for the time of the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartState {
    /// COM position (x, y).
    pub com: [f64; 2],
    /// COM velocity.
    pub com_velocity: [f64; 2],
    /// COM acceleration.
    pub com_acceleration: [f64; 2],
    /// ZMP of the cart-table model `C x`.
    pub zmp: [f64; 2],
}

impl CartTable {
    /// At rest with the COM above `p` (x, y).
    pub fn at_rest(p: [f64; 2]) -> Self {
        CartTable {
            x: [Vector3::new(p[0], 0.0, 0.0), Vector3::new(p[1], 0.0, 0.0)],
            error_sum: [0.0; 2],
        }
    }

    /// A walking start: the COM on the least-squares line through the
    /// reference samples `refs` (spaced `dt`, all axes), at the line's
    /// start with its slope as velocity and no acceleration. For a standing
    /// start this is at rest above the mean reference.
    pub fn on_reference_line(refs: (&[[f64; 2]], &[[f64; 2]]), dt: f64) -> Option<Self> {
        let n = refs.0.len() + refs.1.len();
        if n == 0 {
            return None;
        }
        let nf = n as f64;
        let t_mean = 0.5 * (nf - 1.0) * dt;
        let mut mean = [0.0; 2];
        for p in refs.0.iter().chain(refs.1) {
            mean[0] += p[0] / nf;
            mean[1] += p[1] / nf;
        }
        let (mut sxy, mut sxx) = ([0.0; 2], 0.0);
        for (i, p) in refs.0.iter().chain(refs.1).enumerate() {
            let dtm = i as f64 * dt - t_mean;
            sxx += dtm * dtm;
            sxy[0] += dtm * (p[0] - mean[0]);
            sxy[1] += dtm * (p[1] - mean[1]);
        }
        let slope = if sxx > 0.0 {
            [sxy[0] / sxx, sxy[1] / sxx]
        } else {
            [0.0; 2]
        };
        let start = [mean[0] - slope[0] * t_mean, mean[1] - slope[1] * t_mean];
        if !(start.iter().chain(&slope).all(|v| v.is_finite())) {
            return None;
        }
        Some(CartTable {
            x: [
                Vector3::new(start[0], slope[0], 0.0),
                Vector3::new(start[1], slope[1], 0.0),
            ],
            error_sum: [0.0; 2],
        })
    }

    /// Sets the error integral so that the first jerk is zero for the
    /// current state and reference window (`p_now`, `future` as in
    /// [`CartTable::step`]): a start without the jerk impulse the truncated
    /// preview would give at a distance from the world origin.
    pub fn settle_integral(&mut self, g: &PreviewGains, future: (&[[f64; 2]], &[[f64; 2]])) {
        if g.gi == 0.0 {
            return;
        }
        let mut pre = [0.0; 2];
        for (gp, p) in g.gp.iter().zip(future.0.iter().chain(future.1.iter())) {
            pre[0] += gp * p[0];
            pre[1] += gp * p[1];
        }
        for ((sum, x), pre) in self.error_sum.iter_mut().zip(&self.x).zip(pre) {
            *sum = -(g.gx.dot(x) + pre) / g.gi;
        }
    }

    /// The state now (before [`CartTable::step`]).
    pub fn state(&self, g: &PreviewGains) -> CartState {
        CartState {
            com: [self.x[0][0], self.x[1][0]],
            com_velocity: [self.x[0][1], self.x[1][1]],
            com_acceleration: [self.x[0][2], self.x[1][2]],
            zmp: [g.c.dot(&self.x[0]), g.c.dot(&self.x[1])],
        }
    }

    /// Advances one period: `p_now` is the reference at the state's time,
    /// `future` the references of the next `N` samples in order, given as
    /// two contiguous parts (a ring buffer's halves). Missing samples at the
    /// end (a shorter window) are taken equal to the last one given.
    pub fn step(&mut self, g: &PreviewGains, p_now: [f64; 2], future: (&[[f64; 2]], &[[f64; 2]])) {
        let mut pre = [0.0; 2];
        let mut last = p_now;
        let mut j = 0;
        for (gp, p) in g.gp.iter().zip(future.0.iter().chain(future.1.iter())) {
            pre[0] += gp * p[0];
            pre[1] += gp * p[1];
            last = *p;
            j += 1;
        }
        let rest: f64 = g.gp.get(j..).map_or(0.0, |r| r.iter().sum::<f64>());
        pre[0] += rest * last[0];
        pre[1] += rest * last[1];
        for (((x, sum), pre), p) in self
            .x
            .iter_mut()
            .zip(self.error_sum.iter_mut())
            .zip(pre)
            .zip(p_now)
        {
            *sum += g.c.dot(x) - p;
            let u = -g.gi * *sum - g.gx.dot(x) - pre;
            *x = g.a * *x + g.b * u;
        }
    }
}
