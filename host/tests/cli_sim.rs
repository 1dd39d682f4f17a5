//! `walkmimic sim` and `walkmimic demo` as a user runs them: the JSON's
//! keys, the report's files (metrics, CSV, PNGs), and clear errors.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn walkmimic(args: &[&str]) -> (bool, String, String) {
    walkmimic_in(None, args)
}

fn walkmimic_in(dir: Option<&Path>, args: &[&str]) -> (bool, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_walkmimic"));
    cmd.args(args);
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let out = cmd.output().expect("run walkmimic");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_sim-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short built-in walk with a few steps (1.5 s standing at each end).
const DURATION: &str = "6";

/// One run of both controllers on the built-in human, shared by the tests:
/// (stdout JSON, report directory).
fn both() -> &'static (serde_json::Value, PathBuf) {
    static RUN: OnceLock<(serde_json::Value, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = fresh_dir("both").join("report");
        let d = dir.to_str().unwrap();
        let (ok, out, err) = walkmimic(&[
            "sim",
            "--input",
            "builtin",
            "--duration",
            DURATION,
            "--json",
            "--report",
            d,
        ]);
        assert!(ok, "{err}");
        // --json shows no progress bar
        assert!(!err.contains('%'), "progress on stderr with --json: {err}");
        (serde_json::from_str(&out).expect("stdout is JSON"), dir)
    })
}

const DOCUMENTED: [&str; 9] = [
    "knee_mu",
    "knee_sigma",
    "zmp_margin_min_m",
    "com_height_range_m",
    "body_orientation_error_max_rad",
    "stance_slip_max_m",
    "qp_failures",
    "tick_us_p50",
    "tick_us_max",
];

const EXTRA: [&str; 28] = [
    "knee_std",
    "knee_mu_right",
    "knee_mu_left",
    "knee_mu_after_walk_in",
    "zmp_margin_min_steady_m",
    "tick_us_p99",
    "qp_status",
    "qp_iterations_mean",
    "qp_iterations_max",
    "cascaded_ticks",
    "steps",
    "velocity_limit_scale",
    "step_limit_swing_speed_m_s",
    "step_limit_max_length_m",
    "step_limit_max_width_m",
    "step_limit_max_turn_rad",
    "com_advance_s",
    "balance_k_p",
    "balance_k_c",
    "balance_zmp_filter_s",
    "zmp_back_m",
    "planned_swing_ramp",
    "zmp_change_weight",
    "min_normal_force_share",
    "com_z_velocity_weight",
    "ticks",
    "walking_ticks",
    "input",
];

#[test]
fn sim_json_has_the_documented_keys() {
    let (v, _) = both();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&String> = obj.keys().collect();
    keys.sort();
    assert_eq!(keys, ["conventional", "imitation"]);
    for name in ["imitation", "conventional"] {
        let m = &v[name];
        for key in DOCUMENTED.iter().chain(&EXTRA) {
            assert!(m.get(key).is_some(), "{name}: no key {key}");
        }
        // the controller walked: the metrics are numbers, not nulls
        for key in DOCUMENTED {
            assert!(m[key].is_number(), "{name}.{key} = {}", m[key]);
        }
        assert!(m["qp_failures"].is_u64(), "{name}: qp_failures integral");
        let mu = m["knee_mu"].as_f64().unwrap();
        let mu_r = m["knee_mu_right"].as_f64().unwrap();
        let mu_l = m["knee_mu_left"].as_f64().unwrap();
        assert!((mu - mu_r - mu_l).abs() < 1e-9, "{name}: mu = mu_r + mu_l");
        let sigma = m["knee_sigma"].as_f64().unwrap();
        let std = m["knee_std"].as_f64().unwrap();
        assert!(
            (std * std - sigma).abs() < 1e-9,
            "{name}: sigma (eq. 17) = std^2"
        );
        assert!(m["tick_us_p50"].as_f64().unwrap() > 0.0);
        assert!(m["tick_us_p50"].as_f64() <= m["tick_us_p99"].as_f64());
        assert!(m["tick_us_p99"].as_f64() <= m["tick_us_max"].as_f64());
        assert_eq!(m["velocity_limit_scale"], 1.0);
        let width = m["step_limit_max_width_m"].as_f64().unwrap();
        assert!(
            (0.34..0.36).contains(&width),
            "{name}: widest step {width} m"
        );
        let length = m["step_limit_max_length_m"].as_f64().unwrap();
        assert!(
            (0.36..0.37).contains(&length),
            "{name}: longest step {length} m"
        );
        // the kinematic plant moves as commanded: no COM advance, the
        // kinematic gains; the ZMP reference starts back, the conventional's
        // further
        assert_eq!(m["com_advance_s"], 0.0);
        assert_eq!(
            (
                m["balance_k_p"].as_f64(),
                m["balance_zmp_filter_s"].as_f64()
            ),
            (Some(1.2), Some(0.1)),
            "{name}"
        );
        let (back, ramp, zmp_change) = match name {
            "imitation" => (0.01, 0.1, 1e4),
            _ => (0.04, 0.3, 0.0),
        };
        assert_eq!(m["zmp_back_m"].as_f64(), Some(back), "{name}");
        assert_eq!(m["planned_swing_ramp"].as_f64(), Some(ramp), "{name}");
        assert_eq!(m["zmp_change_weight"].as_f64(), Some(zmp_change), "{name}");
        let turn = m["step_limit_max_turn_rad"].as_f64().unwrap();
        assert!(
            (turn - std::f64::consts::FRAC_PI_4).abs() < 1e-9,
            "{name}: largest turn {turn} rad"
        );
        assert!(m["steps"]["right"].is_u64() && m["steps"]["left"].is_u64());
        // 6 s of walk and the default tail (3 s: the preview delay, the
        // closing step and 1 s standing) at 1 kHz
        let ticks = m["ticks"].as_u64().unwrap();
        assert!((8980..=9010).contains(&ticks), "{name}: {ticks} ticks");
        let walking = m["walking_ticks"].as_u64().unwrap();
        assert!(
            walking > 4000 && walking < ticks,
            "{name}: {walking} walking ticks"
        );
        let qp: u64 = m["qp_status"]
            .as_object()
            .unwrap()
            .values()
            .map(|c| c.as_u64().unwrap())
            .sum();
        assert_eq!(qp, walking, "{name}: one QP status per walking tick");
        assert!(m["input"].as_str().unwrap().starts_with("builtin"));
    }
}

