//! SIGTERM mid-walk: `walkmimic run --input FILE --robot kinematic --log
//! FILE` (the command line run in this process, which installs the signal
//! handler) gets SIGTERM while the robot walks: it stops safely (braking
//! within the limits, then holding) and the log is flushed: one CSV row per
//! tick, the last rows at rest, every command within the limits.
//! (One test in this file: the handler is process-wide.)
mod run_common;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};
use std::time::{Duration, Instant};
use walkmimic::lifecycle::Phase;
use walkmimic::safety::DEFAULT_ACCELERATION;
use walkmimic_core::robot::{MODEL, NQ};

#[test]
fn sigterm_mid_walk_stops_safely_and_flushes_the_log() {
    let dir = walkmimic_tests::ScratchDir::new("sigterm");
    let log = dir.join("run.csv");
    let file = walkmimic_tests::mocap_dir().join("dataset-2_walk_normal_001.bvh");
    let args = walkmimic::cli::run::args_from([
        "walkmimic-run",
        "--input",
        file.to_str().unwrap(),
        "--robot",
        "kinematic",
        "--json",
        "--no-mlock",
        "--log",
        log.to_str().unwrap(),
    ])
    .unwrap();
    let watch = Arc::new(AtomicU8::new(0));
    let w2 = watch.clone();
    let h = std::thread::spawn(move || {
        walkmimic::cli::run::execute(args, Some(w2)).map_err(|e| e.to_string())
    });
    // imitating, then 3 s more: the pattern (1.6 s behind) walks
    let deadline = Instant::now() + Duration::from_secs(60);
    while watch.load(Ordering::Relaxed) != Phase::Imitating.code() {
        assert!(
            Instant::now() < deadline && !h.is_finished(),
            "never imitated"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_secs(3));
    // SAFETY: sending a signal to this process.
    assert_eq!(unsafe { libc_kill(std::process::id() as i32, 15) }, 0);
    let j = h.join().unwrap().unwrap();
    println!("{j:#}");
    assert_eq!(j["stop_reason"], "signal");
    assert!(j["stop_message"].as_str().unwrap().contains("SIGTERM"));
    assert_eq!(j["final_phase"], "stopped");
    assert!(j["walking_ticks"].as_u64().unwrap() > 500, "it was walking");
    run_common::assert_within_limits(&j, DEFAULT_ACCELERATION);
    // the log: every tick, flushed, within the limits
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (phase, q0) = (
        col("phase"),
        col(&format!("q_cmd_{}", MODEL.joints[0].name)),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, j["ticks"].as_u64().unwrap());
    assert_eq!(j["log"]["written"], j["ticks"]);
    assert_eq!(j["log"]["dropped"], 0);
    assert_eq!(rows.last().unwrap()[phase], Phase::Stopped.code() as f64);
    let t = col("t");
    let mut prev_v = [0.0; NQ];
    for w in rows.windows(2) {
        let dt = w[1][t] - w[0][t];
        assert!(dt > 0.0);
        for k in 0..NQ {
            let l = &MODEL.joints[k].limits;
            let (a, b) = (w[0][q0 + k], w[1][q0 + k]);
            assert!(b >= l.lower && b <= l.upper);
            // ticks are 1 ms apart unless deadlines were missed; the
            // command advances one period per tick either way
            let v = (b - a) / 1e-3;
            assert!(v.abs() <= l.velocity * (1.0 + 1e-9));
            assert!(((v - prev_v[k]) / 1e-3).abs() <= DEFAULT_ACCELERATION * (1.0 + 1e-6));
            prev_v[k] = v;
        }
    }
    // the last 100 ms at rest
    let n = rows.len();
    for r in &rows[n - 100..] {
        for k in 0..NQ {
            assert_eq!(r[q0 + k], rows[n - 1][q0 + k]);
        }
    }
}

unsafe extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}
