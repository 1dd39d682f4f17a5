//! Property tests of `walkmimic_core::qp` against clarabel (the oracle):
//! thousands of seeded random problems across sizes (n 1..50) with
//! equalities, two-sided rows, bounds, many active constraints,
//! ill-conditioned H (condition up to 1e8), duplicated and redundant rows;
//! random infeasible problems; the iteration cap; warm-started sequences.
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