#[test]
fn report_holds_metrics_csv_and_plots() {
    let (v, dir) = both();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(&metrics, v, "metrics.json is what --json printed");
    for name in [
        "knees.png",
        "foot.png",
        "com_body.png",
        "zmp.png",
        "footprints.png",
    ] {
        let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}: PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "{name}");
        let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!(width, 1400, "{name}");
        assert!(height >= 400, "{name}: height {height}");
        assert!(bytes.len() > 30_000, "{name}: only {} bytes", bytes.len());
    }
}

#[test]
fn csv_has_a_row_per_tick_and_controller() {
    let (v, dir) = both();
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "controller");
    for col in [
        "t",
        "knee_ref_r",
        "knee_ref_l",
        "com_z",
        "zmp_true_x",
        "zmp_plant_y",
        "h_r",
        "contact_l",
        "body_pitch",
        "support_x_min",
    ] {
        assert!(header.contains(&col), "no column {col}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let expected =
        v["imitation"]["ticks"].as_u64().unwrap() + v["conventional"]["ticks"].as_u64().unwrap();
    assert_eq!(rows.len() as u64, expected);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let t = header.iter().position(|c| *c == "t").unwrap();
    let knee = header.iter().position(|c| *c == "knee_ref_r").unwrap();
    let imitation: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "imitation").collect();
    assert_eq!(
        imitation.len() as u64,
        v["imitation"]["ticks"].as_u64().unwrap()
    );
    // time at 1 kHz from zero; the knee reference waits for the delayed
    // pattern (NaN) before it is a number, and is none again once the
    // delayed pattern has passed the person's last sample
    assert_eq!(imitation[0][t], "0");
    assert_eq!(imitation[1000][t], "1");
    assert_eq!(imitation[0][knee], "NaN");
    let finite: Vec<bool> = imitation
        .iter()
        .map(|r| r[knee].parse::<f64>().unwrap().is_finite())
        .collect();
    let first = finite.iter().position(|&f| f).expect("a knee reference");
    let last = finite.iter().rposition(|&f| f).unwrap();
    assert!(
        finite[first..=last].iter().all(|&f| f),
        "a gap in the knee reference"
    );
    assert!(
        last + 1 < finite.len(),
        "the knee reference goes on past the person's end"
    );
}

#[test]
fn text_output_is_a_table_with_the_velocity_limits() {
    let dir = fresh_dir("text");
    let (ok, out, err) = walkmimic_in(
        Some(&dir),
        &[
            "sim",
            "--input",
            "builtin",
            "--duration",
            DURATION,
            "--controller",
            "conventional",
            "--zmp-noise",
            "0.002",
            "--zmp-delay-ms",
            "5",
            "--velocity-limit-scale",
            "2",
        ],
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("conventional") && !out.contains("imitation"),
        "{out}"
    );
    for row in [
        "knee mu",
        "ZMP margin min",
        "COM height range",
        "QP failures",
        "tick p50",
    ] {
        assert!(out.contains(row), "no row {row}: {out}");
    }
    assert!(
        out.contains("joint velocity limits: 2 x the URDF's"),
        "{out}"
    );
    assert!(out.contains("noise 0.002 m, delay 5 ms"), "{out}");
    // no --report: nothing written
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn demo_writes_the_report_and_prints_the_summary() {
    let dir = fresh_dir("demo");
    let (ok, out, err) = walkmimic_in(Some(&dir), &["demo", "--duration", DURATION]);
    assert!(ok, "{err}");
    assert!(
        out.contains("imitation") && out.contains("conventional"),
        "{out}"
    );
    assert!(
        out.contains("knee mu") && out.contains("joint velocity limits"),
        "{out}"
    );
    let report = dir.join("walkmimic-report");
    for f in [
        "metrics.json",
        "timeseries.csv",
        "knees.png",
        "footprints.png",
    ] {
        assert!(report.join(f).is_file(), "no {f} in {}", report.display());
    }
}

#[test]
fn missing_input_is_a_clear_error() {
    let (ok, out, err) = walkmimic(&["sim", "--input", "/nonexistent/walk.bvh", "--json"]);
    assert!(!ok);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("/nonexistent/walk.bvh") && err.contains("no such file"),
        "{err}"
    );
}

