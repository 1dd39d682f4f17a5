//! # Bounded-time dense QP solver (dual active set), without heap
//!
//! The controller solves, every millisecond, the inverse-kinematics QP of
//! \[P\] eq. 3 in the form of \[P\] eq. 4, and a second one with only the
//! static constraints when the activation buffer of \[P\] eq. 14 switches.
//! This module solves the general dense convex QP
//!
//! ```text
//!   minimise    ½ xᵀ H x + fᵀ x                 x ∈ ℝⁿ
//!   subject to  A_eq x = b_eq                   (me rows, always active)
//!               l ≤ A x ≤ u                     (mi two-sided general rows)
//!               lb ≤ x ≤ ub                     (simple bounds)
//! ```
//!
//! In LaTeX: $\min_x \tfrac12 x^\top H x + f^\top x$ s.t. $A_{eq} x = b_{eq}$,
//! $l \le A x \le u$, $l_b \le x \le u_b$, with $H \succ 0$ symmetric. In the
//! notation of \[P\] eq. 3: $x = \dot q$, $f = C^\top$, the equalities are
//! $J \dot q = \dot x$ and the general rows $A \dot q \le b$. Infinite entries
//! of `l`, `u`, `lb`, `ub` mean "no such side"; `l[i] == u[i]` (or
//! `lb[j] == ub[j]`) is an equality.
//!
//! ## Method
//! A dual active-set method in the style of DAQP (Arnström, Bemporad,
//! Axehill 2022) and Goldfarb–Idnani (1983): with `H = L Lᵀ` (Cholesky, once
//! per solve) and `u = Lᵀ x` the problem becomes the least-distance problem
//! `min ½‖u + v‖²`, `v = L⁻¹ f`, whose constraint rows are `m = L⁻¹ a`. The
//! solver walks the dual (a bound-constrained QP in the multipliers): it
//! starts from the equality-constrained minimiser, adds the most violated
//! constraint, and drops a constraint whose multiplier would become negative.
//! The working set's Gram matrix `M_W M_Wᵀ` is kept as `L D Lᵀ`: the
//! equality block is factored at once at the start (one triangular solve
//! with `me` right-hand sides, then a right-looking `L D Lᵀ`), and from then
//! on every change is a rank-one append or removal, never a
//! refactorisation. Rows `m` are computed only for constraints that enter
//! the working set (a bound costs a partial triangular solve); violation is
//! checked in the original space.
//!
//! A constraint that is linearly dependent on the working set triggers a
//! pure dual step (the primal point does not move). If no multiplier blocks
//! that step, the combination of rows found is checked in the original data:
//! if the rows cancel and the right-hand sides leave a gap, that is a
//! Farkas certificate and the status is [`Status::Infeasible`]; if the rows
//! do not cancel, the dependence was an artefact of an ill-conditioned `H`
//! and the constraint enters after all; if the gap is rounding, the
//! constraint holds wherever the working set does and is set aside (and
//! checked again at the end). The final point is refined (one step of
//! iterative refinement of the KKT system, in the original data) whenever
//! its working set is off by more than `primal_tol / 100`, and a point
//! that still fails its constraints is reported as
//! [`Status::NumericalFailure`], never as `Optimal`.
//!
//! ## Bounded time
//! [`Settings::max_iter`] caps the iterations (add, drop or dual step; default
//! [`Settings::DEFAULT_MAX_ITER`]); [`Settings::max_stall`] caps runs of
//! iterations that make no progress (returns [`Status::Cycling`]). The
//! worst-case floating-point operation count of one solve is
//! [`worst_case_flops`]`(n, me, mi, max_iter)`: a setup of
//! `O(n³ + me·n² + me²·n + (mi + n)·n²)` plus `max_iter` times the dearest
//! iteration, `30n² + 2·mi·n + 24n + 6·mi` flops, all with the working set
//! bounded by `n`. For the controller's sizes (18, 14, 10) that is about
//! 0.14 Mflop of setup and 10.6 kflop per iteration (5.4 Mflop at the
//! default cap of 500; a controller should set a cap that fits its tick,
//! e.g. 50 for about 0.7 Mflop). Typical solves are far cheaper: a
//! warm-started controller solve does the setup and no iteration. Nothing
//! allocates and nothing panics, on any input: bad sizes or non-finite data
//! return [`Status::InvalidInput`].
//!
//! ## Use
//! The caller owns a [`Problem`] (fixed-capacity arrays filled in place each
//! tick; only the lower triangle of `H` is read) and a [`Workspace`]. The
//! working set of the previous solve is tried first (warm start) unless
//! [`Settings::warm_start`] is false or [`Workspace::clear_warm_start`] is
//! called.
//!
//! ```
//! use walkmimic_core::qp::{Problem, Settings, Status, Workspace};
//! // min ½(x0² + x1²) - x0 - x1  s.t.  x0 + x1 = 1,  x0 ≤ 0.2
//! let mut p = Problem::<2, 1, 1>::new();
//! p.n = 2; p.me = 1; p.mi = 1;
//! p.h = [[1.0, 0.0], [0.0, 1.0]];
//! p.f = [-1.0, -1.0];
//! p.a_eq = [[1.0, 1.0]]; p.b_eq = [1.0];
//! p.a = [[1.0, 0.0]]; p.l = [f64::NEG_INFINITY]; p.u = [0.2];
//! let mut ws = Workspace::<2, 1, 1>::new();
//! let sol = ws.solve(&p, &Settings::default());
//! assert_eq!(sol.status, Status::Optimal);
//! assert!((ws.x()[0] - 0.2).abs() < 1e-12 && (ws.x()[1] - 0.8).abs() < 1e-12);
//! ```
mod linalg;
mod solver;

