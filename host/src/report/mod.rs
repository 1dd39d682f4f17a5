//! Reports of simulation runs: the metrics as JSON, the time series as CSV,
//! a summary table, and PNG plots in the spirit of \[P\] Fig. 6 to 9
//! (behind the `plot` feature).
//!
//! A report directory holds
//! - `metrics.json`: `{"imitation": {...}, "conventional": {...}}`, one
//!   object per controller that ran (see [`controller_json`] for the keys);
//! - `timeseries.csv`: one row per tick and controller, first column the
//!   controller (see [`CSV_FILE`] and [`csv_header`]); NaN where the
//!   controller was still waiting for the delayed pattern;
//! - `knees.png`, `foot.png`, `com_body.png`, `zmp.png`, `footprints.png`
//!   (see [`plot`]).
use crate::safety::DEFAULT_ACCELERATION;
use crate::sim::{SimResult, TickRecord};
use serde_json::{Map, Value, json};
use std::io::Write;
use std::path::{Path, PathBuf};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

#[cfg(feature = "plot")]
pub mod plot;

/// Name of the metrics file.
pub const METRICS_FILE: &str = "metrics.json";
/// Name of the time-series file.
pub const CSV_FILE: &str = "timeseries.csv";

/// One controller's run, as the report sees it.
pub struct Run {
    /// What the runner returned.
    pub result: SimResult,
    /// The plant's noiseless ZMP after each tick's command (same length as
    /// `result.ticks`, or empty when the joint interface does not know it).
    pub zmp_plant: Vec<[f64; 2]>,
    /// The plant's COM after each tick's command (same length as
    /// `result.ticks`, or empty).
    pub com_plant: Vec<[f64; 3]>,
}

impl Run {
    /// The controller's name: `imitation` or `conventional`.
    pub fn name(&self) -> &'static str {
        mode_name(self.result.mode)
    }
}

/// `imitation` or `conventional`.
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Imitation => "imitation",
        Mode::Conventional => "conventional",
    }
}

/// What was run, for the record.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The input: a file path or a description of the built-in human.
    pub input: String,
    /// Standard deviation of the ZMP sensor noise (m).
    pub zmp_noise_m: f64,
    /// Delay of the ZMP measurement (ms).
    pub zmp_delay_ms: f64,
}

