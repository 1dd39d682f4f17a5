//! QP solver benchmark: `walkmimic_core::qp` against clarabel and OSQP on the
//! same problems in the same run.
//!
//! Sets:
//! - `controller`: a 1 kHz controller-like sequence of 2000 ticks, 18
//!   variables, 14 equalities, 2 two-sided rows and 18 two-sided bounds (40
//!   one-sided inequalities), with H = JᵀWJ + εI, A_eq, A, f and the bounds
//!   all changing every tick. Ours warm-started (and cold for reference),
//!   OSQP with its data updated in place and warm-started, clarabel set up
//!   anew (it has no warm start).
//! - `lipmwalk`: the 10 LIPMWALK instances of `../shared/qp-bench`
//!   (or `WALKMIMIC_QP_BENCH`), cold.
//! - `random50`: 10 random problems with 50 variables and 100 two-sided
//!   rows, cold.
//!
//! The summary table (printed first) gives median, p99 and max time and
//! iterations per solver and set, and the ratio of medians to ours; then
//! divan measures the per-solve time of each pair itself.
#![allow(clippy::needless_range_loop)] // dense index loops read like the math
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Instant;
use walkmimic_core::qp::{Problem, Settings, Status, Workspace};

const CN: usize = 18;
const CME: usize = 14;
const CMI: usize = 10;
type CtrlQp = Problem<CN, CME, CMI>;
type CtrlWs = Workspace<CN, CME, CMI>;

const BN: usize = 50;
const BME: usize = 8;
const BMI: usize = 100;
type BigQp = Problem<BN, BME, BMI>;
type BigWs = Workspace<BN, BME, BMI>;

/// splitmix64.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.next().max(1e-300), self.next());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

/// The controller-like sequence (see the module docs).
fn controller_sequence(ticks: usize) -> Vec<Box<CtrlQp>> {
    let mut r = Rng(42);
    let (n, me, mi, tasks) = (CN, CME, 2, 30);
    let j0: Vec<f64> = (0..tasks * n).map(|_| r.normal()).collect();
    let jp: Vec<f64> = (0..tasks * n).map(|_| r.next() * 6.3).collect();
    let w: Vec<f64> = (0..tasks)
        .map(|k| 10f64.powf(2.0 * k as f64 / tasks as f64))
        .collect();
    let e0: Vec<f64> = (0..me * n).map(|_| r.normal()).collect();
    let a0: Vec<f64> = (0..mi * n).map(|_| r.normal()).collect();
    let xd0: Vec<f64> = (0..tasks).map(|_| 2.0 * r.normal()).collect();
    let xf0: Vec<f64> = (0..n).map(|_| 0.2 * r.normal()).collect();
    let mut out = Vec::with_capacity(ticks);
    for t in 0..ticks {
        let tt = t as f64 * 2e-3;
        let mut p = Box::new(CtrlQp::new());
        p.n = n;
        p.me = me;
        p.mi = mi;
        let jt: Vec<f64> = (0..tasks * n)
            .map(|k| j0[k] + 0.05 * (tt + jp[k]).sin())
            .collect();
        let xd: Vec<f64> = (0..tasks)
            .map(|k| xd0[k] + 0.5 * (1.3 * tt + k as f64).sin())
            .collect();
        let xf: Vec<f64> = (0..n)
            .map(|k| xf0[k] + 0.1 * (0.7 * tt + k as f64).sin())
            .collect();
        // H = JᵀWJ + 1e-4 I, f = -JᵀW ẋ_des.
        for i in 0..n {
            for j in 0..=i {
                let s: f64 = (0..tasks)
                    .map(|k| jt[k * n + i] * w[k] * jt[k * n + j])
                    .sum();
                let s = s + if i == j { 1e-4 } else { 0.0 };
                p.h[i][j] = s;
                p.h[j][i] = s;
            }
            p.f[i] = -(0..tasks)
                .map(|k| jt[k * n + i] * w[k] * xd[k])
                .sum::<f64>();
        }
        for i in 0..me {
            for j in 0..n {
                p.a_eq[i][j] = e0[i * n + j] + 0.02 * (tt + (i * n + j) as f64).cos();
            }
            p.b_eq[i] = (0..n).map(|j| p.a_eq[i][j] * xf[j]).sum();
        }
        for i in 0..mi {
            for j in 0..n {
                p.a[i][j] = a0[i * n + j] + 0.02 * (tt + j as f64).sin();
            }
            let c: f64 = (0..n).map(|j| p.a[i][j] * xf[j]).sum();
            p.l[i] = c - 0.3;
            p.u[i] = c + 0.3;
        }
        for j in 0..n {
            p.lb[j] = xf[j] - 0.25 - 0.05 * (tt + j as f64).sin();
            p.ub[j] = xf[j] + 0.25 + 0.05 * (tt + j as f64).cos();
        }
        out.push(p);
    }
    out
}