pub mod decode;

pub use solver::{Workspace, worst_case_flops};

/// A dense QP of at most `N` variables, `ME` equality rows and `MI` general
/// rows. Row-major, stride = capacity; only the leading `n`, `me`, `mi`
/// entries are read. Fill it in place every tick (no allocation, no copy).
#[derive(Clone, Debug)]
pub struct Problem<const N: usize, const ME: usize, const MI: usize> {
    /// Number of variables, `n ≤ N`.
    pub n: usize,
    /// Number of equality rows, `me ≤ ME`.
    pub me: usize,
    /// Number of general (two-sided) rows, `mi ≤ MI`.
    pub mi: usize,
    /// Hessian `H` (symmetric positive definite; the lower triangle is read).
    pub h: [[f64; N]; N],
    /// Linear cost `f`.
    pub f: [f64; N],
    /// Equality rows `A_eq`.
    pub a_eq: [[f64; N]; ME],
    /// Equality right-hand side `b_eq`.
    pub b_eq: [f64; ME],
    /// General rows `A`.
    pub a: [[f64; N]; MI],
    /// Lower sides `l` of the general rows (`-inf`: none).
    pub l: [f64; MI],
    /// Upper sides `u` of the general rows (`+inf`: none).
    pub u: [f64; MI],
    /// Lower bounds `lb` of `x` (`-inf`: none).
    pub lb: [f64; N],
    /// Upper bounds `ub` of `x` (`+inf`: none).
    pub ub: [f64; N],
}

impl<const N: usize, const ME: usize, const MI: usize> Problem<N, ME, MI> {
    /// An empty problem (all sizes zero, `H = 0`, no bounds).
    pub const fn new() -> Self {
        Self {
            n: 0,
            me: 0,
            mi: 0,
            h: [[0.0; N]; N],
            f: [0.0; N],
            a_eq: [[0.0; N]; ME],
            b_eq: [0.0; ME],
            a: [[0.0; N]; MI],
            l: [f64::NEG_INFINITY; MI],
            u: [f64::INFINITY; MI],
            lb: [f64::NEG_INFINITY; N],
            ub: [f64::INFINITY; N],
        }
    }

    /// Objective `½ xᵀ H x + fᵀ x` at `x` (the first `n` entries; uses the
    /// lower triangle of `H`).
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n.min(N).min(x.len());
        let mut quad = 0.0;
        let mut lin = 0.0;
        for i in 0..n {
            let row = &self.h[i];
            let off: f64 = row[..i].iter().zip(&x[..i]).map(|(h, xj)| h * xj).sum();
            quad += x[i] * (2.0 * off + row[i] * x[i]);
            lin += self.f[i] * x[i];
        }
        0.5 * quad + lin
    }
}

