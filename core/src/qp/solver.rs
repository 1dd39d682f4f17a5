//! The dual active-set iteration and its caller-owned [`Workspace`].
//!
//! Notation (see the module documentation of [`crate::qp`]): `H = L Lᵀ`,
//! `v = L⁻¹ f`, every working-set constraint is oriented as `nᵀx ≤ d`
//! (`n = a, d = u` for an upper side, `n = -a, d = -l` for a lower side,
//! `n = a, d = b` for an equality) and transformed to `m = L⁻¹ n`. With
//! `u = Lᵀx` the stationarity condition is `u = -v - M_Wᵀ λ`, and the dual is
//! `min ½ λᵀ G λ + d̄ᵀ λ`, `G = M_W M_Wᵀ = L_G D L_Gᵀ`, `d̄ = d + M v`, with
//! `λ ≥ 0` for inequalities and free for equalities.
use super::linalg::{axpy, backward, cholesky, dot, forward};
use super::{Constraint, Field, InputError, Problem, Settings, Side, Size, Solution, Status};

/// Membership of a constraint in the working set.
const OUT: u8 = 0;
const IN: u8 = 1;
/// Set aside for this solve: dependent on the working set with a consistent
/// right-hand side (checked again at the end).
const ASIDE: u8 = 2;
/// Relative fall of the objective between full steps that is taken as the
/// sign of rounding trouble.
const PROGRESS: f64 = 1e-12;
/// The final point is refined when an active constraint is off by more than
/// this fraction of the primal tolerance (relative to `1 + |d|`).
const REFINE_BELOW: f64 = 1e-2;
/// Relative size below which the rows of an infeasibility certificate
/// count as cancelling.
const FARKAS_TOL: f64 = 1e-7;
/// Relative gap of the right-hand sides that makes the certificate one.
const CERT_TOL: f64 = 1e-7;
/// Below this fraction of `‖m‖²` the Gram pivot is recomputed from the
/// projected row (the cheap formula has cancelled).
const NEAR_DEPENDENT: f64 = 1e-6;

/// Caller-owned storage of the solver for problems of at most `N`
/// variables, `ME` equality rows and `MI` general rows. It keeps the working
/// set of the previous solve for the next one (warm start), and holds the
/// solution (`x`, multipliers, active set) until the next solve.
///
/// It is large (about `(4N² + N·ME + 2ME² + 16N + 3ME + 2MI) · 8` bytes:
/// 18 kB for the controller's `Workspace<18, 14, 10>`, 150 kB for
/// `Workspace<50, 50, 100>`); build it once, e.g. in a `static` or inside
/// the controller (`const fn new`), and keep it. `new()` builds the value on
/// the stack of the caller in unoptimised builds: box or place large
/// instances from a thread with a big enough stack.
///
/// One workspace per QP sequence: the cascaded QP of \[P\] eq. 14 (a second
/// QP with only the static constraints, solved right after the first) wants
/// a workspace of its own, so that each keeps its own warm start.
pub struct Workspace<const N: usize, const ME: usize, const MI: usize> {
    n: usize,
    me: usize,
    mi: usize,
    /// Cholesky factor of H: `R` (upper, row-major), `L = Rᵀ` (lower,
    /// row-major) and the inverses of the diagonal.
    r: [[f64; N]; N],
    l: [[f64; N]; N],
    inv_diag: [f64; N],
    /// `v = L⁻¹ f`.
    v: [f64; N],
    /// Working set: `q` constraints, their transformed rows `m` (nonzero from
    /// `mstart`), the unit lower factor `ld` and diagonal `dd` of their Gram
    /// matrix, `d̄`, the current multipliers `lam` and the trial `lam_star`.
    q: usize,
    wid: [Constraint; N],
    mstart: [usize; N],
    m: [[f64; N]; N],
    ld: [[f64; N]; N],
    dd: [f64; N],
    dbar: [f64; N],
    lam: [f64; N],
    lam_star: [f64; N],
    /// The constraint being added (row `pk` from `pstart`, `d̄`, multiplier).
    pk: [f64; N],
    pstart: usize,
    pid: Constraint,
    pdbar: f64,
    plam: f64,
    /// Scratch: Gram column / its forward solve, and a second vector.
    g: [f64; N],
    t: [f64; N],
    pz: [f64; N],
    /// Equality rows in the transformed space, column `k` = `L⁻¹ a_eq[k]`
    /// (`n × me`), and their Gram matrix (lower triangle).
    xt: [[f64; ME]; N],
    ge: [[f64; ME]; ME],
    gu: [[f64; ME]; ME],
    te: [f64; ME],
    /// Primal point and `u = Lᵀ x`.
    x: [f64; N],
    u: [f64; N],
    /// Membership flags.
    row_in: [u8; MI],
    bnd_in: [u8; N],
    /// Multipliers in the caller's convention (see [`Workspace::y_rows`]).
    y_eq: [f64; ME],
    y_in: [f64; MI],
    y_b: [f64; N],
    /// Inequalities of the last optimal working set (warm start).
    warm: [Constraint; N],
    n_warm: usize,
}

impl<const N: usize, const ME: usize, const MI: usize> Default for Workspace<N, ME, MI> {
    fn default() -> Self {
        Self::new()
    }
}

/// Where a row of the working set comes from, oriented as `nᵀx ≤ d`.
#[derive(Clone, Copy)]
enum Source {
    /// Dense row `a` times `sign`.
    Dense(usize, f64, Kind),
    /// `sign · e_j`.
    Unit(usize, f64),
}

#[derive(Clone, Copy)]
enum Kind {
    Eq,
    Row,
}

fn sign_of(side: Side) -> f64 {
    match side {
        Side::Lower => -1.0,
        Side::Upper | Side::Both => 1.0,
    }
}

