//! The built-in human: a person walking from normative gait data, for
//! `--input builtin` (no suit, no recording needed).
//!
//! [`generate`] returns a [`Recording`] like the file readers do, so stance
//! detection, footprints and the controller treat it as a real recording;
//! [`BuiltinHuman::sample`] gives the same person at any instant.
//!
//! # The person
//! Segment lengths are fractions of the body height ([`body`]: Winter's
//! anthropometric figure); every joint-angle curve is a 6-harmonic Fourier
//! reduction of published normative means of healthy adults ([`normative`]:
//! sources, figures and reduction errors).
//!
//! # The walk
//! The person stands still for [`GaitParams::stand_start`] seconds with both
//! feet flat side by side ([`GaitParams::step_width`] apart), walks
//! [`GaitParams::step_length`] per step at [`GaitParams::cadence`] — the right
//! foot first; the first step starts from standing, the last brings the
//! trailing foot beside the other — and stands still again until
//! [`GaitParams::duration`], at least [`GaitParams::stand_end`] seconds.
//! Each limb's cycle is the normative one: heel strike at 0, foot flat at
//! 6 %, heel off at 42 %, toe off at 60 % (stance 60 %, double support 10 %
//! after each heel strike).
//!
//! The motion is planned in task space and turned into angles by exact
//! six-angle leg inverse kinematics (knee from the hip-ankle distance,
//! ankle angles from the hip direction in the foot frame, hip angles from
//! the rest), so that a foot on the ground does not slide:
//!
//! - *Footprints* lie along a path that turns at [`GaitParams::turn_rate`]
//!   (a circle of radius speed / turn rate): footprint `j` at arc length
//!   `j · L`, half the step width to its side, pointing along the path
//!   there. Each footprint's yaw thus exceeds the previous one's by turn
//!   rate × step time, and the heading changes by turn rate × (last heel
//!   strike − first heel strike) in all.
//! - *A foot on the ground* is fixed on its footprint while flat; from heel
//!   strike it rolls on the heel from the normative foot-to-floor angle at
//!   0 % down to flat; from heel off it rolls over the ball of the foot
//!   (toes flat). In the double support before toe off its pitch passes to
//!   the one that gives the leg exactly its normative knee flexion (a 1-D
//!   solve).
//! - *Pelvis*: along the path at `L / step time` (smooth speed ramps at the
//!   start and stop), midway between the footprints at heel strike,
//!   swaying 0.014 H towards the supporting side, with the normative pelvic
//!   tilt, obliquity and rotation. Its height is the one at which the
//!   supporting leg has its normative knee flexion; over the last 0.15
//!   step of a swing the support passes to the landing leg (its ask taken
//!   from where it will land), so the leg lands with the normative 5-6°
//!   and the loading-response flexion follows the normative curve. The
//!   height is kept under that of a 0.5° knee of every foot on the ground.
//! - *Swing leg*: the normative hip, knee and ankle angles (and hip
//!   ab/adduction and rotation) plus, per angle, a cubic Hermite correction
//!   over the swing matching the supporting leg's angles and rates at toe
//!   off and at the next heel strike (the ankle leaves at the normative
//!   rate; the foot arrives turning toes-down 1 rad/s slower than the heel
//!   rocker, so the heel comes down onto the floor). Where the foot would
//!   come closer than 1.5 cm·sin²(π u) to the floor, the toes, ankle or leg
//!   lift it smoothly. The first and last swings (half a stride) use 75 %
//!   of the normative excursion; the last foot lands with 30 % of the
//!   heel-strike angle.
//! - *Step length*: the normative sagittal hip curve is scaled (about the
//!   anatomical zero, after removing its +10° standing offset) so that the
//!   normative leg pair at heel strike spans `L`; knee and ankle curves are
//!   kept as published. The scale (0.52 for 0.35 m at 1.8 m, 1.1 for
//!   0.7 m) is [`BuiltinHuman::hip_scale`]; pelvic rotation and arm swing
//!   use it too.
//!
//! Consequences: the knee follows the normative curve exactly while its leg
//! carries the body in single support, from heel strike through loading
//! response, and in the double support before toe off; in swing it follows
//! it up to the end corrections (peak 61.7°). The stance foot is exactly
//! still while flat; step length and cadence are the parameters. Hip and
//! ankle angles in stance are what the geometry implies: with short steps
//! (0.35 m) the hip ranges about +20..-4° and the ankle no longer
//! plantarflexes at toe off (the hip is too little ahead of the ball of
//! the foot for a 36° knee and a -15° ankle at once); at 0.7 m steps the
//! hip ranges +29..-17° and the ankle -12..+20°.
//!
//! # What a sample holds
//! All 23 MVN segments (marked present): pelvis (origin midway between the
//! hip joint centres), thighs, shanks, feet (origin at the ankle joint
//! centre) and toes (origin at the ball of the foot) from the kinematics
//! above; lumbar and thoracic segments stacked above the pelvis sharing its
//! motion decreasingly (the thorax counter-rotating), head upright along the
//! path, arms hanging with 15° elbow flexion and a ±10°·scale arm swing
//! (a plausible amplitude, not a normative figure). Toe segments turn
//! flat on the floor while the foot rolls over the ball and back into line
//! with the foot early in the swing. `legs` are the leg angles, equal to
//! [`walkmimic_core::human::leg_angles_from_orientations`] of the segment
//! orientations. Foot, toe and centre-of-mass velocities are central
//! differences of the generator itself at ±0.1 ms (not of the sampled
//! recording): [`VelocitySource::CentralDifference`]. The centre of mass is
//! the segment-mass-weighted mean (Dempster's fractions).
//! [`BuiltinHuman::foot_contacts`] gives the generator's own heel and toe
//! contacts, the ground truth for stance detection.
pub mod body;
pub mod normative;
mod walk;

