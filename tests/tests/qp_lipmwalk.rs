//! The 10 public LIPMWALK instances of qpbenchmark (`../shared/qp-bench/`,
//! or `WALKMIMIC_QP_BENCH`) solve to within 1e-6 of clarabel's objective,
//! read through the `walkmimic qp` `.npz` reader; and the reader's error
//! paths name what is wrong.
mod qp_common;
use clarabel::solver::SolverStatus;
use qp_common::*;
use std::path::PathBuf;
use walkmimic::cli::qp::{read_npz, solve_file, status_name, to_problem};
use walkmimic_core::qp::{Problem, Settings, Status};

fn bench_dir() -> PathBuf {
    let dir = std::env::var_os("WALKMIMIC_QP_BENCH").map_or_else(
        || walkmimic_tests::workspace_root().join("../shared/qp-bench"),
        PathBuf::from,
    );
    assert!(
        dir.is_dir(),
        "{} is not a directory: the LIPMWALK .npz problems live in ../shared/qp-bench \
         (or set WALKMIMIC_QP_BENCH)",
        dir.display()
    );
    dir
}

#[test]
fn lipmwalk_instances_match_clarabel() {
    let dir = bench_dir();
    let mut count = 0;
    for k in 0..10 {
        let path = dir.join(format!("LIPMWALK{k}.npz"));
        let qp = read_npz(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut p = new_qp();
        to_problem(&qp, &mut p).expect("fits the test capacity");
        let mut ws = new_ws();
        let sol = ws.solve(
            &p,
            &Settings {
                warm_start: false,
                ..Settings::default()
            },
        );
        assert_eq!(sol.status, Status::Optimal, "{}", path.display());
        let o = clarabel(&p);
        assert_eq!(o.status, SolverStatus::Solved, "{}", path.display());
        let rel = (sol.objective - o.obj).abs() / o.obj.abs().max(1.0);
        assert!(
            rel <= 1e-6,
            "{}: {} vs clarabel {}",
            path.display(),
            sol.objective,
            o.obj
        );
        assert!(max_violation(&p, ws.x()) <= 1e-8, "{}", path.display());
        let (stat, comp) = kkt(&p, &ws);
        assert!(
            stat <= 1e-6 && comp <= 1e-6,
            "{}: KKT {stat:e} {comp:e}",
            path.display()
        );
        // The CLI path gives the same answer.
        let r = solve_file(&path, None).expect("solve_file");
        assert_eq!(status_name(&r.status), "Optimal");
        assert!((r.objective - sol.objective).abs() <= 1e-12 * sol.objective.abs().max(1.0));
        assert!(r.solve_us > 0.0 && r.iterations == sol.iterations);
        eprintln!(
            "LIPMWALK{k}: n {} rows {} obj {:.12e} (clarabel {:.12e}) iters {}",
            p.n, p.mi, sol.objective, o.obj, sol.iterations
        );
        count += 1;
    }
    assert_eq!(count, 10);
}

#[test]
fn reader_errors_name_the_problem() {
    let dir = walkmimic_tests::ScratchDir::new("qp-npz");
    let bad = dir.join("garbage.npz");
    std::fs::write(&bad, b"not a zip archive").unwrap();
    let e = read_npz(&bad).unwrap_err();
    assert!(e.contains("garbage.npz"), "{e}");
    let missing = dir.join("missing.npz");
    assert!(read_npz(&missing).unwrap_err().contains("missing.npz"));
    // Too large for a small instantiation: an error naming the sizes.
    let qp = read_npz(&bench_dir().join("LIPMWALK0.npz")).unwrap();
    let mut small = Box::new(Problem::<8, 1, 8>::new());
    let e = to_problem(&qp, &mut small).unwrap_err();
    assert!(e.contains("n = 16") && e.contains("capacity"), "{e}");
}
