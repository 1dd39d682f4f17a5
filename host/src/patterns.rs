//! Runs a recording through the core's walking pattern
//! ([`walkmimic_core::pattern`]) as the real-time thread would: one
//! [`Pattern::step`] per control period with the newest sample whose time
//! has come, then 1.6 s more with the last sample held so that the delay
//! line empties.
use crate::recording::{self, Format, Recording};
use serde_json::{Value, json};
use std::path::Path;
use walkmimic_core::human::HumanSample;
use walkmimic_core::model::Side;
use walkmimic_core::pattern::{
    Footprint, PREVIEW, Pattern, PatternError, PatternOutput, PatternParams, Phase, RobotPattern,
};
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

/// A strike: the start of one foot's support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strike {
    /// Which foot.
    pub side: walkmimic_core::model::Side,
    /// When (s, recording clock).
    pub time: f64,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct PatternRun {
    /// Every stance phase, in order (the first is the initial state).
    pub phases: Vec<Phase>,
    /// Every output of the delayed pattern, one per tick once running.
    pub outputs: Vec<PatternOutput<NQ>>,
    /// Ticks whose input sample was rejected.
    pub rejected_ticks: usize,
}

impl PatternRun {
    /// The strikes (phases begun by a foot landing).
    pub fn strikes(&self) -> Vec<Strike> {
        self.phases
            .iter()
            .filter_map(|p| {
                p.strike.map(|side| Strike {
                    side,
                    time: p.t_start,
                })
            })
            .collect()
    }

    /// The foot-offs (single supports begun by the other foot lifting; the
    /// initial phase is not one).
    pub fn foot_offs(&self) -> Vec<Strike> {
        self.phases
            .iter()
            .filter(|p| !p.initial)
            .filter_map(|p| {
                p.state.swing().map(|side| Strike {
                    side,
                    time: p.t_start,
                })
            })
            .collect()
    }

    /// The footprints in the order they were placed: the initial ones, then
    /// one per strike.
    pub fn footprints(&self) -> Vec<Footprint> {
        let mut out = Vec::new();
        for p in &self.phases {
            if p.initial {
                out.extend(p.feet.iter().flatten().copied());
            } else if let Some(s) = p.strike
                && let Some(f) = p.feet[s.index()]
            {
                out.push(f);
            }
        }
        out
    }

    /// The stance intervals `(state, t_start, t_end)`; the last ends at
    /// `t_last`.
    pub fn stance_intervals(
        &self,
        t_last: f64,
    ) -> Vec<(walkmimic_core::pattern::Stance, f64, f64)> {
        self.phases
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let end = self
                    .phases
                    .get(i + 1)
                    .map_or(t_last.max(p.t_start), |n| n.t_start);
                (p.state, p.t_start, end)
            })
            .collect()
    }
}

/// A pattern for the built-in robot on the heap, set up in place.
pub fn boxed_pattern(params: &PatternParams) -> Result<Box<RobotPattern>, PatternError> {
    let mut b: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    b.init(&MODEL, &ROBOT, params)?;
    Ok(b)
}

/// Runs `samples` (times increasing) through a fresh pattern.
pub fn run_samples(
    samples: &[HumanSample],
    params: &PatternParams,
) -> Result<PatternRun, PatternError> {
    run_ticks(samples, params, false, 400).map(|(run, _)| run)
}

/// Runs `samples` (times increasing) through a fresh pattern that is told
/// the person's motion has ended at the last sample ([`Pattern::finish`]),
/// and on for 3 s past the preview delay, through the closing step and the
/// standing; returns the pattern too.
pub fn run_finished(
    samples: &[HumanSample],
    params: &PatternParams,
) -> Result<(PatternRun, Box<RobotPattern>), PatternError> {
    run_ticks(samples, params, true, 3000)
}

