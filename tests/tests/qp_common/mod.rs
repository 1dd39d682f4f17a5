//! Shared helpers of the QP tests: a seeded generator of random problems,
//! the clarabel oracle and the KKT / feasibility checks.
#![allow(dead_code, clippy::needless_range_loop)]
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use walkmimic_core::qp::{Problem, Workspace};

/// Capacities used by the tests (the benchmark's larger problems fit).
pub const N: usize = 50;
/// Equality capacity.
pub const ME: usize = 50;
/// General-row capacity.
pub const MI: usize = 100;
/// The test instantiation.
pub type Qp = Problem<N, ME, MI>;
/// Its workspace.
pub type Ws = Workspace<N, ME, MI>;

/// A boxed empty problem (keeps the test threads' stacks small).
pub fn new_qp() -> Box<Qp> {
    Box::new(Qp::new())
}

/// A boxed workspace.
pub fn new_ws() -> Box<Ws> {
    Box::new(Ws::new())
}

/// splitmix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Uniform integer in [a, b].
    pub fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.next_u64() % (b - a + 1) as u64) as usize
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    /// True with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// A random symmetric positive definite matrix with condition number
/// `cond` (eigenvalues log-spaced in [1/cond, 1], times `scale`), written to
/// the full `h` of `p`.
pub fn random_spd(rng: &mut Rng, p: &mut Qp, n: usize, cond: f64, scale: f64) {
    // Random orthogonal Q by modified Gram-Schmidt on a Gaussian matrix.
    let mut q = vec![vec![0.0; n]; n];
    for row in q.iter_mut() {
        for x in row.iter_mut() {
            *x = rng.normal();
        }
    }
    for i in 0..n {
        for k in 0..i {
            let d: f64 = (0..n).map(|j| q[i][j] * q[k][j]).sum();
            for j in 0..n {
                q[i][j] -= d * q[k][j];
            }
        }
        let nrm: f64 = q[i].iter().map(|x| x * x).sum::<f64>().sqrt();
        for j in 0..n {
            q[i][j] /= nrm;
        }
    }
    let eig: Vec<f64> = (0..n)
        .map(|i| {
            let t = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            scale * cond.powf(-t)
        })
        .collect();
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..n).map(|k| q[k][i] * eig[k] * q[k][j]).sum();
            p.h[i][j] = s;
            p.h[j][i] = s;
        }
    }
}

/// Options of [`random_feasible`].
#[derive(Clone, Copy, Debug)]
pub struct Gen {
    /// Variables.
    pub n: usize,
    /// Independent equality rows.
    pub me: usize,
    /// General rows.
    pub mi: usize,
    /// Condition number of H.
    pub cond: f64,
    /// Put bounds on the variables.
    pub bounds: bool,
    /// Add duplicated / redundant rows and equalities.
    pub redundant: bool,
    /// How far the unconstrained minimiser lies outside (many active).
    pub push: f64,
}