impl<const N: usize, const ME: usize, const MI: usize> Default for Problem<N, ME, MI> {
    fn default() -> Self {
        Self::new()
    }
}

/// Solver settings; every field has a documented default and
/// [`Settings::validate`] checks them (a solve with invalid settings returns
/// [`Status::InvalidSettings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Iteration cap (each add, drop or dual step is one iteration).
    /// Default [`Settings::DEFAULT_MAX_ITER`]; must be ≥ 1.
    pub max_iter: u32,
    /// Longest run of iterations without progress of the dual objective
    /// before [`Status::Cycling`] is returned, counted beyond `n` (a warm
    /// start may legitimately drop up to `n` constraints without progress).
    /// Default 64; must be ≥ 1.
    pub max_stall: u32,
    /// Try the previous solve's working set first. Default `true`.
    pub warm_start: bool,
    /// Primal feasibility tolerance: a side `nᵀx ≤ d` counts as violated
    /// when `nᵀx - d > primal_tol · (1 + |d|)`. Default `1e-9`; in `(0, 1)`.
    pub primal_tol: f64,
    /// A multiplier counts as negative below `-dual_tol`. Default `1e-12`;
    /// in `[0, 1)`.
    pub dual_tol: f64,
    /// A constraint is linearly dependent on the working set when its new
    /// Gram pivot is below `dependence_tol · ‖m‖²` (squared sine of its angle
    /// to the working set in the transformed space). A dependence is then
    /// confirmed in the original data (the rows of the infeasibility
    /// certificate must cancel), so an ill-conditioned `H` cannot fake one.
    /// Default `1e-10`; in `(0, 1)`.
    pub dependence_tol: f64,
    /// `H` is rejected as not positive definite when a Cholesky pivot falls
    /// below `pd_tol · max_i H_ii`. Default `1e-14`; in `(0, 1)`.
    pub pd_tol: f64,
    /// Always do one step of iterative refinement of the final KKT system
    /// (about `2n² + 4·n·|W|` flops). Default `false`: the solver refines
    /// anyway when it sees rounding trouble (an active constraint off by
    /// more than `primal_tol / 100`, the objective failing to rise, a
    /// dependent constraint's violation to confirm, dependent equalities to
    /// check).
    pub refine: bool,
}

impl Settings {
    /// Default iteration cap. A cold solve of the controller's QPs takes
    /// well under 50 iterations; the cap bounds the worst case of a tick.
    pub const DEFAULT_MAX_ITER: u32 = 500;

    /// The default settings as a `const`.
    pub const DEFAULT: Self = Self {
        max_iter: Self::DEFAULT_MAX_ITER,
        max_stall: 64,
        warm_start: true,
        primal_tol: 1e-9,
        dual_tol: 1e-12,
        dependence_tol: 1e-10,
        pd_tol: 1e-14,
        refine: false,
    };

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if self.max_iter == 0 {
            return Err(SettingsError::MaxIter(self.max_iter));
        }
        if self.max_stall == 0 {
            return Err(SettingsError::MaxStall(self.max_stall));
        }
        let open01 = |t: f64| t > 0.0 && t < 1.0;
        if !open01(self.primal_tol) {
            return Err(SettingsError::PrimalTol(self.primal_tol));
        }
        if !(self.dual_tol >= 0.0 && self.dual_tol < 1.0) {
            return Err(SettingsError::DualTol(self.dual_tol));
        }
        if !open01(self.dependence_tol) {
            return Err(SettingsError::DependenceTol(self.dependence_tol));
        }
        if !open01(self.pd_tol) {
            return Err(SettingsError::PdTol(self.pd_tol));
        }
        Ok(())
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A bad [`Settings`] field, with its value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SettingsError {
    /// `max_iter` must be ≥ 1.
    MaxIter(u32),
    /// `max_stall` must be ≥ 1.
    MaxStall(u32),
    /// `primal_tol` must be in `(0, 1)`.
    PrimalTol(f64),
    /// `dual_tol` must be in `[0, 1)`.
    DualTol(f64),
    /// `dependence_tol` must be in `(0, 1)`.
    DependenceTol(f64),
    /// `pd_tol` must be in `(0, 1)`.
    PdTol(f64),
}

impl core::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::MaxIter(v) => write!(f, "max_iter = {v}: must be at least 1"),
            Self::MaxStall(v) => write!(f, "max_stall = {v}: must be at least 1"),
            Self::PrimalTol(v) => write!(f, "primal_tol = {v}: must be in (0, 1)"),
            Self::DualTol(v) => write!(f, "dual_tol = {v}: must be in [0, 1)"),
            Self::DependenceTol(v) => write!(f, "dependence_tol = {v}: must be in (0, 1)"),
            Self::PdTol(v) => write!(f, "pd_tol = {v}: must be in (0, 1)"),
        }
    }
}