/// Worst-case floating-point operations (multiplications, additions,
/// divisions and square roots, each counted once) of one solve with `n`
/// variables, `me` equality rows, `mi` general rows and the iteration cap
/// `max_iter`, every working set bounded by `n` rows:
///
/// - setup: input check `n² + (me + mi)·n`; Cholesky `n³/3 + 2n²`;
///   `v = L⁻¹f` `n²`; equalities in one batch `me·n² + me²·n + me³/3 +
///   2·me·n`, plus, if one is dependent, one append each `me·(5n² + 10n)`;
///   fixed rows/bounds and warm-start rows (at most `mi + 2n`), a row
///   solve and an append each `6n² + 12n`;
/// - per iteration (the dearest branch sequence: multiplier solve, full
///   step, violation check, a row entering, a refinement, a removal, or a
///   dual step with its certificate check and a forced append):
///   `30n² + 2·mi·n + 24n + 6·mi`;
/// - final refinements and checks: `28n² + 2·(me + mi + n)·n`.
///
/// The bound is what a tick must budget for; typical solves cost a small
/// fraction of it (a warm-started controller solve does the setup and no
/// iteration at all).
pub const fn worst_case_flops(n: usize, me: usize, mi: usize, max_iter: u32) -> u64 {
    let (n, me, mi, it) = (n as u64, me as u64, mi as u64, max_iter as u64);
    let check = n * n + (me + mi) * n;
    let chol = n * n * n / 3 + 2 * n * n;
    let v = n * n;
    let eq = me * n * n + me * me * n + me * me * me / 3 + 2 * me * n + me * (5 * n * n + 10 * n);
    let rows = (mi + 2 * n) * (6 * n * n + 12 * n);
    let setup = check + chol + v + eq + rows;
    let iter = 30 * n * n + 2 * mi * n + 24 * n + 6 * mi;
    let fin = 28 * n * n + 2 * (me + mi + n) * n;
    setup + it * iter + fin
}

impl<const N: usize, const ME: usize, const MI: usize> Workspace<N, ME, MI> {
    /// An empty workspace (no warm start).
    pub const fn new() -> Self {
        Self {
            n: 0,
            me: 0,
            mi: 0,
            r: [[0.0; N]; N],
            l: [[0.0; N]; N],
            inv_diag: [0.0; N],
            v: [0.0; N],
            q: 0,
            wid: [Constraint::Eq(0); N],
            mstart: [0; N],
            m: [[0.0; N]; N],
            ld: [[0.0; N]; N],
            dd: [0.0; N],
            dbar: [0.0; N],
            lam: [0.0; N],
            lam_star: [0.0; N],
            pk: [0.0; N],
            pstart: 0,
            pid: Constraint::Eq(0),
            pdbar: 0.0,
            plam: 0.0,
            g: [0.0; N],
            t: [0.0; N],
            pz: [0.0; N],
            xt: [[0.0; ME]; N],
            ge: [[0.0; ME]; ME],
            gu: [[0.0; ME]; ME],
            te: [0.0; ME],
            x: [0.0; N],
            u: [0.0; N],
            row_in: [OUT; MI],
            bnd_in: [OUT; N],
            y_eq: [0.0; ME],
            y_in: [0.0; MI],
            y_b: [0.0; N],
            warm: [Constraint::Eq(0); N],
            n_warm: 0,
        }
    }

    /// Forgets the working set kept for the next solve (the next solve is
    /// cold).
    pub fn clear_warm_start(&mut self) {
        self.n_warm = 0;
    }