/// Why a report could not be written.
#[derive(Debug)]
pub enum ReportError {
    /// A file or directory could not be written.
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Nothing to report.
    NoRuns,
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
            ReportError::Plot { path, message } => {
                write!(f, "cannot draw {}: {message}", path.display())
            }
            ReportError::NoRuns => write!(f, "no controller runs to report"),
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReportError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A JSON number, or `null` when not finite.
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The metrics of one run as a JSON object. The documented keys
/// (`knee_mu`, `knee_sigma` = \[P\] eq. 17 as printed, `zmp_margin_min_m`,
/// `com_height_range_m`, `body_orientation_error_max_rad`,
/// `stance_slip_max_m`, `qp_failures`, `tick_us_p50`, `tick_us_max`) come
/// with the standard deviation `knee_std`, μ per knee and from the robot's
/// first lift-off on (`knee_mu_after_walk_in`), the steady ZMP margin,
/// joint margins, QP status counts and iteration statistics, steps per foot,
/// the velocity limit scale and the run's settings. Values that are not
/// finite (nothing measured) are `null`.
pub fn controller_json(run: &Run, info: &RunInfo) -> Value {
    let r = &run.result;
    let m = &r.metrics;
    let us = |ns: u64| ns as f64 / 1000.0;
    let walking = r.ticks.iter().filter(|t| t.walking).count();
    let dt = tick_dt(&r.ticks);
    let statuses: Map<String, Value> = r
        .statuses
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    let iter_mean = if m.ticks > 0 {
        m.qp_iterations as f64 / m.ticks as f64
    } else {
        f64::NAN
    };
    let acc = r.acceleration_stats(DEFAULT_ACCELERATION);
    // (two objects: one `json!` of every key exceeds the macro's recursion limit)
    let mut v = json!({
        "knee_mu": num(m.knee_mu()),
        "knee_sigma": num(m.knee_sigma_printed()),
        "knee_std": num(m.knee_std()),
        "knee_mu_right": num(m.knee_mu_of(0)),
        "knee_mu_left": num(m.knee_mu_of(1)),
        "knee_time_s": num(m.knee_time()),
        "zmp_margin_min_m": num(m.zmp_margin_min),
        "zmp_margin_min_steady_m": num(m.zmp_margin_min_steady),
        "zmp_balanced_fraction": num(m.zmp_balanced_fraction()),
        "com_height_range_m": num(if m.com_height_max >= m.com_height_min { m.com_height_range() } else { f64::NAN }),
        "com_height_min_m": num(m.com_height_min),
        "com_height_max_m": num(m.com_height_max),
        "body_orientation_error_max_rad": num(m.body_orientation_error_max),
        "stance_slip_max_m": num(m.stance_slip_max),
        "knee_min_rad": num(m.knee_min),
        "joint_limit_margin_min_rad": num(m.joint_limit_margin_min),
        "velocity_limit_margin_min": num(m.velocity_limit_margin_min),
        "joint_velocity_jump_max_rad_s": num(m.joint_velocity_jump_max),
        "joint_acceleration_max_rad_s2": num(acc.max),
        "joint_acceleration_p99_rad_s2": num(acc.p99),
        "acceleration_limit_rad_s2": num(DEFAULT_ACCELERATION),
        "ticks_over_acceleration_limit": acc.over,
        "qp_failures": m.qp_failures,
        "qp_ticks": m.ticks,
        "cascaded_ticks": m.cascaded_ticks,
        "qp_iterations_mean": num(iter_mean),
        "qp_iterations_max": m.qp_iterations_max,
        "qp_status": Value::Object(statuses),
        "tick_us_p50": us(r.tick_ns[0]),
        "tick_us_p99": us(r.tick_ns[1]),
        "tick_us_max": us(r.tick_ns[2]),
        "steps": {"right": r.steps[0], "left": r.steps[1]},
        "velocity_limit_scale": num(r.velocity_limit_scale),
        "step_limit_swing_speed_m_s": num(r.step_limit.swing_speed),
        "step_limit_max_width_m": num(r.step_limit.max_width),
        "ticks": r.ticks.len(),
        "walking_ticks": walking,
        "duration_s": num(r.ticks.len() as f64 * dt),
        "input": info.input,
        "zmp_noise_m": num(info.zmp_noise_m),
        "zmp_delay_ms": num(info.zmp_delay_ms),
    });
    v["knee_mu_after_walk_in"] = num(m.knee_mu_after_walk_in());
    v["step_limit_max_turn_rad"] = num(r.step_limit.max_turn);
    v["step_limit_max_length_m"] = num(r.step_limit.max_length);
    let (tracker, balance) = (&r.params.tracker, &r.params.tracker.balance);
    v["com_advance_s"] = num(tracker.com_advance);
    v["balance_k_p"] = num(balance.k_p);
    v["balance_k_c"] = num(balance.k_c);
    v["balance_zmp_filter_s"] = num(balance.zmp_filter);
    v["zmp_back_m"] = num(r.params.pattern.zmp.back);
    v["planned_swing_ramp"] = num(tracker.planned_swing_ramp);
    // an imitation cost; the conventional QP has none
    v["zmp_change_weight"] = num(match r.params.mode {
        Mode::Imitation => tracker.qp.w_zmp_change,
        Mode::Conventional => 0.0,
    });
    // settings of the imitation QP alone (its ZMP rows' normal-force row,
    // its vertical COM damping): null for the conventional baseline
    let imitation_only = |x: f64| match r.params.mode {
        Mode::Imitation => num(x),
        Mode::Conventional => Value::Null,
    };
    v["min_normal_force_share"] = imitation_only(tracker.qp.min_normal_force_share);
    v["com_z_velocity_weight"] = imitation_only(tracker.qp.w_com_z_velocity);
    v
}

/// `{"imitation": {...}, "conventional": {...}}` for the runs given.
pub fn summary_json(runs: &[Run], info: &RunInfo) -> Value {
    let mut map = Map::new();
    for run in runs {
        map.insert(run.name().to_string(), controller_json(run, info));
    }
    Value::Object(map)
}

/// The control period of a run (from its first two ticks; 1 ms if fewer).
fn tick_dt(ticks: &[TickRecord]) -> f64 {
    match ticks {
        [a, b, ..] if b.t > a.t => b.t - a.t,
        _ => 0.001,
    }
}

/// The CSV header: `controller`, then the [`TickRecord`] fields flattened
/// (`q_<joint>`, `qd_<joint>`, `_r`/`_l` per foot, `_x`/`_y`/`_z`), then
/// `zmp_plant_x/y` (the plant's noiseless ZMP), `support_x_min` ..
/// `support_y_max` (the extent of the support polygon of the feet in
/// contact) and `com_plant_x/y/z` (the plant's COM).
pub fn csv_header() -> String {
    let mut cols: Vec<String> = ["controller", "t", "t_pattern", "walking", "support"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for j in MODEL.joints.iter() {
        cols.push(format!("q_{}", j.name));
    }
    for j in MODEL.joints.iter() {
        cols.push(format!("qd_{}", j.name));
    }
    for c in [
        "knee_ref_r",
        "knee_ref_l",
        "com_x",
        "com_y",
        "com_z",
        "com_ref_x",
        "com_ref_y",
        "zmp_ref_x",
        "zmp_ref_y",
        "zmp_measured_x",
        "zmp_measured_y",
        "zmp_command_x",
        "zmp_command_y",
        "zmp_true_x",
        "zmp_true_y",
        "sole_r_x",
        "sole_r_y",
        "sole_r_z",
        "sole_l_x",
        "sole_l_y",
        "sole_l_z",
        "sole_yaw_r",
        "sole_yaw_l",
        "h_r",
        "h_l",
        "contact_r",
        "contact_l",
        "body_roll",
        "body_pitch",
        "body_yaw",
        "body_error",
        "zmp_margin",
        "iterations",
        "cascaded",
        "fallback",
        "relaxed",
        "com_height_released",
        "zmp_released",
        "zmp_widening",
        "com_relaxed",
        "swing_foot_relaxed",
        "acceleration_scale",
        "loaded_r",
        "loaded_l",
        "tick_ns",
        "zmp_plant_x",
        "zmp_plant_y",
        "support_x_min",
        "support_x_max",
        "support_y_min",
        "support_y_max",
        "com_plant_x",
        "com_plant_y",
        "com_plant_z",
    ] {
        cols.push(c.to_string());
    }
    cols.join(",")
}

/// Number of columns of [`csv_header`].
pub fn csv_columns() -> usize {
    5 + 2 * NQ + 54
}

/// The axis-aligned extent `[x_min, x_max, y_min, y_max]` of the support
/// polygon of the feet in contact at a tick (NaN when the soles are not
/// known or no foot is in contact).
pub fn support_extent(t: &TickRecord) -> [f64; 4] {
    let poly = &t.support_polygon;
    let mut e = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for v in poly.vertices.iter().take(poly.len) {
        e[0] = e[0].min(v[0]);
        e[1] = e[1].max(v[0]);
        e[2] = e[2].min(v[1]);
        e[3] = e[3].max(v[1]);
    }
    if e[0] > e[1] {
        return [f64::NAN; 4];
    }
    e
}

/// `x` with six decimals, trailing zeros dropped; `NaN`, `inf`, `-inf`
/// for the non-finite.
fn push_number(line: &mut String, x: f64) {
    if x.is_nan() {
        line.push_str("NaN");
        return;
    }
    if x.is_infinite() {
        line.push_str(if x > 0.0 { "inf" } else { "-inf" });
        return;
    }
    let s = format!("{x:.6}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    line.push_str(if s == "-0" { "0" } else { s });
}

/// Writes the time series of `runs` as CSV to `out`; returns the number of
/// data rows.
pub fn write_csv_to(out: &mut impl Write, runs: &[Run]) -> std::io::Result<usize> {
    writeln!(out, "{}", csv_header())?;
    let mut rows = 0;
    for run in runs {
        let name = run.name();
        for (k, t) in run.result.ticks.iter().enumerate() {
            let mut line = String::with_capacity(1024);
            let mut put = |x: f64| {
                line.push(',');
                push_number(&mut line, x);
            };
            put(t.t);
            put(t.t_pattern);
            put(f64::from(u8::from(t.walking)));
            put(f64::from(t.support));
            t.q.iter().for_each(|&x| put(x));
            t.qd.iter().for_each(|&x| put(x));
            t.knee_ref.iter().for_each(|&x| put(x));
            t.com.iter().for_each(|&x| put(x));
            t.com_ref.iter().for_each(|&x| put(x));
            t.zmp_ref.iter().for_each(|&x| put(x));
            t.zmp_measured.iter().for_each(|&x| put(x));
            t.zmp_command.iter().for_each(|&x| put(x));
            t.zmp_true.iter().for_each(|&x| put(x));
            t.soles.iter().flatten().for_each(|&x| put(x));
            t.sole_yaw.iter().for_each(|&x| put(x));
            t.h.iter().for_each(|&x| put(x));
            t.contact.iter().for_each(|&c| put(f64::from(u8::from(c))));
            t.body_rpy.iter().for_each(|&x| put(x));
            put(t.body_error);
            put(t.zmp_margin);
            put(f64::from(t.iterations));
            put(f64::from(u8::from(t.cascaded)));
            put(f64::from(u8::from(t.fallback)));
            put(f64::from(u8::from(t.relaxed)));
            put(f64::from(u8::from(t.com_height_released)));
            put(f64::from(u8::from(t.zmp_released)));
            put(t.zmp_widening);
            put(f64::from(u8::from(t.com_relaxed)));
            put(f64::from(u8::from(t.swing_foot_relaxed)));
            put(t.acceleration_scale);
            put(f64::from(u8::from(t.loaded[0])));
            put(f64::from(u8::from(t.loaded[1])));
            put(t.tick_ns as f64);
            let zp = run.zmp_plant.get(k).copied().unwrap_or([f64::NAN; 2]);
            zp.iter().for_each(|&x| put(x));
            support_extent(t).iter().for_each(|&x| put(x));
            let cp = run.com_plant.get(k).copied().unwrap_or([f64::NAN; 3]);
            cp.iter().for_each(|&x| put(x));
            writeln!(out, "{name}{line}")?;
            rows += 1;
        }
    }
    Ok(rows)
}

/// Writes [`CSV_FILE`]-style output to `path`; returns the number of rows.
pub fn write_csv(path: &Path, runs: &[Run]) -> Result<usize, ReportError> {
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let mut w = std::io::BufWriter::new(file);
    let rows = write_csv_to(&mut w, runs).map_err(io_err(path))?;
    w.flush().map_err(io_err(path))?;
    Ok(rows)
}

/// Writes the whole report into `dir` (created if missing): the metrics,
/// the CSV and (with the `plot` feature) the plots. Returns the files
/// written.
pub fn write_report(dir: &Path, runs: &[Run], info: &RunInfo) -> Result<Vec<PathBuf>, ReportError> {
    if runs.is_empty() {
        return Err(ReportError::NoRuns);
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut files = Vec::new();
    let metrics = dir.join(METRICS_FILE);
    let text =
        serde_json::to_string_pretty(&summary_json(runs, info)).map_err(|e| ReportError::Io {
            path: metrics.clone(),
            source: std::io::Error::other(e),
        })?;
    std::fs::write(&metrics, text + "\n").map_err(io_err(&metrics))?;
    files.push(metrics);
    let csv = dir.join(CSV_FILE);
    write_csv(&csv, runs)?;
    files.push(csv);
    #[cfg(feature = "plot")]
    files.extend(plot::write_all(dir, runs)?);
    Ok(files)
}

/// A share as a percentage with two decimals, rounded down: 100.00 only
/// when nothing is missing (99.996 % rounded would print as the 100 % of a
/// run whose steady ZMP left the feet on one tick of 25 000); `-` when not
/// finite.
fn percent_down(share: f64) -> String {
    if share.is_finite() {
        // the 1e-9 keeps 0.29 (2 899.999… in binary) at 29.00
        format!("{:.2}", (share * 1e4 + 1e-9).floor() / 1e2)
    } else {
        "-".to_string()
    }
}

/// A plain-text table of the main metrics, one column per controller,
/// with the joint velocity limits used.
pub fn summary_table(runs: &[Run]) -> String {
    let mut s = String::new();
    let f = |x: f64, prec: usize| -> String {
        if x.is_finite() && x.abs() >= 1e4 {
            format!("{x:.3e}")
        } else if x.is_finite() {
            format!("{x:.prec$}")
        } else {
            "-".to_string()
        }
    };
    s.push_str(&format!("{:<34}", "metric"));
    for r in runs {
        s.push_str(&format!("{:>20}", r.name()));
    }
    s.push('\n');
    type Row = (&'static str, Box<dyn Fn(&Run) -> String>);
    let rows: Vec<Row> = vec![
        (
            "knee mu, eq. 16 (rad)",
            Box::new(move |r| f(r.result.metrics.knee_mu(), 4)),
        ),
        (
            "knee sigma, eq. 17 as printed",
            Box::new(move |r| f(r.result.metrics.knee_sigma_printed(), 4)),
        ),
        (
            "knee std (rad)",
            Box::new(move |r| f(r.result.metrics.knee_std(), 4)),
        ),
        (
            "knee mu right / left (rad)",
            Box::new(move |r| {
                format!(
                    "{} / {}",
                    f(r.result.metrics.knee_mu_of(0), 3),
                    f(r.result.metrics.knee_mu_of(1), 3)
                )
            }),
        ),
        (
            "ZMP margin min (m)",
            Box::new(move |r| f(r.result.metrics.zmp_margin_min, 4)),
        ),
        (
            "ZMP margin min, steady (m)",
            Box::new(move |r| f(r.result.metrics.zmp_margin_min_steady, 4)),
        ),
        (
            "steady ticks with ZMP 1 cm inside (%)",
            Box::new(move |r| percent_down(r.result.metrics.zmp_balanced_fraction())),
        ),
        (
            "COM height range (m)",
            Box::new(move |r| {
                let m = &r.result.metrics;
                f(
                    if m.com_height_max >= m.com_height_min {
                        m.com_height_range()
                    } else {
                        f64::NAN
                    },
                    4,
                )
            }),
        ),
        (
            "body orientation error max (deg)",
            Box::new(move |r| f(r.result.metrics.body_orientation_error_max.to_degrees(), 2)),
        ),
        (
            "stance slip max (m)",
            Box::new(move |r| f(r.result.metrics.stance_slip_max, 4)),
        ),
        (
            "joint acc. max / p99 (rad/s^2)",
            Box::new(move |r| {
                let a = r.result.acceleration_stats(DEFAULT_ACCELERATION);
                format!("{} / {}", f(a.max, 0), f(a.p99, 0))
            }),
        ),
        (
            "ticks over the run's acc. limit (%)",
            Box::new(move |r| {
                let a = r.result.acceleration_stats(DEFAULT_ACCELERATION);
                f(100.0 * a.over as f64 / a.ticks.max(1) as f64, 1)
            }),
        ),
        (
            "QP failures / QP ticks",
            Box::new(|r| {
                format!(
                    "{} / {}",
                    r.result.metrics.qp_failures, r.result.metrics.ticks
                )
            }),
        ),
        (
            "QP iterations max",
            Box::new(|r| r.result.metrics.qp_iterations_max.to_string()),
        ),
        (
            "tick p50 / max (us)",
            Box::new(|r| {
                format!(
                    "{:.1} / {:.1}",
                    r.result.tick_ns[0] as f64 / 1000.0,
                    r.result.tick_ns[2] as f64 / 1000.0
                )
            }),
        ),
        (
            "steps right / left",
            Box::new(|r| format!("{} / {}", r.result.steps[0], r.result.steps[1])),
        ),
    ];
    for (label, cell) in rows {
        s.push_str(&format!("{label:<34}"));
        for r in runs {
            s.push_str(&format!("{:>20}", cell(r)));
        }
        s.push('\n');
    }
    let mut scales: Vec<f64> = runs.iter().map(|r| r.result.velocity_limit_scale).collect();
    scales.dedup();
    let knee = ROBOT.legs[0].knee;
    let knee_limit = MODEL
        .joints
        .get(knee)
        .map_or(f64::NAN, |j| j.limits.velocity);
    for scale in scales {
        s.push_str(&format!(
            "joint velocity limits: {scale} x the URDF's (knee {:.2} rad/s)\n",
            knee_limit * scale
        ));
    }
    let has = |m: Mode| runs.iter().any(|r| r.result.mode == m);
    let mut acc = Vec::new();
    if has(Mode::Imitation) {
        acc.push(format!(
            "the imitation QP bounds its command to {DEFAULT_ACCELERATION} rad/s^2 where it can (a tick infeasible within that widens the bound: the ticks over the limit above)"
        ));
    }
    if has(Mode::Conventional) {
        acc.push("the conventional QP (all equalities) has no room for a bound".to_string());
    }
    s.push_str(&format!(
        "joint accelerations: {}; `walkmimic run` shapes every command to {DEFAULT_ACCELERATION} rad/s^2\n",
        acc.join("; ")
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use walkmimic_core::control::balance::SupportPolygon;
    use walkmimic_core::metrics::Metrics;

    fn waiting(t: f64) -> TickRecord {
        TickRecord {
            tick_ns: 10_000,
            ..TickRecord::new(t)
        }
    }

    fn walking(t: f64) -> TickRecord {
        let s = (t * 3.0).sin();
        TickRecord {
            t_pattern: t - 0.1,
            walking: true,
            knee_ref: [0.3 + 0.2 * s, 0.3 - 0.2 * s],
            com: [0.1 * t, 0.02 * s, 0.9],
            com_ref: [0.1 * t, 0.02 * s],
            zmp_ref: [0.1 * t, 0.05 * s],
            // a wild value now and then, like a chattering controller's
            zmp_measured: [
                0.1 * t,
                if (t * 1000.0) as i64 % 7 == 0 {
                    1e9
                } else {
                    0.05 * s
                },
            ],
            zmp_true: [0.1 * t, 0.05 * s],
            soles: [[0.1 * t, -0.1, 0.01 * s.max(0.0)], [0.1 * t, 0.1, 0.0]],
            sole_yaw: [0.0, 0.0],
            h: [s.abs(), 1.0],
            contact: [s < 0.5, true],
            support_polygon: {
                let (r, l) = (ROBOT.legs[0].sole, ROBOT.legs[1].sole);
                let left = (l, [0.1 * t, 0.1], 0.0);
                if s < 0.5 {
                    SupportPolygon::from_soles(&[(r, [0.1 * t, -0.1], 0.0), left])
                } else {
                    SupportPolygon::from_soles(&[left])
                }
            },
            support: u8::from(s > 0.5) * 2,
            body_rpy: [0.01 * s, 0.0, 0.0],
            body_error: 0.01,
            zmp_margin: 0.02,
            iterations: 3,
            ..waiting(t)
        }
    }

    fn run(mode: Mode, ticks: Vec<TickRecord>) -> Run {
        let n = ticks.len();
        Run {
            result: SimResult {
                mode,
                ticks,
                metrics: Metrics::new(),
                statuses: vec![("optimal".into(), 3)],
                tick_ns: [10_000, 20_000, 30_000],
                steps: [0, 0],
                velocity_limit_scale: 1.0,
                step_limit: walkmimic_core::pattern::StepLimit {
                    swing_speed: 0.84,
                    max_length: 0.368,
                    min_width: 0.15,
                    max_width: 0.35,
                    max_turn: 0.785,
                },
                params: walkmimic_core::control::controller::ControllerParams::new(mode),
            },
            zmp_plant: vec![[f64::NAN; 2]; n],
            com_plant: Vec::new(),
        }
    }

    fn info() -> RunInfo {
        RunInfo {
            input: "synthetic".into(),
            zmp_noise_m: 0.0,
            zmp_delay_ms: 0.0,
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("walkmimic-report-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn commanded_accelerations_are_counted_against_the_run_s_limit() {
        // 1 ms ticks; joint 3 ramps at 50 rad/s² except for one jump of
        // 0.3 rad/s (300 rad/s²) at tick 5; the waiting ticks before do
        // not count, however their velocities jump
        let mut ticks: Vec<TickRecord> = (0..3).map(|k| waiting(k as f64 * 1e-3)).collect();
        ticks[1].qd[0] = 5.0;
        let mut v = 0.0;
        for k in 3..203 {
            let mut t = walking(k as f64 * 1e-3);
            v += if k == 8 { 0.3 } else { 0.05 };
            t.qd[3] = v;
            ticks.push(t);
        }
        let r = run(Mode::Imitation, ticks);
        let a = r.result.acceleration_stats(DEFAULT_ACCELERATION);
        assert_eq!(a.ticks, 199, "walking tick pairs");
        assert_eq!(a.over, 1);
        assert!((a.max - 300.0).abs() < 1e-6, "max {}", a.max);
        assert!((a.p99 - 50.0).abs() < 1e-6, "p99 {}", a.p99);
        let j = controller_json(&r, &info());
        assert_eq!(j["ticks_over_acceleration_limit"], 1);
        assert_eq!(j["acceleration_limit_rad_s2"], DEFAULT_ACCELERATION);
        let table = summary_table(&[r]);
        assert!(table.contains("300 / 50"), "{table}");
    }

    #[test]
    fn a_share_short_of_whole_never_prints_as_100_percent() {
        assert_eq!(percent_down(1.0), "100.00");
        assert_eq!(percent_down(0.99996), "99.99");
        assert_eq!(percent_down(0.99992), "99.99");
        assert_eq!(percent_down(0.5), "50.00");
        assert_eq!(percent_down(0.29), "29.00");
        assert_eq!(percent_down(f64::NAN), "-");
    }

    #[test]
    fn numbers_are_short_and_nan_is_spelled() {
        let mut s = String::new();
        for x in [1.5, -0.0, 2.0, 1.0 / 3.0, f64::NAN, f64::INFINITY, -1e-9] {
            push_number(&mut s, x);
            s.push(' ');
        }
        assert_eq!(s, "1.5 0 2 0.333333 NaN inf 0 ");
    }

    #[test]
    fn csv_rows_match_the_header() {
        let runs = [
            run(
                Mode::Imitation,
                (0..50).map(|k| waiting(k as f64 * 1e-3)).collect(),
            ),
            run(
                Mode::Conventional,
                (0..30).map(|k| walking(k as f64 * 1e-3)).collect(),
            ),
        ];
        let mut out = Vec::new();
        let rows = write_csv_to(&mut out, &runs).unwrap();
        assert_eq!(rows, 80);
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 81);
        assert_eq!(lines[0].split(',').count(), csv_columns());
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), csv_columns(), "{l}");
        }
        assert!(lines[1].starts_with("imitation,0,NaN,0,"), "{}", lines[1]);
        assert!(
            lines[80].starts_with("conventional,0.029,-0.071,1,"),
            "{}",
            lines[80]
        );
    }

    #[test]
    fn json_of_an_empty_run_is_null_not_a_number() {
        let runs = [run(
            Mode::Imitation,
            (0..10).map(|k| waiting(k as f64 * 1e-3)).collect(),
        )];
        let v = summary_json(&runs, &info());
        let m = &v["imitation"];
        assert!(m["knee_mu"].is_null());
        assert!(m["zmp_margin_min_m"].is_null());
        assert!(m["com_height_range_m"].is_null());
        assert_eq!(m["qp_failures"], 0);
        assert_eq!(m["tick_us_p50"], 10.0);
        assert_eq!(m["ticks"], 10);
        assert_eq!(m["walking_ticks"], 0);
        assert!(v.get("conventional").is_none());
        // and serialises (serde_json refuses NaN)
        serde_json::to_string(&v).unwrap();
    }

    #[test]
    fn support_extent_of_two_feet_and_of_none() {
        let t = walking(0.0);
        let e = support_extent(&t);
        let s = ROBOT.legs[0].sole;
        assert!((e[0] - s.x_min).abs() < 1e-12 && (e[1] - s.x_max).abs() < 1e-12);
        assert!(e[2] < -0.1 && e[3] > 0.1);
        assert!(support_extent(&waiting(0.0)).iter().all(|x| x.is_nan()));
    }

    #[test]
    fn empty_report_is_an_error() {
        assert!(matches!(
            write_report(&tmp("empty"), &[], &info()),
            Err(ReportError::NoRuns)
        ));
    }

    #[cfg(feature = "plot")]
    #[test]
    fn report_of_nan_and_wild_ticks_draws_every_plot() {
        let ticks = |mode| {
            let mut v: Vec<TickRecord> = (0..400).map(|k| waiting(k as f64 * 1e-3)).collect();
            v.extend((400..1000).map(|k| walking(k as f64 * 1e-3)));
            run(mode, v)
        };
        for runs in [
            vec![ticks(Mode::Imitation), ticks(Mode::Conventional)],
            vec![run(
                Mode::Imitation,
                (0..20).map(|k| waiting(k as f64 * 1e-3)).collect(),
            )],
        ] {
            let dir = tmp(&format!("nan{}", runs.len()));
            let files = write_report(&dir, &runs, &info()).unwrap();
            assert_eq!(files.len(), 2 + plot::PLOT_FILES.len());
            for name in plot::PLOT_FILES {
                let bytes = std::fs::read(dir.join(name)).unwrap();
                assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
                assert!(bytes.len() > 5000, "{name}: {} bytes", bytes.len());
            }
            let _ = std::fs::remove_dir_all(&dir);
        }
    }

    #[cfg(feature = "plot")]
    #[test]
    fn a_report_into_a_file_is_an_io_error_naming_it() {
        let f = tmp("file");
        std::fs::write(&f, "not a directory").unwrap();
        let runs = [run(Mode::Imitation, vec![waiting(0.0)])];
        let e = write_report(&f, &runs, &info()).unwrap_err();
        assert!(e.to_string().contains(&f.display().to_string()), "{e}");
        let _ = std::fs::remove_file(&f);
    }
}