fn qp_bench_dir() -> PathBuf {
    std::env::var_os("WALKMIMIC_QP_BENCH").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/qp-bench"),
        PathBuf::from,
    )
}

fn lipmwalk() -> Vec<Box<BigQp>> {
    let dir = qp_bench_dir();
    (0..10)
        .map(|k| {
            let path = dir.join(format!("LIPMWALK{k}.npz"));
            let qp = walkmimic::cli::qp::read_npz(&path).unwrap_or_else(|e| {
                panic!("{e} (the LIPMWALK problems: ../shared/qp-bench or WALKMIMIC_QP_BENCH)")
            });
            let mut p = Box::new(BigQp::new());
            walkmimic::cli::qp::to_problem(&qp, &mut p).expect("fits");
            p
        })
        .collect()
}

fn random50() -> Vec<Box<BigQp>> {
    let mut r = Rng(7);
    (0..10)
        .map(|_| {
            let (n, mi) = (50, 100);
            let mut p = Box::new(BigQp::new());
            p.n = n;
            p.mi = mi;
            let m: Vec<f64> = (0..n * n).map(|_| r.normal()).collect();
            for i in 0..n {
                for j in 0..=i {
                    let s: f64 =
                        (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f64>() / n as f64;
                    let s = s + if i == j { 0.1 } else { 0.0 };
                    p.h[i][j] = s;
                    p.h[j][i] = s;
                }
                p.f[i] = 5.0 * r.normal();
            }
            let xf: Vec<f64> = (0..n).map(|_| r.normal()).collect();
            for i in 0..mi {
                for j in 0..n {
                    p.a[i][j] = r.normal();
                }
                let c: f64 = (0..n).map(|j| p.a[i][j] * xf[j]).sum();
                p.l[i] = c - r.next() * 2.0;
                p.u[i] = c + r.next() * 2.0;
            }
            p
        })
        .collect()
}

/// Dense problem data in the l ≤ A x ≤ u form (OSQP) and cone form
/// (clarabel).
struct Dense {
    n: usize,
    /// Upper triangle of H, column by column (CSC order).
    p_upper: Vec<f64>,
    q: Vec<f64>,
    /// Rows: equalities, general rows, bounds (identity).
    a: Vec<Vec<f64>>,
    l: Vec<f64>,
    u: Vec<f64>,
    me: usize,
}

fn dense<const N: usize, const ME: usize, const MI: usize>(p: &Problem<N, ME, MI>) -> Dense {
    let n = p.n;
    let mut p_upper = vec![];
    for j in 0..n {
        for i in 0..=j {
            p_upper.push(p.h[j][i]);
        }
    }
    let mut a = vec![];
    let (mut l, mut u) = (vec![], vec![]);
    for i in 0..p.me {
        a.push(p.a_eq[i][..n].to_vec());
        l.push(p.b_eq[i]);
        u.push(p.b_eq[i]);
    }
    for i in 0..p.mi {
        a.push(p.a[i][..n].to_vec());
        l.push(p.l[i]);
        u.push(p.u[i]);
    }
    for j in 0..n {
        if p.lb[j].is_finite() || p.ub[j].is_finite() {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            a.push(e);
            l.push(p.lb[j]);
            u.push(p.ub[j]);
        }
    }
    Dense {
        n,
        p_upper,
        q: p.f[..n].to_vec(),
        a,
        l,
        u,
        me: p.me,
    }
}

fn osqp_p(d: &Dense) -> osqp::CscMatrix<'static> {
    let n = d.n;
    let mut indptr = vec![0usize];
    let mut indices = vec![];
    for j in 0..n {
        for i in 0..=j {
            indices.push(i);
        }
        indptr.push(indices.len());
    }
    osqp::CscMatrix {
        nrows: n,
        ncols: n,
        indptr: indptr.into(),
        indices: indices.into(),
        data: d.p_upper.clone().into(),
    }
}

fn osqp_a(d: &Dense) -> osqp::CscMatrix<'static> {
    let m = d.a.len();
    osqp::CscMatrix::from_row_iter_dense(m, d.n, d.a.iter().flatten().copied())
}