    /// The solution `x` of the last solve (`n` entries).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n.min(N)]
    }

    /// Multipliers of the equality rows (`me` entries), with the KKT
    /// convention `H x + f + A_eqᵀ y_eq + Aᵀ y_rows + y_bounds = 0`.
    pub fn y_eq(&self) -> &[f64] {
        &self.y_eq[..self.me.min(ME)]
    }

    /// Multipliers of the general rows (`mi` entries): `> 0` where the upper
    /// side is active, `< 0` where the lower side is, `0` where inactive.
    pub fn y_rows(&self) -> &[f64] {
        &self.y_in[..self.mi.min(MI)]
    }

    /// Multipliers of the bounds (`n` entries), signed as [`Self::y_rows`].
    pub fn y_bounds(&self) -> &[f64] {
        &self.y_b[..self.n.min(N)]
    }

    /// The final working set of the last solve (equalities included, in the
    /// order they entered).
    pub fn active_set(&self) -> &[Constraint] {
        &self.wid[..self.q.min(N)]
    }

    /// Solves `p` with `settings`. Never panics and never allocates; the
    /// vectors of the solution are read with [`Self::x`], [`Self::y_eq`],
    /// [`Self::y_rows`], [`Self::y_bounds`] and [`Self::active_set`].
    pub fn solve(&mut self, p: &Problem<N, ME, MI>, settings: &Settings) -> Solution {
        let mut sol = Solution {
            status: Status::Optimal,
            iterations: 0,
            objective: f64::NAN,
            active: 0,
        };
        self.q = 0;
        if let Err(e) = settings.validate() {
            self.n = 0;
            self.me = 0;
            self.mi = 0;
            sol.status = Status::InvalidSettings(e);
            return sol;
        }
        if let Err(e) = check_input(p) {
            self.n = 0;
            self.me = 0;
            self.mi = 0;
            self.n_warm = 0;
            sol.status = Status::InvalidInput(e);
            return sol;
        }
        let (n, me, mi) = (p.n, p.me, p.mi);
        self.n = n;
        self.me = me;
        self.mi = mi;
        self.x[..n].fill(0.0);
        self.y_eq[..me].fill(0.0);
        self.y_in[..mi].fill(0.0);
        self.y_b[..n].fill(0.0);
        self.row_in[..mi].fill(OUT);
        self.bnd_in[..n].fill(OUT);
        if !settings.warm_start {
            self.n_warm = 0;
        }
        let status = self.run(p, settings, &mut sol.iterations);
        sol.status = status;
        sol.active = self.q;
        if matches!(
            status,
            Status::Optimal | Status::IterationLimit | Status::Cycling
        ) && n > 0
        {
            // ½‖u‖² + vᵀu = ½xᵀHx + fᵀx, in 3n flops (u = Lᵀx is kept
            // with x, through refinement too).
            sol.objective = self.objective_u();
        } else if n == 0 && status == Status::Optimal {
            sol.objective = 0.0;
        }
        // Keep the inequalities of an optimal working set for the next solve.
        self.n_warm = 0;
        if status == Status::Optimal {
            for i in 0..self.q {
                if let c @ (Constraint::Row(_, Side::Upper | Side::Lower)
                | Constraint::Bound(_, Side::Upper | Side::Lower)) = self.wid[i]
                {
                    self.warm[self.n_warm] = c;
                    self.n_warm += 1;
                }
            }
        }
        sol
    }

    /// The solve proper; sizes and data are valid here.
    fn run(&mut self, p: &Problem<N, ME, MI>, s: &Settings, iters: &mut u32) -> Status {
        let (n, me, mi) = (p.n, p.me, p.mi);
        // Empty or contradictory sides.
        for i in 0..mi {
            let (lo, hi) = (p.l[i], p.u[i]);
            if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                return Status::Infeasible;
            }
        }
        for j in 0..n {
            let (lo, hi) = (p.lb[j], p.ub[j]);
            if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                return Status::Infeasible;
            }
        }
        if n == 0 {
            // Only constant constraints remain: rows are 0 ≤ ..., b_eq = 0.
            for i in 0..me {
                if p.b_eq[i].abs() > s.primal_tol {
                    return Status::Infeasible;
                }
            }
            for i in 0..mi {
                if p.l[i] > s.primal_tol || p.u[i] < -s.primal_tol {
                    return Status::Infeasible;
                }
            }
            return Status::Optimal;
        }
        if let Err(row) = cholesky(
            &p.h,
            n,
            s.pd_tol,
            &mut self.r,
            &mut self.l,
            &mut self.inv_diag,
        ) {
            return Status::NotPositiveDefinite { row };
        }
        self.v[..n].copy_from_slice(&p.f[..n]);
        forward(&self.r, &self.inv_diag, n, 0, &mut self.v);

        // Equalities, always in the working set; dependent ones are checked
        // for consistency once the independent ones hold.
        let redundant = self.push_equalities(p, s);
        // Fixed rows and bounds (l == u) are equalities too.
        for i in 0..mi {
            if p.l[i] == p.u[i] {
                self.push(p, Constraint::Row(i as u32, Side::Both), s);
            }
        }
        for j in 0..n {
            if p.lb[j] == p.ub[j] {
                self.push(p, Constraint::Bound(j as u32, Side::Both), s);
            }
        }
        // Warm start: the inequalities of the previous optimal working set.
        for w in 0..self.n_warm.min(N) {
            let c = self.warm[w];
            let ok = match c {
                Constraint::Row(i, side) => {
                    let i = i as usize;
                    i < mi
                        && self.row_in[i] == OUT
                        && match side {
                            Side::Upper => p.u[i].is_finite(),
                            Side::Lower => p.l[i].is_finite(),
                            Side::Both => false,
                        }
                }
                Constraint::Bound(j, side) => {
                    let j = j as usize;
                    j < n
                        && self.bnd_in[j] == OUT
                        && match side {
                            Side::Upper => p.ub[j].is_finite(),
                            Side::Lower => p.lb[j].is_finite(),
                            Side::Both => false,
                        }
                }
                Constraint::Eq(_) => false,
            };
            if ok {
                self.push(p, c, s);
            }
        }
        self.lam[..self.q].fill(0.0);

        let stall_limit = s.max_stall as usize + n;
        let mut stall = 0usize;
        let mut pending = false;
        let mut refined_mode = false;
        let mut any_aside = false;
        let mut residual: f64;
        let mut best_obj = f64::NEG_INFINITY;
        let mut no_rise = 0u32;
        loop {
            if pending {
                if self.try_append(s) {
                    let q = self.q - 1;
                    self.lam[q] = self.plam;
                    pending = false;
                    continue;
                }
                // Dependent: pure dual step along p = (-G⁻¹ M_W m_k, 1);
                // the primal point does not move.
                if *iters >= s.max_iter {
                    self.primal();
                    return Status::IterationLimit;
                }
                *iters += 1;
                self.null_direction();
                let mut alpha = f64::INFINITY;
                let mut block = usize::MAX;
                for i in 0..self.q {
                    let pi = self.t[i];
                    if is_inequality(self.wid[i]) && pi < 0.0 {
                        let a = self.lam[i] / -pi;
                        if a < alpha {
                            alpha = a;
                            block = i;
                        }
                    }
                }
                if block == usize::MAX {
                    // A certificate of infeasibility, if the dependence is
                    // real: the combination y = (t, 1) of the rows must
                    // vanish in the original data. If it does not, the row
                    // only looked dependent through an ill-conditioned H:
                    // take it into the working set after all.
                    if self.q < n && !self.farkas_rows_vanish(p) {
                        let loose = Settings {
                            dependence_tol: f64::MIN_POSITIVE,
                            ..*s
                        };
                        if self.try_append(&loose) {
                            let q = self.q - 1;
                            self.lam[q] = self.plam;
                            pending = false;
                            continue;
                        }
                    }
                    // The rows cancel: the right-hand sides decide. If they
                    // leave a gap, no point satisfies W and k together
                    // (Farkas). If the gap is rounding, k holds wherever W
                    // does: set it aside for this solve (the final check
                    // still looks at it) and refine from now on.
                    let (gap, scale) = self.farkas_gap(p);
                    if gap < -CERT_TOL * scale {
                        return Status::Infeasible;
                    }
                    self.set_flag(self.pid, ASIDE);
                    any_aside = true;
                    if !refined_mode {
                        refined_mode = true;
                        self.refine(p);
                    }
                    pending = false;
                    continue;
                }
                for i in 0..self.q {
                    self.lam[i] += alpha * self.t[i];
                }
                self.plam += alpha;
                if alpha > 0.0 {
                    stall = 0;
                } else {
                    stall += 1;
                }
                self.remove(block);
                if stall > stall_limit {
                    self.primal();
                    return Status::Cycling;
                }
                continue;
            }

            self.solve_lam_star();
            // Blocking multiplier on the way from lam to lam_star.
            let mut alpha = f64::INFINITY;
            let mut block = usize::MAX;
            for i in 0..self.q {
                let ls = self.lam_star[i];
                if ls < -s.dual_tol && is_inequality(self.wid[i]) {
                    let li = self.lam[i].max(0.0);
                    let a = li / (li - ls);
                    if a < alpha {
                        alpha = a;
                        block = i;
                    }
                }
            }
            if block != usize::MAX {
                if *iters >= s.max_iter {
                    self.primal();
                    return Status::IterationLimit;
                }
                *iters += 1;
                for i in 0..self.q {
                    self.lam[i] += alpha * (self.lam_star[i] - self.lam[i]);
                }
                if alpha > 0.0 {
                    stall = 0;
                } else {
                    stall += 1;
                }
                self.remove(block);
                if stall > stall_limit {
                    self.primal();
                    return Status::Cycling;
                }
                continue;
            }
            // Full step: lam_star is dual feasible.
            self.lam[..self.q].copy_from_slice(&self.lam_star[..self.q]);
            stall = 0;
            self.primal();
            if refined_mode {
                self.refine(p);
            }
            // The objective rises strictly from full step to full step in
            // exact arithmetic; when it falls, or twice fails to rise (a
            // violation that is rounding error of the active constraints,
            // e.g. a duplicated row), rounding drives the iteration: refine
            // every primal point from then on.
            let obj = self.objective_u();
            let fell = obj < best_obj - PROGRESS * (1.0 + best_obj.abs());
            if obj > best_obj {
                best_obj = obj;
                no_rise = 0;
            } else {
                no_rise += 1;
            }
            if !refined_mode && (fell || no_rise >= 2) {
                refined_mode = true;
                self.refine(p);
            }
            let Some(k) = self.most_violated(p, s) else {
                // A candidate optimum: unless its working set already holds
                // to well within the tolerance, refine it and look again.
                residual = self.active_residual(p);
                if !refined_mode && (s.refine || residual > REFINE_BELOW * s.primal_tol) {
                    self.refine(p);
                    refined_mode = true;
                    if self.most_violated(p, s).is_some() {
                        continue;
                    }
                    residual = self.active_residual(p);
                }
                break;
            };
            if *iters >= s.max_iter {
                return Status::IterationLimit;
            }
            *iters += 1;
            self.load(p, k);
            self.plam = 0.0;
            pending = true;
        }
        let mut refined = refined_mode;
        // A badly conditioned working set may need more than one step; a
        // point whose working set still fails the tolerance is no optimum.
        // (`residual` and the violation check are those of the point the
        // loop ended on; only a further step calls for them again.)
        let mut moved = false;
        for _ in 0..2 {
            if residual <= REFINE_BELOW * s.primal_tol {
                break;
            }
            self.refine(p);
            refined = true;
            moved = true;
            residual = self.active_residual(p);
        }
        if residual > s.primal_tol || (moved && self.most_violated(p, s).is_some()) {
            return Status::NumericalFailure;
        }
        if any_aside && self.aside_violated(p, s) {
            return Status::NumericalFailure;
        }
        if redundant {
            // Dependent equalities hold wherever the independent ones do,
            // unless they are inconsistent with them (judged on a refined
            // point: the rounding error of x is no evidence).
            for i in 0..me {
                let mut r = dot(&p.a_eq[i][..n], &self.x[..n]) - p.b_eq[i];
                let tol = s.primal_tol * (1.0 + p.b_eq[i].abs());
                if r.abs() > tol && !refined {
                    self.refine(p);
                    refined = true;
                    r = dot(&p.a_eq[i][..n], &self.x[..n]) - p.b_eq[i];
                }
                if r.abs() > tol {
                    return Status::Infeasible;
                }
            }
        }
        let finite = self.x[..n].iter().all(|v| v.is_finite())
            && self.lam[..self.q].iter().all(|v| v.is_finite());
        if !finite {
            return Status::NumericalFailure;
        }
        self.export();
        Status::Optimal
    }

    /// Appends the equality rows in one batch: `X = L⁻¹ A_eqᵀ` as one
    /// triangular solve with `me` right-hand sides, their Gram matrix
    /// `XᵀX` and `d̄` at once, then one append per row with its Gram column
    /// looked up. Returns whether some row was dependent (skipped).
    fn push_equalities(&mut self, p: &Problem<N, ME, MI>, s: &Settings) -> bool {
        let (n, me) = (self.n, p.me);
        if me == 0 {
            return false;
        }
        for i in 0..n {
            for k in 0..me {
                self.xt[i][k] = p.a_eq[k][i];
            }
        }
        for j in 0..n {
            let (done, rest) = self.xt.split_at_mut(j + 1);
            let xj = &mut done[j][..me];
            let inv = self.inv_diag[j];
            for v in xj.iter_mut() {
                *v *= inv;
            }
            let rj = &self.r[j];
            for (off, xi) in rest.iter_mut().take(n - j - 1).enumerate() {
                axpy(-rj[j + 1 + off], xj, &mut xi[..me]);
            }
        }
        // Gram (lower triangle) and d̄ = b + Xᵀ v.
        for k in 0..me {
            self.ge[k][..=k].fill(0.0);
            self.te[k] = p.b_eq[k];
        }
        for i in 0..n {
            let xi = &self.xt[i][..me];
            for (k, &xik) in xi.iter().enumerate() {
                axpy(xik, &xi[..=k], &mut self.ge[k][..=k]);
            }
            axpy(self.v[i], xi, &mut self.te[..me]);
        }
        if me <= n && self.q == 0 && self.factor_equalities() {
            return false;
        }
        // Some row is (nearly) dependent: append one by one, skipping the
        // dependent ones.
        let mut redundant = false;
        for k in 0..me {
            for i in 0..n {
                self.pk[i] = self.xt[i][k];
            }
            self.pstart = 0;
            self.pid = Constraint::Eq(k as u32);
            self.pdbar = self.te[k];
            self.plam = 0.0;
            for w in 0..self.q {
                let e = match self.wid[w] {
                    Constraint::Eq(e) => e as usize,
                    _ => 0,
                };
                self.g[w] = self.ge[k][e];
            }
            if !self.append_with_column(s) {
                redundant = true;
            }
        }
        redundant
    }

    /// Factors the equality Gram matrix at once (right-looking `L D Lᵀ` on
    /// its upper triangle, every inner loop an `axpy`) and makes the
    /// equalities the working set. Returns `false`, leaving the working set
    /// empty, when a pivot shows a (nearly) dependent row.
    fn factor_equalities(&mut self) -> bool {
        let (n, me) = (self.n, self.me);
        for k in 0..me {
            for j in k..me {
                self.gu[k][j] = self.ge[j][k];
            }
        }
        for k in 0..me {
            let dk = self.gu[k][k];
            if dk.is_nan() || dk <= NEAR_DEPENDENT * self.ge[k][k] {
                return false;
            }
            let (done, rest) = self.gu.split_at_mut(k + 1);
            let uk = &done[k];
            for (off, ui) in rest.iter_mut().take(me - k - 1).enumerate() {
                let i = k + 1 + off;
                axpy(-uk[i] / dk, &uk[i..me], &mut ui[i..me]);
            }
        }
        for k in 0..me {
            for i in 0..n {
                self.m[k][i] = self.xt[i][k];
            }
            for j in 0..k {
                self.ld[k][j] = self.gu[j][k] / self.gu[j][j];
            }
            self.ld[k][k] = 1.0;
            self.dd[k] = self.gu[k][k];
            self.mstart[k] = 0;
            self.wid[k] = Constraint::Eq(k as u32);
            self.dbar[k] = self.te[k];
            self.lam[k] = 0.0;
        }
        self.q = me;
        true
    }

    /// Loads constraint `c` into the pending slot and appends it to the
    /// working set if it is independent; returns whether it was appended.
    fn push(&mut self, p: &Problem<N, ME, MI>, c: Constraint, s: &Settings) -> bool {
        self.load(p, c);
        self.plam = 0.0;
        self.try_append(s)
    }

    /// Computes `m = L⁻¹ n` of constraint `c` into `pk` (with `pstart`) and
    /// `d̄ = d + mᵀ v` into `pdbar`.
    fn load(&mut self, p: &Problem<N, ME, MI>, c: Constraint) {
        let n = self.n;
        let (src, d) = match c {
            Constraint::Eq(i) => {
                let i = i as usize;
                (Source::Dense(i, 1.0, Kind::Eq), p.b_eq[i])
            }
            Constraint::Row(i, side) => {
                let i = i as usize;
                let d = match side {
                    Side::Lower => -p.l[i],
                    Side::Upper | Side::Both => p.u[i],
                };
                (Source::Dense(i, sign_of(side), Kind::Row), d)
            }
            Constraint::Bound(j, side) => {
                let j = j as usize;
                let d = match side {
                    Side::Lower => -p.lb[j],
                    Side::Upper | Side::Both => p.ub[j],
                };
                (Source::Unit(j, sign_of(side)), d)
            }
        };
        let start = match src {
            Source::Dense(i, sg, kind) => {
                let row = match kind {
                    Kind::Eq => &p.a_eq[i],
                    Kind::Row => &p.a[i],
                };
                for (o, a) in self.pk[..n].iter_mut().zip(&row[..n]) {
                    *o = sg * a;
                }
                0
            }
            Source::Unit(j, sg) => {
                self.pk[..n].fill(0.0);
                self.pk[j] = sg;
                j
            }
        };
        forward(&self.r, &self.inv_diag, n, start, &mut self.pk);
        self.pstart = start;
        self.pid = c;
        self.pdbar = d + dot(&self.pk[start..n], &self.v[start..n]);
    }

    /// Tries to append the pending row to the Gram factor. On success the
    /// constraint joins the working set (multiplier 0, caller may set it);
    /// on failure (dependent, or the set is full) `g` holds `L_G⁻¹ M_W m_k`.
    fn try_append(&mut self, s: &Settings) -> bool {
        let (n, q) = (self.n, self.q);
        let ps = self.pstart;
        for i in 0..q {
            let st = self.mstart[i].max(ps);
            self.g[i] = dot(&self.m[i][st..n], &self.pk[st..n]);
        }
        self.append_with_column(s)
    }

    /// [`Self::try_append`] with the Gram column `g = M_W m_k` given.
    fn append_with_column(&mut self, s: &Settings) -> bool {
        let (n, q) = (self.n, self.q);
        let ps = self.pstart;
        for i in 0..q {
            let y = self.g[i] - dot(&self.ld[i][..i], &self.g[..i]);
            self.g[i] = y;
        }
        let nrm2 = dot(&self.pk[ps..n], &self.pk[ps..n]);
        let mut piv = nrm2;
        for i in 0..q {
            piv -= self.g[i] * self.g[i] / self.dd[i];
        }
        if q > 0 && piv < NEAR_DEPENDENT * nrm2 {
            // The Schur complement cancelled: recompute it as the squared
            // norm of the projection z = m_k - M_Wᵀ G⁻¹ M_W m_k.
            self.null_direction();
            self.pz[..n].copy_from_slice(&self.pk[..n]);
            for i in 0..q {
                let st = self.mstart[i];
                axpy(self.t[i], &self.m[i][st..n], &mut self.pz[st..n]);
            }
            piv = dot(&self.pz[..n], &self.pz[..n]);
        }
        if q >= n || piv.is_nan() || piv <= s.dependence_tol * nrm2 {
            return false;
        }
        for i in 0..q {
            self.ld[q][i] = self.g[i] / self.dd[i];
        }
        self.ld[q][q] = 1.0;
        self.dd[q] = piv;
        self.m[q][..n].copy_from_slice(&self.pk[..n]);
        self.mstart[q] = ps;
        self.wid[q] = self.pid;
        self.dbar[q] = self.pdbar;
        self.lam[q] = 0.0;
        self.set_flag(self.pid, IN);
        self.q = q + 1;
        true
    }

    fn set_flag(&mut self, c: Constraint, f: u8) {
        match c {
            Constraint::Eq(_) => {}
            Constraint::Row(i, _) => {
                if let Some(r) = self.row_in.get_mut(i as usize) {
                    *r = f;
                }
            }
            Constraint::Bound(j, _) => {
                if let Some(b) = self.bnd_in.get_mut(j as usize) {
                    *b = f;
                }
            }
        }
    }

    /// `t = -G⁻¹ M_W m_k` from `g = L_G⁻¹ M_W m_k` (after a failed append).
    fn null_direction(&mut self) {
        let q = self.q;
        for i in 0..q {
            self.t[i] = -self.g[i] / self.dd[i];
        }
        for i in (0..q).rev() {
            let ti = self.t[i];
            axpy(-ti, &self.ld[i][..i], &mut self.t[..i]);
        }
    }

    /// `lam_star = -G⁻¹ d̄` on the working set.
    fn solve_lam_star(&mut self) {
        let q = self.q;
        for i in 0..q {
            let z = -self.dbar[i] - dot(&self.ld[i][..i], &self.lam_star[..i]);
            self.lam_star[i] = z;
        }
        for i in 0..q {
            self.lam_star[i] /= self.dd[i];
        }
        for i in (0..q).rev() {
            let zi = self.lam_star[i];
            axpy(-zi, &self.ld[i][..i], &mut self.lam_star[..i]);
        }
    }

    /// The objective `½‖u‖² + vᵀu` at the current `u` (equal to
    /// `½xᵀHx + fᵀx`).
    fn objective_u(&self) -> f64 {
        let n = self.n;
        let mut acc = 0.0;
        for (ui, vi) in self.u[..n].iter().zip(&self.v[..n]) {
            acc += ui * (0.5 * ui + vi);
        }
        acc
    }

    /// `u = -v - M_Wᵀ lam`, `x = L⁻ᵀ u`.
    fn primal(&mut self) {
        let n = self.n;
        for (ui, vi) in self.u[..n].iter_mut().zip(&self.v[..n]) {
            *ui = -vi;
        }
        for i in 0..self.q {
            let st = self.mstart[i];
            axpy(-self.lam[i], &self.m[i][st..n], &mut self.u[st..n]);
        }
        self.x[..n].copy_from_slice(&self.u[..n]);
        backward(&self.l, &self.inv_diag, n, &mut self.x);
    }

    /// The most violated constraint side outside the working set, if any
    /// is violated beyond the tolerance.
    fn most_violated(&self, p: &Problem<N, ME, MI>, s: &Settings) -> Option<Constraint> {
        let n = self.n;
        let x = &self.x[..n];
        let mut best = 0.0;
        let mut pick = None;
        for i in 0..p.mi {
            if self.row_in[i] != OUT {
                continue;
            }
            let (lo, hi) = (p.l[i], p.u[i]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
            }
            let val = dot(&p.a[i][..n], x);
            let vu = val - hi;
            if vu > s.primal_tol * (1.0 + hi.abs()) && vu > best {
                best = vu;
                pick = Some(Constraint::Row(i as u32, Side::Upper));
            }
            let vl = lo - val;
            if vl > s.primal_tol * (1.0 + lo.abs()) && vl > best {
                best = vl;
                pick = Some(Constraint::Row(i as u32, Side::Lower));
            }
        }
        for (j, &xj) in x.iter().enumerate() {
            if self.bnd_in[j] != OUT {
                continue;
            }
            let (lo, hi) = (p.lb[j], p.ub[j]);
            let vu = xj - hi;
            if vu > s.primal_tol * (1.0 + hi.abs()) && vu > best {
                best = vu;
                pick = Some(Constraint::Bound(j as u32, Side::Upper));
            }
            let vl = lo - xj;
            if vl > s.primal_tol * (1.0 + lo.abs()) && vl > best {
                best = vl;
                pick = Some(Constraint::Bound(j as u32, Side::Lower));
            }
        }
        pick
    }

    /// Violation of constraint side `c` at `x` beyond the tolerance (`> 0`
    /// when violated), in the original data.
    fn violation(&self, p: &Problem<N, ME, MI>, c: Constraint, s: &Settings) -> f64 {
        let n = self.n;
        let (val, d, sg) = match c {
            Constraint::Eq(i) => {
                let i = i as usize;
                let r = dot(&p.a_eq[i][..n], &self.x[..n]) - p.b_eq[i];
                return r.abs() - s.primal_tol * (1.0 + p.b_eq[i].abs());
            }
            Constraint::Row(i, side) => {
                let i = i as usize;
                let ax = dot(&p.a[i][..n], &self.x[..n]);
                match side {
                    Side::Lower => (ax, p.l[i], -1.0),
                    Side::Upper | Side::Both => (ax, p.u[i], 1.0),
                }
            }
            Constraint::Bound(j, side) => {
                let j = j as usize;
                match side {
                    Side::Lower => (self.x[j], p.lb[j], -1.0),
                    Side::Upper | Side::Both => (self.x[j], p.ub[j], 1.0),
                }
            }
        };
        sg * (val - d) - s.primal_tol * (1.0 + d.abs())
    }

    /// Whether `n_k + Σ t_w n_w` (pending row `k`, working-set rows `w`
    /// weighted by the null direction `t`, all oriented) vanishes relative
    /// to the size of its terms, in the original data.
    fn farkas_rows_vanish(&mut self, p: &Problem<N, ME, MI>) -> bool {
        let n = self.n;
        self.pz[..n].fill(0.0);
        let mut scale = 0.0f64;
        for w in 0..=self.q {
            let (c, y) = if w < self.q {
                (self.wid[w], self.t[w])
            } else {
                (self.pid, 1.0)
            };
            match c {
                Constraint::Eq(i) => {
                    let row = &p.a_eq[i as usize][..n];
                    axpy(y, row, &mut self.pz[..n]);
                    scale = scale.max(y.abs() * row.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                }
                Constraint::Row(i, side) => {
                    let row = &p.a[i as usize][..n];
                    axpy(y * sign_of(side), row, &mut self.pz[..n]);
                    scale = scale.max(y.abs() * row.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                }
                Constraint::Bound(j, side) => {
                    if let Some(z) = self.pz.get_mut(j as usize) {
                        *z += y * sign_of(side);
                    }
                    scale = scale.max(y.abs());
                }
            }
        }
        let resid = self.pz[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        resid <= FARKAS_TOL * scale
    }

    /// The gap `d_k + Σ t_w d_w` of the certificate's right-hand sides (in
    /// the original data) and the size of its terms (at least 1).
    fn farkas_gap(&self, p: &Problem<N, ME, MI>) -> (f64, f64) {
        let side = |c: Constraint| -> f64 {
            match c {
                Constraint::Eq(i) => p.b_eq[i as usize],
                Constraint::Row(i, Side::Lower) => -p.l[i as usize],
                Constraint::Row(i, _) => p.u[i as usize],
                Constraint::Bound(j, Side::Lower) => -p.lb[j as usize],
                Constraint::Bound(j, _) => p.ub[j as usize],
            }
        };
        let dk = side(self.pid);
        let (mut gap, mut scale) = (dk, 1.0 + dk.abs());
        for w in 0..self.q {
            let d = side(self.wid[w]);
            gap += self.t[w] * d;
            scale += (self.t[w] * d).abs();
        }
        (gap, scale)
    }

    /// Whether a constraint set aside is violated by more than a hundred
    /// times the tolerance at the final point.
    fn aside_violated(&self, p: &Problem<N, ME, MI>, s: &Settings) -> bool {
        let loose = Settings {
            primal_tol: (100.0 * s.primal_tol).min(0.5),
            ..*s
        };
        for i in 0..p.mi {
            if self.row_in[i] == ASIDE {
                for side in [Side::Upper, Side::Lower] {
                    if self.violation(p, Constraint::Row(i as u32, side), &loose) > 0.0 {
                        return true;
                    }
                }
            }
        }
        for j in 0..p.n {
            if self.bnd_in[j] == ASIDE {
                for side in [Side::Upper, Side::Lower] {
                    if self.violation(p, Constraint::Bound(j as u32, side), &loose) > 0.0 {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Largest residual `|nᵀx - d| / (1 + |d|)` of the working set, in the
    /// original data.
    fn active_residual(&self, p: &Problem<N, ME, MI>) -> f64 {
        let n = self.n;
        let mut worst = 0.0f64;
        for w in 0..self.q {
            let (val, d) = match self.wid[w] {
                Constraint::Eq(i) => {
                    let i = i as usize;
                    (dot(&p.a_eq[i][..n], &self.x[..n]), p.b_eq[i])
                }
                Constraint::Row(i, side) => {
                    let i = i as usize;
                    let ax = dot(&p.a[i][..n], &self.x[..n]);
                    match side {
                        Side::Lower => (ax, p.l[i]),
                        Side::Upper | Side::Both => (ax, p.u[i]),
                    }
                }
                Constraint::Bound(j, side) => {
                    let j = j as usize;
                    match side {
                        Side::Lower => (self.x[j], p.lb[j]),
                        Side::Upper | Side::Both => (self.x[j], p.ub[j]),
                    }
                }
            };
            worst = worst.max((val - d).abs() / (1.0 + d.abs()));
        }
        // NaN compares false everywhere: report it as large.
        if worst.is_nan() { f64::INFINITY } else { worst }
    }

    /// Removes working-set entry `j`: a rank-one update of the trailing
    /// block of the Gram factor, then the storage shifts up by one.
    fn remove(&mut self, j: usize) {
        let q = self.q;
        if j >= q {
            return;
        }
        let c = self.wid[j];
        // Rank-one update L33 D3 L33ᵀ + d_j l32 l32ᵀ (Gill-Golub-Murray-
        // Saunders, method C1); `t` holds l32 as it is transformed.
        let mut alpha = self.dd[j];
        for r in j + 1..q {
            self.t[r] = self.ld[r][j];
        }
        for r in j + 1..q {
            let pr = self.t[r];
            let dr = self.dd[r];
            let dn = dr + alpha * pr * pr;
            let beta = pr * alpha / dn;
            alpha = dr * alpha / dn;
            self.dd[r] = dn;
            for s in r + 1..q {
                self.t[s] -= pr * self.ld[s][r];
                self.ld[s][r] += beta * self.t[s];
            }
        }
        // Shift rows j+1.. up and drop column j.
        for r in j + 1..q {
            let (lo, hi) = self.ld.split_at_mut(r);
            let dst = &mut lo[r - 1];
            let src = &hi[0];
            dst[..j].copy_from_slice(&src[..j]);
            dst[j..r - 1].copy_from_slice(&src[j + 1..r]);
            dst[r - 1] = 1.0;
        }
        self.m.copy_within(j + 1..q, j);
        self.mstart.copy_within(j + 1..q, j);
        self.wid.copy_within(j + 1..q, j);
        self.dd.copy_within(j + 1..q, j);
        self.dbar.copy_within(j + 1..q, j);
        self.lam.copy_within(j + 1..q, j);
        self.lam_star.copy_within(j + 1..q, j);
        self.q = q - 1;
        self.set_flag(c, OUT);
    }

    /// One step of iterative refinement of the KKT system of the final
    /// working set, in the original space.
    fn refine(&mut self, p: &Problem<N, ME, MI>) {
        let (n, q) = (self.n, self.q);
        // t = -(H x + f + N_Wᵀ lam)  (stationarity residual).
        // t = -f - H x from the lower triangle: row i gives H[i][..i]·x[..i]
        // to t[i] and x[i]·H[i][..i] to t[..i].
        for (ti, fi) in self.t[..n].iter_mut().zip(&p.f[..n]) {
            *ti = -fi;
        }
        for i in 0..n {
            let row = &p.h[i];
            let xi = self.x[i];
            self.t[i] -= dot(&row[..i], &self.x[..i]) + row[i] * xi;
            axpy(-xi, &row[..i], &mut self.t[..i]);
        }
        for w in 0..q {
            let lam = self.lam[w];
            match self.wid[w] {
                Constraint::Eq(i) => axpy(-lam, &p.a_eq[i as usize][..n], &mut self.t[..n]),
                Constraint::Row(i, side) => axpy(
                    -lam * sign_of(side),
                    &p.a[i as usize][..n],
                    &mut self.t[..n],
                ),
                Constraint::Bound(j, side) => {
                    if let Some(tj) = self.t.get_mut(j as usize) {
                        *tj -= lam * sign_of(side);
                    }
                }
            }
        }
        // w = L⁻¹ t (kept in t); rhs_i = m_i·w - (d_i - n_iᵀx) into g, the
        // primal residual taken from the original data.
        forward(&self.r, &self.inv_diag, n, 0, &mut self.t);
        for w in 0..q {
            let st = self.mstart[w];
            let mw = dot(&self.m[w][st..n], &self.t[st..n]);
            let rp = match self.wid[w] {
                Constraint::Eq(i) => {
                    let i = i as usize;
                    p.b_eq[i] - dot(&p.a_eq[i][..n], &self.x[..n])
                }
                Constraint::Row(i, side) => {
                    let i = i as usize;
                    let ax = dot(&p.a[i][..n], &self.x[..n]);
                    match side {
                        Side::Lower => ax - p.l[i],
                        Side::Upper | Side::Both => p.u[i] - ax,
                    }
                }
                Constraint::Bound(j, side) => {
                    let j = j as usize;
                    match side {
                        Side::Lower => self.x[j] - p.lb[j],
                        Side::Upper | Side::Both => p.ub[j] - self.x[j],
                    }
                }
            };
            self.g[w] = mw - rp;
        }
        // Δλ = G⁻¹ g (in g).
        for i in 0..q {
            let z = self.g[i] - dot(&self.ld[i][..i], &self.g[..i]);
            self.g[i] = z;
        }
        for i in 0..q {
            self.g[i] /= self.dd[i];
        }
        for i in (0..q).rev() {
            let zi = self.g[i];
            axpy(-zi, &self.ld[i][..i], &mut self.g[..i]);
        }
        // Δu = w - M_Wᵀ Δλ; u += Δu; x += L⁻ᵀ Δu.
        for w in 0..q {
            let st = self.mstart[w];
            axpy(-self.g[w], &self.m[w][st..n], &mut self.t[st..n]);
            self.lam[w] += self.g[w];
        }
        for (ui, di) in self.u[..n].iter_mut().zip(&self.t[..n]) {
            *ui += di;
        }
        backward(&self.l, &self.inv_diag, n, &mut self.t);
        for (xi, di) in self.x[..n].iter_mut().zip(&self.t[..n]) {
            *xi += di;
        }
    }

    /// Writes the multipliers in the caller's convention.
    fn export(&mut self) {
        for w in 0..self.q {
            let lam = self.lam[w];
            match self.wid[w] {
                Constraint::Eq(i) => {
                    if let Some(y) = self.y_eq.get_mut(i as usize) {
                        *y = lam;
                    }
                }
                Constraint::Row(i, side) => {
                    if let Some(y) = self.y_in.get_mut(i as usize) {
                        *y = signed(lam, side);
                    }
                }
                Constraint::Bound(j, side) => {
                    if let Some(y) = self.y_b.get_mut(j as usize) {
                        *y = signed(lam, side);
                    }
                }
            }
        }
    }
}

fn signed(lam: f64, side: Side) -> f64 {
    match side {
        Side::Upper => lam.max(0.0),
        Side::Lower => -lam.max(0.0),
        Side::Both => lam,
    }
}

fn is_inequality(c: Constraint) -> bool {
    matches!(
        c,
        Constraint::Row(_, Side::Upper | Side::Lower)
            | Constraint::Bound(_, Side::Upper | Side::Lower)
    )
}

/// Sizes within capacity; no NaN anywhere, no infinity in `H`, `f`, the rows
/// and `b_eq`.
fn check_input<const N: usize, const ME: usize, const MI: usize>(
    p: &Problem<N, ME, MI>,
) -> Result<(), InputError> {
    let too = |size, value, capacity| InputError::TooLarge {
        size,
        value,
        capacity,
    };
    if p.n > N {
        return Err(too(Size::Variables, p.n, N));
    }
    if p.me > ME {
        return Err(too(Size::Equalities, p.me, ME));
    }
    if p.mi > MI {
        return Err(too(Size::Rows, p.mi, MI));
    }
    let (n, me, mi) = (p.n, p.me, p.mi);
    // Fast path: `0·x` is 0 for finite x and NaN otherwise; a NaN side
    // makes `nan_free` false. Only a failure pays for the search below.
    let mut acc = 0.0;
    for i in 0..n {
        acc += zero_sum(&p.h[i][..=i]);
    }
    acc += zero_sum(&p.f[..n]);
    for row in p.a_eq.iter().take(me) {
        acc += zero_sum(&row[..n]);
    }
    acc += zero_sum(&p.b_eq[..me]);
    for row in p.a.iter().take(mi) {
        acc += zero_sum(&row[..n]);
    }
    let clean = acc == 0.0
        && nan_free(&p.l[..mi])
        && nan_free(&p.u[..mi])
        && nan_free(&p.lb[..n])
        && nan_free(&p.ub[..n]);
    if clean {
        return Ok(());
    }
    let bad = |field, row, col, value| InputError::NotFinite {
        field,
        row,
        col,
        value,
    };
    for i in 0..n {
        for j in 0..=i {
            let v = p.h[i][j];
            if !v.is_finite() {
                return Err(bad(Field::H, i, j, v));
            }
        }
        if !p.f[i].is_finite() {
            return Err(bad(Field::F, i, 0, p.f[i]));
        }
        if p.lb[i].is_nan() {
            return Err(bad(Field::Lb, i, 0, p.lb[i]));
        }
        if p.ub[i].is_nan() {
            return Err(bad(Field::Ub, i, 0, p.ub[i]));
        }
    }
    for i in 0..me {
        for j in 0..n {
            let v = p.a_eq[i][j];
            if !v.is_finite() {
                return Err(bad(Field::AEq, i, j, v));
            }
        }
        if !p.b_eq[i].is_finite() {
            return Err(bad(Field::BEq, i, 0, p.b_eq[i]));
        }
    }
    for i in 0..mi {
        for j in 0..n {
            let v = p.a[i][j];
            if !v.is_finite() {
                return Err(bad(Field::A, i, j, v));
            }
        }
        if p.l[i].is_nan() {
            return Err(bad(Field::L, i, 0, p.l[i]));
        }
        if p.u[i].is_nan() {
            return Err(bad(Field::U, i, 0, p.u[i]));
        }
    }
    Ok(())
}

/// `Σ 0·x` with four accumulators: 0 when every entry is finite, NaN
/// otherwise (`0·inf` is NaN).
fn zero_sum(a: &[f64]) -> f64 {
    let mut c = a.chunks_exact(4);
    let mut s = [0.0f64; 4];
    for x in &mut c {
        s[0] += x[0] * 0.0;
        s[1] += x[1] * 0.0;
        s[2] += x[2] * 0.0;
        s[3] += x[3] * 0.0;
    }
    let tail: f64 = c.remainder().iter().map(|x| x * 0.0).sum();
    s[0] + s[1] + s[2] + s[3] + tail
}

/// No NaN in `a`.
fn nan_free(a: &[f64]) -> bool {
    a.iter().fold(true, |ok, x| ok & !x.is_nan())
}