#[test]
fn unknown_format_and_bad_options_name_the_value() {
    let dir = fresh_dir("bad");
    let txt = dir.join("walk.txt");
    std::fs::write(&txt, "hello").unwrap();
    let (ok, _, err) = walkmimic(&["sim", "--input", txt.to_str().unwrap()]);
    assert!(!ok && err.contains("walk.txt"), "{err}");
    for (args, needle) in [
        (vec!["--zmp-delay-ms", "100"], "--zmp-delay-ms 100"),
        (vec!["--zmp-noise=-1"], "--zmp-noise -1"),
        (
            vec!["--velocity-limit-scale", "0"],
            "--velocity-limit-scale 0",
        ),
        (vec!["--duration", "2"], "duration = 2 s"),
        (vec!["--cadence", "500"], "cadence = 500"),
    ] {
        let mut a = vec!["sim", "--input", "builtin"];
        a.extend(args);
        let (ok, _, err) = walkmimic(&a);
        assert!(!ok, "{a:?} accepted");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
    let (ok, _, err) = walkmimic(&[
        "sim",
        "--input",
        txt.to_str().unwrap(),
        "--step-length",
        "0.3",
    ]);
    assert!(
        !ok && err.contains("--step-length applies only to --input builtin"),
        "{err}"
    );
}

#[test]
fn standing_input_stands_and_a_push_names_what_it_needs() {
    // the person standing still: both controllers stand on the kinematic
    // plant, balanced throughout
    let (ok, out, err) = walkmimic(&["sim", "--input", "standing", "--duration", "3", "--json"]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    for mode in ["imitation", "conventional"] {
        let m = &j[mode];
        assert!(
            m["zmp_margin_min_m"].as_f64().unwrap() > 0.01,
            "{mode}: {m}"
        );
        assert_eq!(m["qp_failures"], 0, "{mode}: {m}");
    }
    for (args, needle) in [
        (
            vec!["--push", "4,0.1,0,365"],
            "--push acts on MuJoCo physics",
        ),
        (
            vec!["--no-balance-feedback"],
            "--no-balance-feedback acts on MuJoCo",
        ),
        (
            vec!["--physics", "mujoco", "--push", "4,0.1,365"],
            "3 numbers, not 4",
        ),
        (
            vec!["--physics", "mujoco", "--push", "-1,0.1,0,365"],
            "must be finite and not negative",
        ),
        (
            vec!["--physics", "mujoco", "--push", "4,x,0,365"],
            "invalid float",
        ),
        (vec!["--duration", "0"], "duration = 0 s"),
        (
            vec!["--cadence", "90"],
            "--cadence applies only to --input builtin",
        ),
    ] {
        let mut a = vec!["sim", "--input", "standing"];
        a.extend(args);
        let (ok, _, err) = walkmimic(&a);
        assert!(!ok, "{a:?} accepted");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
}

/// The documented shove from the command line (`cargo test -p walkmimic
/// --features mujoco --test cli_sim`): with the balance feedback the
/// imitation stands it, without it TORO falls (`mujoco_push` holds both
/// controllers to it).
#[cfg(feature = "mujoco")]
#[test]
fn a_shove_from_the_command_line_is_stood_with_the_feedback_only() {
    let shove = [
        "sim",
        "--input",
        "standing",
        "--duration",
        "7",
        "--physics",
        "mujoco",
        "--controller",
        "imitation",
        "--push",
        "4,0.1,0,365",
        "--json",
    ];
    // the imitation's physics report of a run
    let physics = |args: &[&str]| {
        let (ok, out, err) = walkmimic(args);
        assert!(ok, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        j["physics"]["imitation"].clone()
    };
    let p = physics(&shove);
    assert_eq!(p["fell"], false, "{p}");
    assert_eq!(p["balance_feedback"], true);
    assert_eq!(p["push"]["impulse_ns"][1], 36.5, "{p}");
    let mut open = shove.to_vec();
    open.push("--no-balance-feedback");
    let p = physics(&open);
    assert_eq!(p["fell"], true, "{p}");
    assert_eq!(p["balance_feedback"], false);
}