/// A random feasible problem built around a random feasible point.
/// Returns that point.
pub fn random_feasible(rng: &mut Rng, g: Gen, p: &mut Qp) -> Vec<f64> {
    let n = g.n;
    *p = Qp::new();
    p.n = n;
    let scale = 10f64.powf(rng.uniform(-1.0, 2.0));
    random_spd(rng, p, n, g.cond, scale);
    let xf: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
    // Equalities.
    let mut me = 0;
    for i in 0..g.me {
        if g.redundant && i > 0 && rng.chance(0.2) && me < ME {
            // A combination of two earlier rows (consistent right-hand side).
            let (a, b) = (rng.int(0, me - 1), rng.int(0, me - 1));
            let (ca, cb) = (rng.normal(), rng.normal());
            for j in 0..n {
                p.a_eq[me][j] = ca * p.a_eq[a][j] + cb * p.a_eq[b][j];
            }
            p.b_eq[me] = ca * p.b_eq[a] + cb * p.b_eq[b];
            me += 1;
        }
        if me >= ME {
            break;
        }
        for j in 0..n {
            p.a_eq[me][j] = rng.normal();
        }
        p.b_eq[me] = (0..n).map(|j| p.a_eq[me][j] * xf[j]).sum();
        me += 1;
    }
    p.me = me;
    // General rows around the feasible point.
    let mut mi = 0;
    while mi < g.mi {
        if g.redundant && mi > 0 && rng.chance(0.15) {
            let src = rng.int(0, mi - 1);
            let c = if rng.chance(0.5) {
                1.0
            } else {
                rng.uniform(0.5, 3.0)
            };
            for j in 0..n {
                p.a[mi][j] = c * p.a[src][j];
            }
            // Same sides, or looser ones.
            let loose = if rng.chance(0.5) { 0.0 } else { rng.unit() };
            p.l[mi] = c * p.l[src] - loose;
            p.u[mi] = c * p.u[src] + loose;
            mi += 1;
            continue;
        }
        for j in 0..n {
            p.a[mi][j] = rng.normal();
        }
        let c: f64 = (0..n).map(|j| p.a[mi][j] * xf[j]).sum();
        let kind = rng.int(0, 9);
        let (lo, hi) = (c - rng.uniform(0.0, 1.0), c + rng.uniform(0.0, 1.0));
        match kind {
            0..=4 => {
                p.l[mi] = lo;
                p.u[mi] = hi;
            }
            5 | 6 => p.u[mi] = hi,
            7 | 8 => p.l[mi] = lo,
            _ => {
                p.l[mi] = c;
                p.u[mi] = c;
            }
        }
        mi += 1;
    }
    p.mi = mi;
    if g.bounds {
        for j in 0..n {
            match rng.int(0, 5) {
                0 => {}
                1 => p.ub[j] = xf[j] + rng.unit(),
                2 => p.lb[j] = xf[j] - rng.unit(),
                _ => {
                    p.lb[j] = xf[j] - rng.unit();
                    p.ub[j] = xf[j] + rng.unit();
                }
            }
        }
    }
    // f = -H x_target with x_target pushed away from the feasible point.
    let xt: Vec<f64> = (0..n).map(|j| xf[j] + g.push * rng.normal()).collect();
    for i in 0..n {
        p.f[i] = -(0..n).map(|j| p.h[i][j] * xt[j]).sum::<f64>() + 0.1 * rng.normal();
    }
    xf
}

/// What the oracle said.
#[derive(Debug)]
pub struct Oracle {
    /// clarabel's status.
    pub status: SolverStatus,
    /// Objective.
    pub obj: f64,
    /// Primal solution.
    pub x: Vec<f64>,
}