/// Which part of a [`Problem`] an [`InputError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The Hessian `h`.
    H,
    /// The linear cost `f`.
    F,
    /// The equality rows `a_eq`.
    AEq,
    /// The equality right-hand side `b_eq`.
    BEq,
    /// The general rows `a`.
    A,
    /// The lower sides `l`.
    L,
    /// The upper sides `u`.
    U,
    /// The lower bounds `lb`.
    Lb,
    /// The upper bounds `ub`.
    Ub,
}

/// Which size of a [`Problem`] exceeds its capacity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// `n` (variables) against `N`.
    Variables,
    /// `me` (equality rows) against `ME`.
    Equalities,
    /// `mi` (general rows) against `MI`.
    Rows,
}

/// Why a [`Problem`] was rejected ([`Status::InvalidInput`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputError {
    /// A size larger than the capacity.
    TooLarge {
        /// Which size.
        size: Size,
        /// Its value.
        value: usize,
        /// The capacity.
        capacity: usize,
    },
    /// A NaN (any field) or an infinity (in `h`, `f`, `a_eq`, `b_eq`, `a`).
    NotFinite {
        /// Which field.
        field: Field,
        /// Row (or index of a vector entry).
        row: usize,
        /// Column (0 for vectors).
        col: usize,
        /// The offending value.
        value: f64,
    },
}

/// Outcome of a solve. The solver returns a status, never an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Optimal to the tolerances of the [`Settings`].
    Optimal,
    /// [`Settings::max_iter`] iterations were done; `x` is the last primal
    /// iterate (in general infeasible).
    IterationLimit,
    /// The constraints admit no point (inconsistent equalities, a side
    /// `l > u`, or a dual ray found by the iteration).
    Infeasible,
    /// [`Settings::max_stall`] (+ n) iterations without progress.
    Cycling,
    /// The Cholesky factorisation of `H` failed at this row.
    NotPositiveDefinite {
        /// Row of the failing pivot.
        row: usize,
    },
    /// The problem data is malformed.
    InvalidInput(InputError),
    /// The settings failed [`Settings::validate`].
    InvalidSettings(SettingsError),
    /// The arithmetic broke down: a non-finite result (data of extreme
    /// magnitude), or a final point that refinement could not bring to
    /// satisfy its working set to `primal_tol` (a working set too badly
    /// conditioned for double precision). Never reported as `Optimal`.
    NumericalFailure,
}

/// Which side of a constraint is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The upper side (`aᵀx = u`, multiplier ≥ 0).
    Upper,
    /// The lower side (`aᵀx = l`, multiplier ≤ 0 in [`Workspace::y_rows`]).
    Lower,
    /// Both sides coincide (`l == u`): an equality (free multiplier).
    Both,
}

/// A constraint in the working set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Constraint {
    /// Equality row `i` of `A_eq`.
    Eq(u32),
    /// General row `i` of `A`.
    Row(u32, Side),
    /// Bound of variable `j`.
    Bound(u32, Side),
}

/// Summary of one solve (the vectors are read from the [`Workspace`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// How it ended.
    pub status: Status,
    /// Iterations done (adds, drops and dual steps).
    pub iterations: u32,
    /// `½ xᵀHx + fᵀx` at the returned `x` (NaN unless a point was computed).
    pub objective: f64,
    /// Size of the final working set (equalities included).
    pub active: usize,
}