use crate::recording::{EventKind, Format, GaitEvent, Recording};
use walkmimic_core::human::{HumanSample, PointState, SEGMENTS, Segment, VelocitySource};
use walkmimic_core::model::Side;

/// The parameters of the built-in walk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Step length (m): distance along the path between successive
    /// footprints. Default 0.35 (\[P\]: "around 35cm").
    pub step_length: f64,
    /// Cadence (steps per minute). Default 75 (\[P\]: 0.8 s per step).
    pub cadence: f64,
    /// Length of the recording (s). Default 12.
    pub duration: f64,
    /// Turn rate while walking (deg/s, positive to the left). Default 0.
    pub turn_rate: f64,
    /// Body height (m). Default 1.8 (\[P\]'s subject).
    pub height: f64,
    /// Sample rate (Hz). Default 100.
    pub rate_hz: f64,
    /// Standing still before the first step (s). Default 1.5.
    pub stand_start: f64,
    /// Standing still at least this long after the last step (s). Default 1.5.
    pub stand_end: f64,
    /// Lateral distance between the ankle joint centres (m). Default 0.12.
    pub step_width: f64,
}

impl Default for GaitParams {
    fn default() -> Self {
        GaitParams {
            step_length: 0.35,
            cadence: 75.0,
            duration: 12.0,
            turn_rate: 0.0,
            height: 1.8,
            rate_hz: 100.0,
            stand_start: 1.5,
            stand_end: 1.5,
            step_width: 0.12,
        }
    }
}

/// Most samples a generated recording may have.
pub const MAX_SAMPLES: usize = 200_000;

/// Why the built-in walk cannot be made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitError {
    /// A parameter is NaN or infinite.
    NotFinite {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter is outside its range.
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its unit.
        unit: &'static str,
        /// Its value.
        value: f64,
        /// Least allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// The duration leaves no room for two steps between the standing phases.
    TooShort {
        /// The duration asked for (s).
        duration: f64,
        /// The least duration that fits (s).
        minimum: f64,
    },
    /// The turn is so tight that the inner foot would cross the path's centre.
    TurnTooTight {
        /// The turn rate asked for (deg/s).
        turn_rate: f64,
        /// Radius of the path (m): speed / turn rate.
        radius: f64,
        /// Least radius (m): the step width.
        minimum: f64,
    },
    /// Duration × rate exceeds [`MAX_SAMPLES`].
    TooManySamples {
        /// Samples it would take.
        samples: f64,
        /// The limit.
        max: usize,
    },
    /// A foot target is out of the leg's reach (a generator limit for
    /// parameters at the edge of their ranges).
    Unreachable {
        /// Time (s).
        time: f64,
        /// Which leg.
        side: Side,
        /// Distance (m) between the target and where the ankle ends up.
        miss: f64,
    },
}