/// The tick loop of [`run_samples`] and [`run_finished`]: `extra` ticks
/// past the last sample and the preview delay.
fn run_ticks(
    samples: &[HumanSample],
    params: &PatternParams,
    finish: bool,
    extra: usize,
) -> Result<(PatternRun, Box<RobotPattern>), PatternError> {
    let mut pattern = boxed_pattern(params)?;
    let mut outputs = Vec::new();
    let mut phases: Vec<Phase> = Vec::new();
    let mut rejected_ticks = 0;
    let Some(first) = samples.first() else {
        let run = PatternRun {
            phases,
            outputs,
            rejected_ticks,
        };
        return Ok((run, pattern));
    };
    let t0 = first.time;
    let t_end = samples.last().map_or(t0, |s| s.time);
    let ticks = ((t_end - t0) / params.dt).ceil() as usize + PREVIEW + extra;
    let mut j = 0;
    let mut next_id = 0;
    for k in 0..ticks {
        let t = t0 + k as f64 * params.dt;
        while j + 1 < samples.len() && samples[j + 1].time <= t + 1e-9 {
            j += 1;
        }
        let out = pattern.step(&samples[j])?;
        if finish && j + 1 == samples.len() {
            // again is nothing
            pattern.finish()?;
        }
        if let Some(out) = out {
            if matches!(out.input, walkmimic_core::pattern::InputStatus::Rejected(_)) {
                rejected_ticks += 1;
            }
            outputs.push(out);
        }
        for p in pattern.phases() {
            if p.id >= next_id {
                phases.push(*p);
                next_id = p.id + 1;
            } else if let Some(q) = phases.iter_mut().rev().find(|q| q.id == p.id) {
                // Later knowledge (the swing of a finished single support).
                *q = *p;
            }
        }
    }
    let run = PatternRun {
        phases,
        outputs,
        rejected_ticks,
    };
    Ok((run, pattern))
}

/// Runs a recording through a fresh pattern.
pub fn run(rec: &Recording, params: &PatternParams) -> Result<PatternRun, PatternError> {
    run_samples(&rec.samples, params)
}

/// Name of a side in the JSON (`"left"`, `"right"`).
pub fn foot_name(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// Time of the recording's first sample on the file's own clock: for C3D
/// the capture clock of its events (`(first_frame − 1) / rate`, as the
/// recording loader counts it), else 0.
pub fn clock_offset(path: &Path, rec: &Recording) -> Result<f64, Box<dyn std::error::Error>> {
    if rec.format != Format::C3d {
        return Ok(0.0);
    }
    let bytes = std::fs::read(path)?;
    let c3d = c3dio::C3d::from_bytes(&bytes).map_err(|e| format!("C3D: {e}"))?;
    let rate = f64::from(c3d.points.frame_rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(format!("C3D: bad frame rate {rate}").into());
    }
    Ok((f64::from(c3d.points.first_frame) - 1.0) / rate)
}

/// The `walkmimic footprints --json` document of a run, times shifted by
/// `offset` (the recording's own clock); the last phase ends at `t_last`.
pub fn footprints_json(run: &PatternRun, t_last: f64, offset: f64) -> Value {
    let stance: Vec<Value> = run
        .stance_intervals(t_last)
        .iter()
        .map(|(s, a, b)| json!({"state": s.label(), "t_start": a + offset, "t_end": b + offset}))
        .collect();
    let strikes: Vec<Value> = run
        .strikes()
        .iter()
        .map(|s| json!({"foot": foot_name(s.side), "t": s.time + offset}))
        .collect();
    let footprints: Vec<Value> = run
        .footprints()
        .iter()
        .map(|f| {
            json!({
                "foot": foot_name(f.side),
                "t": f.time + offset,
                "position": [f.position[0], f.position[1]],
                "yaw": f.yaw,
            })
        })
        .collect();
    json!({"stance": stance, "strikes": strikes, "footprints": footprints})
}

/// Loads a recording (or the built-in human for the path `builtin`) and
/// runs it with the default pattern: the recording,
/// the run and the clock offset ([`clock_offset`]).
pub fn load_and_run(
    path: &Path,
) -> Result<(Recording, PatternRun, f64), Box<dyn std::error::Error>> {
    if path.as_os_str() == "builtin" && !path.exists() {
        let rec = crate::builtin::generate(&crate::builtin::GaitParams::default())?;
        let run = run(&rec, &PatternParams::DEFAULT)?;
        return Ok((rec, run, 0.0));
    }
    let rec = recording::load(path)?;
    let offset = clock_offset(path, &rec)?;
    let run = run(&rec, &PatternParams::DEFAULT)?;
    Ok((rec, run, offset))
}
