//! Replays the committed fuzz corpus of the `qp_solve` target
//! (core/fuzz/corpus/qp_solve/) through the same decoder and invariant checks
//! on stable Rust, so CI keeps every input the fuzzer found interesting.
mod qp_common;
use clarabel::solver::SolverStatus;
use qp_common::*;
use std::path::PathBuf;
use walkmimic_core::qp::decode::{FUZZ_ME, FUZZ_MI, FUZZ_N, decode_problem, fuzz_case};
use walkmimic_core::qp::{Problem, Settings, Status, Workspace};

fn corpus_dir() -> PathBuf {
    walkmimic_tests::workspace_root().join("core/fuzz/corpus/qp_solve")
}

#[test]
fn every_corpus_input_keeps_the_invariants() {
    let dir = corpus_dir();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e} (the committed fuzz corpus)", dir.display()))
        .map(|e| e.expect("corpus entry").path())
        .collect();
    files.sort();
    assert!(
        files.len() >= 50,
        "only {} corpus files in {}",
        files.len(),
        dir.display()
    );
    let mut statuses = std::collections::BTreeMap::<String, usize>::new();
    for f in &files {
        let bytes = std::fs::read(f).expect("corpus file");
        match fuzz_case(&bytes) {
            Ok(sol) => {
                let key = format!("{:?}", sol.status);
                let key = key.split(['(', ' ']).next().unwrap_or("").to_string();
                *statuses.entry(key).or_default() += 1;
            }
            Err(e) => panic!("{}: {e}", f.display()),
        }
    }
    eprintln!("{} corpus inputs: {statuses:?}", files.len());
    // The corpus exercises more than the input checks.
    assert!(
        statuses.get("Optimal").copied().unwrap_or(0) > 0,
        "{statuses:?}"
    );
}

/// The corpus inputs with small values (not raw bit patterns) against
/// clarabel: never an `Optimal` that is infeasible or that clarabel
/// certifies infeasible, never an `Infeasible` where clarabel solves, and
/// the same objective where both solve.
#[test]
fn corpus_inputs_agree_with_clarabel() {
    let dir = corpus_dir();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("corpus entry").path())
        .collect();
    files.sort();
    let (mut both, mut infeasible) = (0, 0);
    for f in &files {
        let bytes = std::fs::read(f).expect("corpus file");
        if bytes.get(3).is_none_or(|fl| fl & 2 != 0) {
            continue; // raw f64 bit patterns: extreme magnitudes
        }
        let mut p = Box::new(Problem::<FUZZ_N, FUZZ_ME, FUZZ_MI>::new());
        decode_problem(&bytes, &mut p);
        // Sides at +inf below or -inf above are infeasible for us and
        // "no side" for the oracle adapter: skip them.
        let odd = (0..p.mi).any(|i| p.l[i] == f64::INFINITY || p.u[i] == f64::NEG_INFINITY)
            || (0..p.n).any(|j| p.lb[j] == f64::INFINITY || p.ub[j] == f64::NEG_INFINITY);
        if odd {
            continue;
        }
        let mut ws = Box::new(Workspace::<FUZZ_N, FUZZ_ME, FUZZ_MI>::new());
        let sol = ws.solve(
            &p,
            &Settings {
                max_iter: 100,
                ..Settings::default()
            },
        );
        if !matches!(sol.status, Status::Optimal | Status::Infeasible) {
            continue;
        }
        let mut q = new_qp();
        q.n = p.n;
        q.me = p.me;
        q.mi = p.mi;
        for i in 0..p.n {
            q.h[i][..p.n].copy_from_slice(&p.h[i][..p.n]);
            q.f[i] = p.f[i];
            q.lb[i] = p.lb[i];
            q.ub[i] = p.ub[i];
        }
        for i in 0..p.me {
            q.a_eq[i][..p.n].copy_from_slice(&p.a_eq[i][..p.n]);
            q.b_eq[i] = p.b_eq[i];
        }
        for i in 0..p.mi {
            q.a[i][..p.n].copy_from_slice(&p.a[i][..p.n]);
            q.l[i] = p.l[i];
            q.u[i] = p.u[i];
        }
        let what = f.display();
        let o = clarabel(&q);
        match (sol.status, o.status) {
            (Status::Optimal, SolverStatus::PrimalInfeasible) => {
                panic!("{what}: Optimal, clarabel certifies infeasibility")
            }
            (Status::Infeasible, SolverStatus::Solved) => {
                panic!("{what}: Infeasible, clarabel solves (obj {})", o.obj)
            }
            (Status::Optimal, SolverStatus::Solved) => {
                let rel = (sol.objective - o.obj).abs() / o.obj.abs().max(1.0);
                assert!(
                    rel <= 1e-6,
                    "{what}: objective {} vs clarabel {}",
                    sol.objective,
                    o.obj
                );
                both += 1;
            }
            (Status::Infeasible, SolverStatus::PrimalInfeasible) => infeasible += 1,
            _ => {}
        }
        if sol.status == Status::Optimal {
            assert!(
                max_violation(&q, ws.x()) <= 1e-8,
                "{what}: infeasible point called Optimal"
            );
        }
    }
    eprintln!("corpus vs clarabel: {both} solved by both, {infeasible} infeasible for both");
    assert!(both > 100 && infeasible > 100, "{both} {infeasible}");
}

/// Debug aid: `QP_FUZZ_INPUT=path cargo test ... replay_one -- --ignored`.
#[test]
#[ignore]
fn replay_one() {
    let path = std::env::var("QP_FUZZ_INPUT").expect("QP_FUZZ_INPUT");
    let bytes = std::fs::read(&path).expect("input");
    let mut p = Box::new(walkmimic_core::qp::Problem::<12, 8, 16>::new());
    walkmimic_core::qp::decode::decode_problem(&bytes, &mut p);
    eprintln!("{p:?}");
    let mut ws = Box::new(walkmimic_core::qp::Workspace::<12, 8, 16>::new());
    let s = walkmimic_core::qp::Settings {
        max_iter: 100,
        ..Default::default()
    };
    let a = ws.solve(&p, &s);
    eprintln!("cold {a:?} x {:?}", ws.x());
    let b = ws.solve(&p, &s);
    eprintln!("warm {b:?} x {:?}", ws.x());
    eprintln!("{:?}", fuzz_case(&bytes));
}