impl std::fmt::Display for GaitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            GaitError::NotFinite { name, value } => {
                write!(f, "built-in human: {name} = {value} is not a finite number")
            }
            GaitError::OutOfRange {
                name,
                unit,
                value,
                min,
                max,
            } => write!(
                f,
                "built-in human: {name} = {value} {unit} is out of range [{min:.4}, {max:.4}] {unit}"
            ),
            GaitError::TooShort { duration, minimum } => write!(
                f,
                "built-in human: duration = {duration} s leaves no room for two steps between \
                 the standing phases; it needs at least {minimum:.3} s"
            ),
            GaitError::TurnTooTight {
                turn_rate,
                radius,
                minimum,
            } => write!(
                f,
                "built-in human: turn_rate = {turn_rate} deg/s gives a path radius of {radius:.3} m, \
                 below the step width {minimum:.3} m"
            ),
            GaitError::TooManySamples { samples, max } => write!(
                f,
                "built-in human: duration x rate_hz = {samples} samples exceeds {max}"
            ),
            GaitError::Unreachable { time, side, miss } => write!(
                f,
                "built-in human: at t = {time:.3} s the {side:?} foot target is {miss:.4} m out of reach"
            ),
        }
    }
}

impl std::error::Error for GaitError {}

fn check(
    name: &'static str,
    unit: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), GaitError> {
    if !value.is_finite() {
        return Err(GaitError::NotFinite { name, value });
    }
    if !(min..=max).contains(&value) {
        return Err(GaitError::OutOfRange {
            name,
            unit,
            value,
            min,
            max,
        });
    }
    Ok(())
}

impl GaitParams {
    /// Checks every parameter against its range (the first bad one is
    /// named in the error).
    pub fn validate(&self) -> Result<(), GaitError> {
        check("height", "m", self.height, 1.2, 2.2)?;
        check(
            "step_length",
            "m",
            self.step_length,
            0.05,
            0.42 * self.height,
        )?;
        check("cadence", "steps/min", self.cadence, 30.0, 140.0)?;
        check("turn_rate", "deg/s", self.turn_rate, -45.0, 45.0)?;
        check("rate_hz", "Hz", self.rate_hz, 10.0, 1000.0)?;
        check("stand_start", "s", self.stand_start, 0.0, 60.0)?;
        check("stand_end", "s", self.stand_end, 0.0, 60.0)?;
        check("step_width", "m", self.step_width, 0.04, 0.2 * self.height)?;
        check("duration", "s", self.duration, 0.0, 3600.0)?;
        let samples = (self.duration * self.rate_hz).round();
        if samples > MAX_SAMPLES as f64 {
            return Err(GaitError::TooManySamples {
                samples,
                max: MAX_SAMPLES,
            });
        }
        if self.turn_rate != 0.0 {
            let speed = self.step_length * self.cadence / 60.0;
            let radius = speed / self.turn_rate.abs().to_radians();
            if radius < self.step_width {
                return Err(GaitError::TurnTooTight {
                    turn_rate: self.turn_rate,
                    radius,
                    minimum: self.step_width,
                });
            }
        }
        Ok(())
    }
}

/// The built-in human: a planned walk that can be sampled at any time.
#[derive(Clone, Debug)]
pub struct BuiltinHuman {
    params: GaitParams,
    walk: walk::Walk,
}

