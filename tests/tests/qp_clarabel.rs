//! Property tests of `walkmimic_core::qp` against clarabel (the oracle):
//! thousands of seeded random problems across sizes (n 1..50) with
//! equalities, two-sided rows, bounds, many active constraints,
//! ill-conditioned H (condition up to 1e8), duplicated and redundant rows;
//! random infeasible problems; the iteration cap; warm-started sequences.
#![allow(clippy::needless_range_loop)] // dense index loops read like the math
mod qp_common;
use clarabel::solver::SolverStatus;
use qp_common::*;
use walkmimic_core::qp::{Settings, Status};

/// Tolerances of the issue: objective 1e-6 relative, constraints 1e-8,
/// KKT 1e-6.
const OBJ_TOL: f64 = 1e-6;
const FEAS_TOL: f64 = 1e-8;
const KKT_TOL: f64 = 1e-6;

struct Tally {
    solved: usize,
    skipped: usize,
    max_obj: f64,
    max_viol: f64,
    max_stat: f64,
    max_comp: f64,
    max_iter: u32,
}

impl Tally {
    fn new() -> Self {
        Self {
            solved: 0,
            skipped: 0,
            max_obj: 0.0,
            max_viol: 0.0,
            max_stat: 0.0,
            max_comp: 0.0,
            max_iter: 0,
        }
    }
}

/// Solves `p` with ours and clarabel and checks every property.
fn check_against_oracle(p: &Qp, ws: &mut Ws, tally: &mut Tally, what: &str) {
    let s = Settings::default();
    let sol = ws.solve(p, &s);
    assert!(
        sol.iterations <= s.max_iter,
        "{what}: {} iterations > cap",
        sol.iterations
    );
    tally.max_iter = tally.max_iter.max(sol.iterations);
    let o = clarabel(p);
    match o.status {
        SolverStatus::Solved => {}
        SolverStatus::PrimalInfeasible => {
            panic!(
                "{what}: generator made an infeasible problem? ours: {:?}",
                sol.status
            )
        }
        _ => {
            // The oracle did not certify anything: only check ours is sane.
            tally.skipped += 1;
            if sol.status == Status::Optimal {
                assert!(
                    max_violation(p, ws.x()) <= FEAS_TOL,
                    "{what}: infeasible Optimal"
                );
            }
            return;
        }
    }
    assert_eq!(
        sol.status,
        Status::Optimal,
        "{what}: ours {:?}, clarabel solved (obj {})",
        sol,
        o.obj
    );
    let rel = (sol.objective - o.obj).abs() / o.obj.abs().max(1.0);
    let viol = max_violation(p, ws.x());
    let (stat, comp) = kkt(p, ws);
    assert!(
        rel <= OBJ_TOL,
        "{what}: objective {} vs clarabel {} (rel {rel:e})",
        sol.objective,
        o.obj
    );
    assert!(viol <= FEAS_TOL, "{what}: constraint violation {viol:e}");
    assert!(stat <= KKT_TOL, "{what}: stationarity residual {stat:e}");
    assert!(comp <= KKT_TOL, "{what}: complementarity residual {comp:e}");
    tally.solved += 1;
    tally.max_obj = tally.max_obj.max(rel);
    tally.max_viol = tally.max_viol.max(viol);
    tally.max_stat = tally.max_stat.max(stat);
    tally.max_comp = tally.max_comp.max(comp);
}

fn run_family(seed: u64, count: usize, make: impl Fn(&mut Rng) -> Gen, name: &str) {
    let mut rng = Rng(seed);
    let mut p = new_qp();
    let mut ws = new_ws();
    let mut tally = Tally::new();
    for k in 0..count {
        let g = make(&mut rng);
        random_feasible(&mut rng, g, &mut p);
        check_against_oracle(&p, &mut ws, &mut tally, &format!("{name} #{k} {g:?}"));
    }
    eprintln!(
        "{name}: {} solved, {} oracle-inconclusive; max rel obj {:.1e}, viol {:.1e}, stat {:.1e}, comp {:.1e}, iters {}",
        tally.solved,
        tally.skipped,
        tally.max_obj,
        tally.max_viol,
        tally.max_stat,
        tally.max_comp,
        tally.max_iter
    );
    assert!(
        tally.skipped * 20 <= count,
        "{name}: oracle inconclusive on {} of {count}",
        tally.skipped
    );
}