/// Solves `p` with clarabel (tight tolerances).
pub fn clarabel(p: &Qp) -> Oracle {
    let n = p.n;
    // P: upper triangle in CSC.
    let mut colptr = vec![0usize];
    let mut rowval = vec![];
    let mut nzval = vec![];
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (p.h[i][j] + p.h[j][i]);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
    // Rows: equalities (zero cone), then every finite side as s = b - a x ≥ 0.
    let mut rows: Vec<(Vec<f64>, f64)> = vec![];
    for i in 0..p.me {
        rows.push((p.a_eq[i][..n].to_vec(), p.b_eq[i]));
    }
    let me = rows.len();
    for i in 0..p.mi {
        let a = &p.a[i][..n];
        if p.u[i].is_finite() {
            rows.push((a.to_vec(), p.u[i]));
        }
        if p.l[i].is_finite() {
            rows.push((a.iter().map(|x| -x).collect(), -p.l[i]));
        }
    }
    for j in 0..n {
        let mut e = vec![0.0; n];
        if p.ub[j].is_finite() {
            e[j] = 1.0;
            rows.push((e.clone(), p.ub[j]));
        }
        if p.lb[j].is_finite() {
            e[j] = -1.0;
            rows.push((e, -p.lb[j]));
        }
    }
    let m = rows.len();
    let mut colptr = vec![0usize];
    let mut rowval = vec![];
    let mut nzval = vec![];
    for j in 0..n {
        for (i, (a, _)) in rows.iter().enumerate() {
            if a[j] != 0.0 {
                rowval.push(i);
                nzval.push(a[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let am = CscMatrix::new(m, n, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let mut cones = vec![];
    if me > 0 {
        cones.push(SupportedConeT::ZeroConeT(me));
    }
    if m > me {
        cones.push(SupportedConeT::NonnegativeConeT(m - me));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(400)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .tol_ktratio(1e-9)
        .presolve_enable(false)
        .build()
        .expect("clarabel settings");
    let mut s =
        DefaultSolver::new(&pm, &p.f[..n], &am, &b, &cones, settings).expect("clarabel setup");
    s.solve();
    Oracle {
        status: s.solution.status,
        obj: s.solution.obj_val,
        x: s.solution.x.clone(),
    }
}

/// Largest violation of the constraints at `x`, each scaled by
/// `1 / (1 + |side|)`.
pub fn max_violation(p: &Qp, x: &[f64]) -> f64 {
    let n = p.n;
    let mut worst = 0.0f64;
    for i in 0..p.me {
        let r: f64 = (0..n).map(|j| p.a_eq[i][j] * x[j]).sum::<f64>() - p.b_eq[i];
        worst = worst.max(r.abs() / (1.0 + p.b_eq[i].abs()));
    }
    for i in 0..p.mi {
        let v: f64 = (0..n).map(|j| p.a[i][j] * x[j]).sum();
        if p.u[i].is_finite() {
            worst = worst.max((v - p.u[i]) / (1.0 + p.u[i].abs()));
        }
        if p.l[i].is_finite() {
            worst = worst.max((p.l[i] - v) / (1.0 + p.l[i].abs()));
        }
    }
    for j in 0..n {
        if p.ub[j].is_finite() {
            worst = worst.max((x[j] - p.ub[j]) / (1.0 + p.ub[j].abs()));
        }
        if p.lb[j].is_finite() {
            worst = worst.max((p.lb[j] - x[j]) / (1.0 + p.lb[j].abs()));
        }
    }
    worst
}

/// KKT residuals of the workspace's solution: (stationarity relative to
/// the size of its terms, worst complementarity / sign error relative).
pub fn kkt(p: &Qp, ws: &Ws) -> (f64, f64) {
    let n = p.n;
    let x = ws.x();
    let (ye, yr, yb) = (ws.y_eq(), ws.y_rows(), ws.y_bounds());
    let mut stat = 0.0f64;
    let mut scale = 1.0f64;
    for i in 0..n {
        let mut terms = vec![p.f[i]];
        for j in 0..n {
            terms.push(p.h[i][j] * x[j]);
        }
        for k in 0..p.me {
            terms.push(p.a_eq[k][i] * ye[k]);
        }
        for k in 0..p.mi {
            terms.push(p.a[k][i] * yr[k]);
        }
        terms.push(yb[i]);
        let r: f64 = terms.iter().sum();
        let mag: f64 = terms.iter().map(|t| t.abs()).fold(0.0, f64::max);
        stat = stat.max(r.abs());
        scale = scale.max(mag);
    }
    // Complementarity: a multiplier of a side must come with that side
    // active; its sign must match the side.
    let ymax = yr
        .iter()
        .chain(yb)
        .chain(ye)
        .fold(1.0f64, |m, y| m.max(y.abs()));
    let mut comp = 0.0f64;
    for i in 0..p.mi {
        let v: f64 = (0..n).map(|j| p.a[i][j] * x[j]).sum();
        let y = yr[i];
        if y > 0.0 {
            comp = comp.max(y * (p.u[i] - v).abs() / (ymax * (1.0 + p.u[i].abs())));
        } else if y < 0.0 {
            comp = comp.max(-y * (v - p.l[i]).abs() / (ymax * (1.0 + p.l[i].abs())));
        }
        if (y > 0.0 && !p.u[i].is_finite()) || (y < 0.0 && !p.l[i].is_finite()) {
            comp = f64::INFINITY;
        }
    }
    for j in 0..n {
        let y = yb[j];
        if y > 0.0 {
            comp = comp.max(y * (p.ub[j] - x[j]).abs() / (ymax * (1.0 + p.ub[j].abs())));
        } else if y < 0.0 {
            comp = comp.max(-y * (x[j] - p.lb[j]).abs() / (ymax * (1.0 + p.lb[j].abs())));
        }
        if (y > 0.0 && !p.ub[j].is_finite()) || (y < 0.0 && !p.lb[j].is_finite()) {
            comp = f64::INFINITY;
        }
    }
    (stat / scale, comp)
}