impl BuiltinHuman {
    /// Plans the walk (validates the parameters first).
    pub fn new(params: &GaitParams) -> Result<BuiltinHuman, GaitError> {
        params.validate()?;
        Ok(BuiltinHuman {
            params: *params,
            walk: walk::Walk::new(params)?,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// The body dimensions.
    pub fn body(&self) -> &body::Body {
        &self.walk.body
    }

    /// Number of steps (the last one brings the feet side by side).
    pub fn steps(&self) -> usize {
        self.walk.steps
    }

    /// Time of the first heel strike (right foot) and of the last one (s).
    pub fn heel_strike_span(&self) -> (f64, f64) {
        (self.walk.t_first, self.walk.t_last)
    }

    /// When the motion starts and ends (s); the person stands still
    /// outside.
    pub fn motion_span(&self) -> (f64, f64) {
        (self.walk.t_start, self.walk.t_end)
    }

    /// Scale applied to the normative sagittal hip curve to get the step
    /// length.
    pub fn hip_scale(&self) -> f64 {
        self.walk.hip_scale
    }

    /// Heel strikes `(time, side)` in order.
    pub fn heel_strikes(&self) -> Vec<(f64, Side)> {
        let mut v: Vec<(f64, Side)> = Side::BOTH
            .iter()
            .flat_map(|&side| {
                self.walk.feet[side.index()]
                    .iter()
                    .filter_map(move |fp| fp.arrive.map(|t| (t, side)))
            })
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    }

    /// Which parts of each foot are on the floor at time `t` (s):
    /// `[side.index()][0 = heel, 1 = toes]`. This is the generator's own
    /// contact schedule, the ground truth for stance detection.
    pub fn foot_contacts(&self, t: f64) -> [[bool; 2]; 2] {
        self.walk.contacts(t)
    }

    /// The human at time `t` (s).
    pub fn sample(&self, t: f64) -> Result<HumanSample, GaitError> {
        if !t.is_finite() {
            return Err(GaitError::NotFinite {
                name: "time",
                value: t,
            });
        }
        let k = self.walk.kinematics(t)?;
        let h = walk::DIFF_STEP;
        let km = self.walk.kinematics(t - h)?;
        let kp = self.walk.kinematics(t + h)?;
        let vel = |p: [f64; 3], m: [f64; 3]| [0, 1, 2].map(|i| (p[i] - m[i]) / (2.0 * h));
        let mut s = HumanSample::zero(t);
        s.segments = k.segments;
        s.segments_present = (1u32 << SEGMENTS) - 1;
        s.legs = k.legs;
        for side in Side::BOTH {
            let i = side.index();
            s.feet[i] = PointState {
                position: k.ankles[i],
                velocity: vel(kp.ankles[i], km.ankles[i]),
            };
            s.toes[i] = PointState {
                position: k.balls[i],
                velocity: vel(kp.balls[i], km.balls[i]),
            };
        }
        s.velocity_source = VelocitySource::CentralDifference;
        s.com = Some(PointState {
            position: k.com,
            velocity: vel(kp.com, km.com),
        });
        Ok(s)
    }

    /// The whole walk sampled at the parameters' rate: `round(duration ×
    /// rate)` samples at `i / rate`.
    pub fn recording(&self) -> Result<Recording, GaitError> {
        let p = &self.params;
        let n = (p.duration * p.rate_hz).round() as usize;
        let samples = (0..n)
            .map(|i| self.sample(i as f64 / p.rate_hz))
            .collect::<Result<Vec<_>, _>>()?;
        let w = &self.walk;
        // the walk's own gait events: heel strikes and toe offs
        let mut events = Vec::new();
        for side in Side::BOTH {
            for fp in &w.feet[side.index()] {
                let mut push = |time: Option<f64>, kind, label: &str| {
                    if let Some(time) = time {
                        events.push(GaitEvent {
                            time,
                            side: Some(side),
                            kind,
                            label: label.to_string(),
                        });
                    }
                };
                push(fp.arrive, EventKind::FootStrike, "Foot Strike");
                push(fp.leave, EventKind::FootOff, "Foot Off");
            }
        }
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        Ok(Recording {
            format: Format::Builtin,
            rate_hz: p.rate_hz,
            samples,
            events,
            reference_angles: Vec::new(),
            segments_found: Segment::ALL
                .iter()
                .map(|&s| (s, "builtin".to_string()))
                .collect(),
            joints_found: Vec::new(),
            notes: vec![
                format!(
                    "built-in human: height {} m, step {} m, cadence {} steps/min, turn {} deg/s, \
                     width {} m",
                    p.height, p.step_length, p.cadence, p.turn_rate, p.step_width
                ),
                format!(
                    "{} steps, heel strikes {:.3} .. {:.3} s, motion {:.3} .. {:.3} s, \
                     hip curve scale {:.3}",
                    w.steps, w.t_first, w.t_last, w.t_start, w.t_end, w.hip_scale
                ),
                "normative curves: Kadaba et al. 1990, Winter 1991, Perry & Burnfield 2010 \
                 (6-harmonic Fourier reductions)"
                    .to_string(),
            ],
        })
    }
}

/// A person standing still for `duration` seconds (in `[0.01, 3600]`): the
/// built-in human's first (standing) sample, repeated at 100 Hz.
pub fn standing(duration: f64) -> Result<Recording, GaitError> {
    check("duration", "s", duration, 0.01, 3600.0)?;
    let mut rec = generate(&GaitParams::default())?;
    let Some(first) = rec.samples.first().copied() else {
        return Ok(rec);
    };
    let rate = 100.0;
    let n = (duration * rate).round().max(1.0) as usize;
    let mut samples: Vec<HumanSample> = Vec::with_capacity(n);
    for k in 0..n {
        let mut s = first;
        s.time = first.time + k as f64 / rate;
        samples.push(s);
    }
    rec.samples = samples;
    rec.rate_hz = rate;
    rec.events.clear();
    rec.reference_angles.clear();
    Ok(rec)
}

/// The built-in walk of `params` as a recording.
pub fn generate(params: &GaitParams) -> Result<Recording, GaitError> {
    BuiltinHuman::new(params)?.recording()
}