#[test]
fn small_dense_problems_match_clarabel() {
    run_family(
        1,
        1000,
        |r| {
            let n = r.int(1, 12);
            Gen {
                n,
                me: r.int(0, n - 1),
                mi: r.int(0, 2 * n),
                cond: 10f64.powf(r.uniform(0.0, 4.0)),
                bounds: r.chance(0.7),
                redundant: false,
                push: r.uniform(0.0, 5.0),
            }
        },
        "small",
    );
}

#[test]
fn large_problems_with_many_active_constraints_match_clarabel() {
    run_family(
        2,
        300,
        |r| {
            let n = r.int(13, 50);
            Gen {
                n,
                me: r.int(0, n / 2),
                mi: r.int(n, 100),
                cond: 10f64.powf(r.uniform(0.0, 4.0)),
                bounds: r.chance(0.8),
                redundant: false,
                push: r.uniform(2.0, 20.0),
            }
        },
        "large",
    );
}

#[test]
fn ill_conditioned_hessians_match_clarabel() {
    run_family(
        3,
        600,
        |r| {
            let n = r.int(1, 40);
            Gen {
                n,
                me: r.int(0, n - 1),
                mi: r.int(0, 60),
                cond: 10f64.powf(r.uniform(4.0, 8.0)),
                bounds: r.chance(0.7),
                redundant: r.chance(0.3),
                push: r.uniform(0.0, 10.0),
            }
        },
        "ill-conditioned",
    );
}

#[test]
fn duplicated_and_redundant_rows_match_clarabel() {
    run_family(
        4,
        800,
        |r| {
            let n = r.int(2, 30);
            Gen {
                n,
                me: r.int(0, n - 1),
                mi: r.int(1, 60),
                cond: 10f64.powf(r.uniform(0.0, 6.0)),
                bounds: r.chance(0.6),
                redundant: true,
                push: r.uniform(1.0, 10.0),
            }
        },
        "redundant",
    );
}

#[test]
fn controller_like_problems_match_clarabel() {
    // 18 variables, up to 14 equalities, up to 10 rows, 18 bounds.
    run_family(
        5,
        500,
        |r| Gen {
            n: 18,
            me: r.int(6, 14),
            mi: r.int(0, 10),
            cond: 10f64.powf(r.uniform(0.0, 6.0)),
            bounds: true,
            redundant: r.chance(0.2),
            push: r.uniform(0.0, 8.0),
        },
        "controller-like",
    );
}

/// Asserts `Infeasible` on a constructed infeasible problem, and that the
/// oracle agrees it is infeasible.
fn expect_infeasible(p: &Qp, ws: &mut Ws, what: &str) {
    let s = Settings::default();
    let sol = ws.solve(p, &s);
    assert!(sol.iterations <= s.max_iter);
    assert_eq!(sol.status, Status::Infeasible, "{what}: {sol:?}");
    let o = clarabel(p);
    assert!(
        matches!(
            o.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        ),
        "{what}: clarabel says {:?}",
        o.status
    );
}

#[test]
fn constructed_infeasible_problems_are_infeasible() {
    let mut rng = Rng(6);
    let mut p = new_qp();
    let mut ws = new_ws();
    for k in 0..400 {
        let n = rng.int(1, 30);
        let g = Gen {
            n,
            me: rng.int(0, n - 1),
            mi: rng.int(0, 40),
            cond: 10f64.powf(rng.uniform(0.0, 6.0)),
            bounds: rng.chance(0.5),
            redundant: rng.chance(0.3),
            push: rng.uniform(0.0, 5.0),
        };
        random_feasible(&mut rng, g, &mut p);
        let what = format!("infeasible #{k} kind {} {g:?}", k % 4);
        match k % 4 {
            0 => {
                // An equality repeated (scaled) with an inconsistent side.
                if p.me == 0 || p.me >= ME {
                    continue;
                }
                let src = rng.int(0, p.me - 1);
                let c = rng.uniform(0.5, 2.0);
                let me = p.me;
                for j in 0..n {
                    p.a_eq[me][j] = c * p.a_eq[src][j];
                }
                p.b_eq[me] = c * p.b_eq[src] + rng.uniform(0.1, 1.0) * c;
                p.me += 1;
            }
            1 => {
                // Box [-1, 1] and a row of ones that needs sum(x) < -n.
                if p.mi >= MI || p.me > 0 {
                    p.me = 0;
                }
                let mi = p.mi.min(MI - 1);
                for j in 0..n {
                    p.lb[j] = -1.0;
                    p.ub[j] = 1.0;
                    p.a[mi][j] = 1.0;
                }
                p.l[mi] = f64::NEG_INFINITY;
                p.u[mi] = -(n as f64) - rng.uniform(0.05, 1.0);
                p.mi = mi + 1;
            }
            2 => {
                // a x ≤ c and (s a) x ≥ s (c + δ) as two different rows.
                if p.mi + 2 > MI {
                    continue;
                }
                let mi = p.mi;
                let sc = rng.uniform(0.3, 3.0);
                let c = rng.normal();
                for j in 0..n {
                    let a = rng.normal();
                    p.a[mi][j] = a;
                    p.a[mi + 1][j] = sc * a;
                }
                p.l[mi] = f64::NEG_INFINITY;
                p.u[mi] = c;
                p.l[mi + 1] = sc * (c + rng.uniform(0.01, 1.0));
                p.u[mi + 1] = f64::INFINITY;
                p.mi += 2;
            }
            _ => {
                // Three half-spaces whose normals sum to zero with
                // right-hand sides summing below zero (Farkas).
                if p.mi + 3 > MI {
                    continue;
                }
                let mi = p.mi;
                for j in 0..n {
                    let (a, b) = (rng.normal(), rng.normal());
                    p.a[mi][j] = a;
                    p.a[mi + 1][j] = b;
                    p.a[mi + 2][j] = -(a + b);
                }
                let (c1, c2) = (rng.normal(), rng.normal());
                let c3 = -(c1 + c2) - rng.uniform(0.05, 1.0);
                for (r, c) in [(mi, c1), (mi + 1, c2), (mi + 2, c3)] {
                    p.l[r] = f64::NEG_INFINITY;
                    p.u[r] = c;
                }
                p.mi += 3;
            }
        }
        expect_infeasible(&p, &mut ws, &what);
    }
}

