//! Replays the committed fuzz corpus of the `qp_solve` target
//! (core/fuzz/corpus/qp_solve/) through the same decoder and invariant checks
//! on stable Rust, so CI keeps every input the fuzzer found interesting.
use std::path::PathBuf;
use walkmimic_core::qp::decode::fuzz_case;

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