fn osqp_settings() -> osqp::Settings {
    osqp::Settings::default()
        .verbose(false)
        .eps_abs(1e-6)
        .eps_rel(1e-6)
        .polish(true)
        .max_iter(10000)
}

/// OSQP from scratch: (objective, iterations).
fn osqp_solve(d: &Dense) -> (f64, u32) {
    let mut prob = osqp::Problem::new(osqp_p(d), &d.q, osqp_a(d), &d.l, &d.u, &osqp_settings())
        .expect("osqp setup");
    let st = prob.solve();
    let obj = st.solution().map_or(f64::NAN, |s| s.obj_val());
    (obj, st.iter())
}

/// clarabel from scratch: (objective, iterations).
fn clarabel_solve(d: &Dense) -> (f64, u32) {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let n = d.n;
    let mut colptr = vec![0usize];
    let mut rowval = vec![];
    let mut nzval = vec![];
    let mut k = 0;
    for j in 0..n {
        for i in 0..=j {
            let v = d.p_upper[k];
            k += 1;
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
    // Equalities, then each finite side as b - a x ≥ 0.
    let mut rows: Vec<(Vec<f64>, f64)> = vec![];
    for i in 0..d.me {
        rows.push((d.a[i].clone(), d.u[i]));
    }
    for i in d.me..d.a.len() {
        if d.u[i].is_finite() {
            rows.push((d.a[i].clone(), d.u[i]));
        }
        if d.l[i].is_finite() {
            rows.push((d.a[i].iter().map(|x| -x).collect(), -d.l[i]));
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
    if d.me > 0 {
        cones.push(SupportedConeT::ZeroConeT(d.me));
    }
    if m > d.me {
        cones.push(SupportedConeT::NonnegativeConeT(m - d.me));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("settings");
    let mut s = DefaultSolver::new(&pm, &d.q, &am, &b, &cones, settings).expect("clarabel setup");
    s.solve();
    (s.solution.obj_val, s.solution.iterations)
}

/// Samples of one solver on one set.
struct Samples {
    solver: &'static str,
    set: &'static str,
    us: Vec<f64>,
    iters: Vec<u32>,
    /// Largest |objective - ours| / max(1, |ours|).
    obj_dev: f64,
    failures: usize,
}

fn pct(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = ((s.len() as f64 - 1.0) * q).round() as usize;
    s[k.min(s.len() - 1)]
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64() * 1e6)
}

/// Our solver along the controller sequence with `settings`, one workspace
/// throughout; the objectives' deviation from `reference` when given.
/// Returns the samples and the objectives.
fn ours(
    ws: &mut CtrlWs,
    name: &'static str,
    seq: &[Box<CtrlQp>],
    settings: &Settings,
    reference: Option<&[f64]>,
) -> (Samples, Vec<f64>) {
    let mut s = Samples {
        solver: name,
        set: "controller",
        us: vec![],
        iters: vec![],
        obj_dev: 0.0,
        failures: 0,
    };
    let mut objectives = Vec::with_capacity(seq.len());
    for (k, p) in seq.iter().enumerate() {
        let (sol, us) = timed(|| ws.solve(black_box(p), settings));
        s.failures += usize::from(sol.status != Status::Optimal);
        if let Some(r) = reference {
            s.obj_dev = s
                .obj_dev
                .max((sol.objective - r[k]).abs() / r[k].abs().max(1.0));
        }
        s.us.push(us);
        s.iters.push(sol.iterations);
        objectives.push(sol.objective);
    }
    (s, objectives)
}

/// The comparison table on the controller sequence and the benchmark set.
fn summary() {
    let seq = controller_sequence(2000);
    let mut all: Vec<Samples> = vec![];
    // Ours, warm and cold, along the sequence.
    let mut ws = Box::new(CtrlWs::new());
    let warm = ours(&mut ws, "ours (warm)", &seq, &Settings::default(), None);
    let ref_obj = warm.1;
    all.push(warm.0);
    let refine = Settings {
        refine: true,
        ..Settings::default()
    };
    all.push(
        ours(
            &mut ws,
            "ours (warm, refine)",
            &seq,
            &refine,
            Some(&ref_obj),
        )
        .0,
    );
    let cold = Settings {
        warm_start: false,
        ..Settings::default()
    };
    all.push(ours(&mut ws, "ours (cold)", &seq, &cold, Some(&ref_obj)).0);
    // OSQP: set up once, then update the data in place every tick (warm).
    let d0 = dense(&seq[0]);
    let mut prob = osqp::Problem::new(
        osqp_p(&d0),
        &d0.q,
        osqp_a(&d0),
        &d0.l,
        &d0.u,
        &osqp_settings(),
    )
    .expect("osqp setup");
    let mut s = Samples {
        solver: "osqp (warm)",
        set: "controller",
        us: vec![],
        iters: vec![],
        obj_dev: 0.0,
        failures: 0,
    };
    for (k, p) in seq.iter().enumerate() {
        let d = dense(p);
        let (pm, am) = (osqp_p(&d), osqp_a(&d));
        let ((obj, it), us) = timed(|| {
            prob.update_P(&pm);
            prob.update_A(&am);
            prob.update_lin_cost(&d.q);
            prob.update_bounds(&d.l, &d.u);
            let st = prob.solve();
            (st.solution().map_or(f64::NAN, |s| s.obj_val()), st.iter())
        });
        if !obj.is_finite() {
            s.failures += 1;
        } else {
            s.obj_dev = s
                .obj_dev
                .max((obj - ref_obj[k]).abs() / ref_obj[k].abs().max(1.0));
        }
        s.us.push(us);
        s.iters.push(it);
    }
    all.push(s);
    // clarabel: set up and solve each tick (every 10th tick, it is slow).
    let mut s = Samples {
        solver: "clarabel",
        set: "controller",
        us: vec![],
        iters: vec![],
        obj_dev: 0.0,
        failures: 0,
    };
    for (k, p) in seq.iter().enumerate().step_by(10) {
        let d = dense(p);
        let ((obj, it), us) = timed(|| clarabel_solve(&d));
        if !obj.is_finite() {
            s.failures += 1;
        } else {
            s.obj_dev = s
                .obj_dev
                .max((obj - ref_obj[k]).abs() / ref_obj[k].abs().max(1.0));
        }
        s.us.push(us);
        s.iters.push(it);
    }
    all.push(s);

    // Cold sets.
    for (set, probs) in [("lipmwalk", lipmwalk()), ("random50", random50())] {
        let mut ws = Box::new(BigWs::new());
        let mut ours = Samples {
            solver: "ours (cold)",
            set,
            us: vec![],
            iters: vec![],
            obj_dev: 0.0,
            failures: 0,
        };
        let mut refs = vec![];
        for p in &probs {
            for _ in 0..100 {
                let (sol, us) = timed(|| ws.solve(black_box(p), &cold));
                ours.us.push(us);
                ours.iters.push(sol.iterations);
            }
            let sol = ws.solve(p, &cold);
            ours.failures += usize::from(sol.status != Status::Optimal);
            refs.push(sol.objective);
        }
        all.push(ours);
        for (name, f) in [
            ("osqp (cold)", osqp_solve as fn(&Dense) -> (f64, u32)),
            ("clarabel", clarabel_solve as fn(&Dense) -> (f64, u32)),
        ] {
            let mut s = Samples {
                solver: name,
                set,
                us: vec![],
                iters: vec![],
                obj_dev: 0.0,
                failures: 0,
            };
            for (k, p) in probs.iter().enumerate() {
                let d = dense(p);
                for _ in 0..20 {
                    let ((obj, it), us) = timed(|| f(&d));
                    if !obj.is_finite() {
                        s.failures += 1;
                    } else {
                        s.obj_dev = s
                            .obj_dev
                            .max((obj - refs[k]).abs() / refs[k].abs().max(1.0));
                    }
                    s.us.push(us);
                    s.iters.push(it);
                }
            }
            all.push(s);
        }
    }

    println!("\nQP solvers, same problems, same run (times in microseconds per solve)");
    println!(
        "{:<11} {:<22} {:>6} {:>9} {:>9} {:>9} {:>7} {:>6} {:>6} {:>6} {:>10} {:>5}",
        "set",
        "solver",
        "n",
        "median",
        "p99",
        "max",
        "ratio",
        "it50",
        "it99",
        "itmax",
        "obj dev",
        "fail"
    );
    let mut ours_median = std::collections::HashMap::new();
    for s in &all {
        if s.solver.starts_with("ours") && !ours_median.contains_key(s.set) {
            ours_median.insert(s.set, pct(&s.us, 0.5));
        }
    }
    for s in &all {
        let it: Vec<f64> = s.iters.iter().map(|&i| f64::from(i)).collect();
        let med = pct(&s.us, 0.5);
        println!(
            "{:<11} {:<22} {:>6} {:>9.2} {:>9.2} {:>9.2} {:>7.2} {:>6.0} {:>6.0} {:>6.0} {:>10.1e} {:>5}",
            s.set,
            s.solver,
            s.us.len(),
            med,
            pct(&s.us, 0.99),
            pct(&s.us, 1.0),
            med / ours_median[s.set],
            pct(&it, 0.5),
            pct(&it, 0.99),
            pct(&it, 1.0),
            s.obj_dev,
            s.failures
        );
    }
    println!("(ratio = median / median of ours on the set, warm for the controller)\n");
}

static SEQ: OnceLock<Vec<Box<CtrlQp>>> = OnceLock::new();
fn seq() -> &'static [Box<CtrlQp>] {
    SEQ.get_or_init(|| controller_sequence(2000))
}

/// Ours, warm-started along the controller sequence.
#[divan::bench(sample_count = 2000)]
fn controller_ours_warm(b: divan::Bencher) {
    let seq = seq();
    let mut ws = Box::new(CtrlWs::new());
    let mut k = 0;
    let st = Settings::default();
    b.bench_local(|| {
        let r = ws.solve(&seq[k % seq.len()], &st);
        k += 1;
        r
    });
}

/// Ours, cold, along the controller sequence.
#[divan::bench(sample_count = 2000)]
fn controller_ours_cold(b: divan::Bencher) {
    let seq = seq();
    let mut ws = Box::new(CtrlWs::new());
    let mut k = 0;
    let st = Settings {
        warm_start: false,
        ..Settings::default()
    };
    b.bench_local(|| {
        let r = ws.solve(&seq[k % seq.len()], &st);
        k += 1;
        r
    });
}

/// OSQP with in-place updates and warm start along the sequence.
#[divan::bench(sample_count = 500)]
fn controller_osqp_warm(b: divan::Bencher) {
    let seq = seq();
    let data: Vec<_> = seq
        .iter()
        .map(|p| {
            let d = dense(p);
            let (pm, am) = (osqp_p(&d), osqp_a(&d));
            (d, pm, am)
        })
        .collect();
    let d0 = &data[0].0;
    let mut prob = osqp::Problem::new(
        osqp_p(d0),
        &d0.q,
        osqp_a(d0),
        &d0.l,
        &d0.u,
        &osqp_settings(),
    )
    .expect("osqp setup");
    let mut k = 0;
    b.bench_local(|| {
        let (d, pm, am) = &data[k % data.len()];
        k += 1;
        prob.update_P(pm);
        prob.update_A(am);
        prob.update_lin_cost(&d.q);
        prob.update_bounds(&d.l, &d.u);
        prob.solve().iter()
    });
}

/// clarabel, set up and solved per tick.
#[divan::bench(sample_count = 100)]
fn controller_clarabel(b: divan::Bencher) {
    let data: Vec<Dense> = seq().iter().map(|p| dense(p)).collect();
    let mut k = 0;
    b.bench_local(|| {
        let r = clarabel_solve(&data[k % data.len()]);
        k += 1;
        r
    });
}

/// Ours, cold, on the LIPMWALK instances.
#[divan::bench(sample_count = 1000)]
fn lipmwalk_ours(b: divan::Bencher) {
    let probs = lipmwalk();
    let mut ws = Box::new(BigWs::new());
    let st = Settings {
        warm_start: false,
        ..Settings::default()
    };
    let mut k = 0;
    b.bench_local(|| {
        let r = ws.solve(&probs[k % probs.len()], &st);
        k += 1;
        r
    });
}

/// OSQP, cold (setup + solve), on the LIPMWALK instances.
#[divan::bench(sample_count = 200)]
fn lipmwalk_osqp(b: divan::Bencher) {
    let data: Vec<Dense> = lipmwalk().iter().map(|p| dense(p)).collect();
    let mut k = 0;
    b.bench_local(|| {
        let r = osqp_solve(&data[k % data.len()]);
        k += 1;
        r
    });
}

/// clarabel on the LIPMWALK instances.
#[divan::bench(sample_count = 100)]
fn lipmwalk_clarabel(b: divan::Bencher) {
    let data: Vec<Dense> = lipmwalk().iter().map(|p| dense(p)).collect();
    let mut k = 0;
    b.bench_local(|| {
        let r = clarabel_solve(&data[k % data.len()]);
        k += 1;
        r
    });
}

fn main() {
    // `QP_SUMMARY=0` skips the summary table (divan's measurements only).
    if std::env::var_os("QP_SUMMARY").is_none_or(|v| v != "0") {
        summary();
    }
    divan::main();
}