#[test]
fn random_problems_of_unknown_feasibility_agree_with_clarabel() {
    // Narrow random slabs around random centres: often infeasible.
    let mut rng = Rng(7);
    let mut p = new_qp();
    let mut ws = new_ws();
    let (mut infeasible, mut solved) = (0, 0);
    for k in 0..600 {
        let n = rng.int(1, 10);
        *p = Qp::new();
        p.n = n;
        let cond = 10f64.powf(rng.uniform(0.0, 4.0));
        random_spd(&mut rng, &mut p, n, cond, 1.0);
        for j in 0..n {
            p.f[j] = rng.normal();
        }
        p.me = if n > 1 && rng.chance(0.3) {
            rng.int(1, n - 1)
        } else {
            0
        };
        for i in 0..p.me {
            for j in 0..n {
                p.a_eq[i][j] = rng.normal();
            }
            p.b_eq[i] = rng.normal();
        }
        p.mi = rng.int(1, 2 * n + 1);
        for i in 0..p.mi {
            for j in 0..n {
                p.a[i][j] = rng.normal();
            }
            let c = 1.5 * rng.normal();
            p.l[i] = c - rng.uniform(0.0, 1.0);
            p.u[i] = c + rng.uniform(0.0, 1.0);
        }
        if rng.chance(0.5) {
            for j in 0..n {
                p.lb[j] = -1.0;
                p.ub[j] = 1.0;
            }
        }
        let sol = ws.solve(&p, &Settings::default());
        let o = clarabel(&p);
        let what = format!("unknown #{k}");
        match o.status {
            SolverStatus::PrimalInfeasible => {
                assert_eq!(
                    sol.status,
                    Status::Infeasible,
                    "{what}: clarabel infeasible, ours {sol:?}"
                );
                infeasible += 1;
            }
            SolverStatus::Solved => {
                assert_eq!(
                    sol.status,
                    Status::Optimal,
                    "{what}: clarabel solved {}, ours {sol:?}",
                    o.obj
                );
                let rel = (sol.objective - o.obj).abs() / o.obj.abs().max(1.0);
                assert!(rel <= OBJ_TOL, "{what}: {} vs {}", sol.objective, o.obj);
                assert!(max_violation(&p, ws.x()) <= FEAS_TOL, "{what}");
                solved += 1;
            }
            _ => assert_ne!(sol.status, Status::Optimal, "{what}: oracle {:?}", o.status),
        }
        // Never a wrong Optimal, whatever the oracle managed.
        if sol.status == Status::Optimal {
            assert!(
                max_violation(&p, ws.x()) <= FEAS_TOL,
                "{what}: infeasible point called Optimal"
            );
        }
    }
    eprintln!("unknown feasibility: {infeasible} infeasible, {solved} solved (of 600)");
    assert!(
        infeasible >= 100 && solved >= 100,
        "{infeasible} infeasible, {solved} solved"
    );
}

#[test]
fn the_iteration_cap_is_never_exceeded() {
    let mut rng = Rng(8);
    let mut p = new_qp();
    let mut ws = new_ws();
    let mut hit = 0;
    for k in 0..300 {
        let n = rng.int(5, 50);
        let g = Gen {
            n,
            me: rng.int(0, n / 2),
            mi: rng.int(n, 100),
            cond: 10f64.powf(rng.uniform(0.0, 6.0)),
            bounds: true,
            redundant: rng.chance(0.3),
            push: rng.uniform(5.0, 20.0),
        };
        random_feasible(&mut rng, g, &mut p);
        let cap = rng.int(1, 30) as u32;
        let s = Settings {
            max_iter: cap,
            warm_start: false,
            ..Settings::default()
        };
        let sol = ws.solve(&p, &s);
        assert!(sol.iterations <= cap, "#{k}: {} > {cap}", sol.iterations);
        match sol.status {
            Status::Optimal => {}
            Status::IterationLimit => {
                assert_eq!(sol.iterations, cap, "#{k}");
                hit += 1;
            }
            other => panic!("#{k}: {other:?} on a feasible problem"),
        }
    }
    assert!(hit > 50, "the cap was reached only {hit} times");
}

/// A slowly varying sequence: H, A, A_eq, f, sides and bounds all change a
/// little every tick. Warm and cold solves must agree.
fn warm_sequence(seed: u64, g: Gen, ticks: usize) -> (u64, u64) {
    let mut rng = Rng(seed);
    let mut base = new_qp();
    random_feasible(&mut rng, g, &mut base);
    let n = g.n;
    // Perturbation directions.
    let mut dir = new_qp();
    random_spd(&mut rng, &mut dir, n, 10.0, 1.0);
    let da: Vec<Vec<f64>> = (0..MI)
        .map(|_| (0..n).map(|_| rng.normal()).collect())
        .collect();
    let df: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
    let mut p = new_qp();
    let mut warm = new_ws();
    let mut cold = new_ws();
    let cold_s = Settings {
        warm_start: false,
        ..Settings::default()
    };
    let (mut it_w, mut it_c) = (0u64, 0u64);
    for t in 0..ticks {
        let e = 0.02 * (t as f64 * 0.05).sin();
        *p = (*base).clone();
        let hscale = p.h[0][0].abs().max(1e-3);
        for i in 0..n {
            for j in 0..n {
                p.h[i][j] += e.abs() * hscale * dir.h[i][j];
            }
            p.f[i] += e * 5.0 * df[i];
            p.lb[i] += e;
            p.ub[i] += e;
        }
        for i in 0..p.mi {
            for j in 0..n {
                p.a[i][j] += e * da[i][j];
            }
            p.u[i] += e;
            p.l[i] -= e;
        }
        for i in 0..p.me {
            p.a_eq[i][0] += e * da[i][0];
        }
        let a = warm.solve(&p, &Settings::default());
        let b = cold.solve(&p, &cold_s);
        assert_eq!(a.status, b.status, "tick {t}: warm {a:?} cold {b:?}");
        if b.status != Status::Optimal {
            continue;
        }
        let rel = (a.objective - b.objective).abs() / b.objective.abs().max(1.0);
        assert!(
            rel <= 1e-9,
            "tick {t}: warm {} cold {}",
            a.objective,
            b.objective
        );
        let xn = cold.x().iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (xa, xb) in warm.x().iter().zip(cold.x()) {
            assert!(
                (xa - xb).abs() <= 1e-7 * xn,
                "tick {t}: x differs {xa} {xb}"
            );
        }
        it_w += u64::from(a.iterations);
        it_c += u64::from(b.iterations);
    }
    (it_w, it_c)
}

#[test]
fn warm_started_sequences_match_cold_starts() {
    let mut rng = Rng(9);
    let (mut tw, mut tc) = (0, 0);
    for k in 0..40 {
        let n = if k % 2 == 0 { 18 } else { rng.int(2, 50) };
        let me = if k % 2 == 0 {
            rng.int(6, 14)
        } else {
            rng.int(0, n / 2)
        };
        let g = Gen {
            n,
            me,
            mi: rng.int(0, if k % 2 == 0 { 10 } else { 60 }),
            cond: 10f64.powf(rng.uniform(0.0, 6.0)),
            bounds: true,
            redundant: false,
            push: rng.uniform(1.0, 8.0),
        };
        let (w, c) = warm_sequence(100 + k, g, 100);
        tw += w;
        tc += c;
    }
    eprintln!("warm-start sequences: {tw} iterations warm, {tc} cold");
    assert!(tw < tc, "warm starts should save iterations: {tw} vs {tc}");
}
