//! Recorded human motion: MVNX, BVH and C3D files into
//! [`HumanSample`]s at the file's own rate, with resampling to any rate.
//!
//! [`load`] picks the reader by file extension; each reader also has its own
//! entry point with options ([`bvh::load_bvh`], [`c3d::load_c3d`],
//! [`mvnx::load_mvnx`]). Every sample is in the world frame and conventions
//! of [`walkmimic_core::human`] (Z up, metres, anatomical segment frames,
//! [`walkmimic_core::model::HumanDof`] angles in radians).
//!
//! The recordings the tests use (`$WALKMIMIC_DATA`) are: BVH clips of the
//! Bandai Namco research motion dataset (CC BY-NC 4.0; Kobayashi et al.
//! 2023, arXiv:2306.08861) and a Vicon C3D gait-lab walk (c3d.org sample).
pub mod bvh;
pub mod c3d;
pub mod mvnx;
pub(crate) mod skeleton;

use std::path::{Path, PathBuf};
use walkmimic_core::human::rot;
use walkmimic_core::human::{HumanSample, PointState, SEGMENTS, Segment, SegmentPose};
use walkmimic_core::model::{HumanDof, Side};

/// The file format a recording came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Xsens MVNX (XML).
    Mvnx,
    /// Biovision hierarchy.
    Bvh,
    /// C3D (biomechanics).
    C3d,
}

/// What a gait event marks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Initial contact (heel strike).
    FootStrike,
    /// Toe off.
    FootOff,
    /// Anything else the file names.
    Other,
}

/// A gait event stored in the file (C3D `EVENT` group).
#[derive(Clone, Debug, PartialEq)]
pub struct GaitEvent {
    /// Time (s) on the recording's clock (0 = first sample).
    pub time: f64,
    /// Side, from the event context (`Left`/`Right`).
    pub side: Option<Side>,
    /// Kind, from the label.
    pub kind: EventKind,
    /// The label as stored (`"Foot Strike"`).
    pub label: String,
}

/// An angle output stored in the file (C3D points such as `LKneeAngles`),
/// as stored: degrees, the file's own axes (Plug-in Gait: X flexion).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceAngles {
    /// Label in the file.
    pub label: String,
    /// Side, from the label's first letter.
    pub side: Option<Side>,
    /// One `[x, y, z]` per sample (NaN where the file marks it missing).
    pub values_deg: Vec<[f64; 3]>,
}

/// A recording in the controller's representation.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Where it came from.
    pub format: Format,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// The samples, `samples[i].time = i / rate_hz`.
    pub samples: Vec<HumanSample>,
    /// Gait events the file carries (C3D), on the recording's clock.
    pub events: Vec<GaitEvent>,
    /// Angle outputs the file carries (C3D), one value per sample.
    pub reference_angles: Vec<ReferenceAngles>,
    /// MVN segments found, each with the source name it came from.
    pub segments_found: Vec<(Segment, String)>,
    /// Every joint (BVH), point (C3D) or joint (MVNX) name in the file.
    pub joints_found: Vec<String>,
    /// Notes on how the file was read (units detected, gaps filled, ...).
    pub notes: Vec<String>,
}

/// Why a recording could not be read.
#[derive(Debug)]
pub enum RecordingError {
    /// The file could not be read.
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Unknown file extension.
    UnknownFormat {
        /// The path.
        path: PathBuf,
    },
    /// A syntax error in a text format.
    Syntax {
        /// Line (1-based) where it was found.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// The BVH motion section ends early.
    TruncatedMotion {
        /// Frames announced.
        frames: usize,
        /// Channel values announced (frames x channels).
        expected_values: usize,
        /// Values found.
        found_values: usize,
    },
    /// The skeleton's joint names match no built-in map and none was given.
    UnknownSkeleton {
        /// Segments no joint could be found for, per built-in map tried.
        missing: Vec<(String, Vec<&'static str>)>,
        /// The joint names of the file.
        joints: Vec<String>,
    },
    /// A joint map names a joint the file does not have.
    MapJointNotFound {
        /// The segment.
        segment: &'static str,
        /// The joint name in the map.
        joint: String,
    },
    /// A segment the legs need is missing in a frame.
    MissingSegment {
        /// Segment name.
        segment: &'static str,
        /// Frame index.
        frame: usize,
    },
    /// Joint centres coincide so a frame cannot be built.
    DegenerateFrame {
        /// Segment name.
        segment: &'static str,
        /// Frame index.
        frame: usize,
    },
    /// No data frames.
    NoFrames,
    /// A bad value (rate, frame time, unit, number).
    BadValue {
        /// What it is.
        what: String,
        /// The value.
        value: String,
    },
    /// Missing samples (stored as zeros or flagged invalid) that cannot be
    /// filled: at the start or end, or a gap longer than allowed.
    MissingSamples {
        /// Point label.
        point: String,
        /// First missing frame (0-based, stored frames).
        first_frame: usize,
        /// Number of consecutive missing frames.
        count: usize,
    },
    /// A C3D file the C3D reader rejects.
    C3d {
        /// The reader's message.
        message: String,
    },
    /// A sample could not be built.
    Human(walkmimic_core::human::HumanError),
}

impl std::fmt::Display for RecordingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RecordingError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            RecordingError::UnknownFormat { path } => write!(
                f,
                "{}: unknown recording format (expected .mvnx, .bvh or .c3d)",
                path.display()
            ),
            RecordingError::Syntax { line, message } => write!(f, "line {line}: {message}"),
            RecordingError::TruncatedMotion {
                frames,
                expected_values,
                found_values,
            } => write!(
                f,
                "truncated BVH motion: {frames} frames need {expected_values} values, found {found_values}"
            ),
            RecordingError::UnknownSkeleton { missing, joints } => {
                write!(f, "unknown skeleton: no built-in joint map fits (")?;
                for (i, (map, m)) in missing.iter().enumerate() {
                    if i > 0 {
                        write!(f, "; ")?;
                    }
                    write!(f, "{map} lacks {}", m.join(", "))?;
                }
                write!(
                    f,
                    "); joints in the file: {}; give a joint map",
                    joints.join(", ")
                )
            }
            RecordingError::MapJointNotFound { segment, joint } => {
                write!(
                    f,
                    "joint map: segment {segment} -> joint {joint:?}, which the file does not have"
                )
            }
            RecordingError::MissingSegment { segment, frame } => {
                write!(f, "frame {frame}: segment {segment} is missing")
            }
            RecordingError::DegenerateFrame { segment, frame } => {
                write!(f, "frame {frame}: joint centres of {segment} coincide")
            }
            RecordingError::NoFrames => write!(f, "the recording has no data frames"),
            RecordingError::BadValue { what, value } => write!(f, "bad {what}: {value:?}"),
            RecordingError::MissingSamples {
                point,
                first_frame,
                count,
            } => write!(
                f,
                "point {point}: {count} missing samples (zeros or invalid) from frame {first_frame} cannot be filled"
            ),
            RecordingError::C3d { message } => write!(f, "C3D: {message}"),
            RecordingError::Human(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RecordingError {}

/// Loads a recording, choosing the reader by extension (`.mvnx`, `.bvh`,
/// `.c3d`, case-insensitive) with default options.
pub fn load(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("bvh") => bvh::load_bvh(path, &bvh::BvhOptions::default()),
        Some("c3d") => c3d::load_c3d(path, &c3d::C3dOptions::default()),
        Some("mvnx") => mvnx::load_mvnx(path),
        _ => Err(RecordingError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, RecordingError> {
    std::fs::read(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Figures of a recording (what `walkmimic inspect` prints).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Duration (s): frames / rate.
    pub duration_s: f64,
    /// Number of samples.
    pub frames: usize,
    /// Path length (m) of the pelvis over the ground after a 1 s centred
    /// moving average (removes the side-to-side sway of each step).
    pub distance_m: f64,
    /// Straight-line ground distance (m) from first to last pelvis position.
    pub displacement_m: f64,
    /// Knee flexion range (deg) per leg, `[min, max]`: right, left.
    pub knee_flexion_range_deg: [[f64; 2]; 2],
}

impl Recording {
    /// Duration (s) = frames / rate.
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / self.rate_hz
    }

    /// The figures `walkmimic inspect` prints.
    pub fn summary(&self) -> Summary {
        let n = self.samples.len();
        let ground: Vec<[f64; 2]> = self
            .samples
            .iter()
            .map(|s| {
                let p = s.segment(Segment::Pelvis).position;
                [p[0], p[1]]
            })
            .collect();
        let h = ((0.5 * self.rate_hz).round() as usize).max(1);
        let smooth: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let w = h.min(i).min(n - 1 - i);
                let win = &ground[i - w..=i + w];
                let k = win.len() as f64;
                [
                    win.iter().map(|p| p[0]).sum::<f64>() / k,
                    win.iter().map(|p| p[1]).sum::<f64>() / k,
                ]
            })
            .collect();
        let dist =
            |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let distance_m = smooth.windows(2).map(|w| dist(w[0], w[1])).sum();
        let displacement_m = match (ground.first(), ground.last()) {
            (Some(&a), Some(&b)) => dist(a, b),
            _ => 0.0,
        };
        let mut knee = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
        for s in &self.samples {
            for side in Side::BOTH {
                let k = s.angle(side, HumanDof::KneeFlexion).to_degrees();
                let r = &mut knee[side.index()];
                r[0] = r[0].min(k);
                r[1] = r[1].max(k);
            }
        }
        Summary {
            rate_hz: self.rate_hz,
            duration_s: self.duration(),
            frames: n,
            distance_m,
            displacement_m,
            knee_flexion_range_deg: knee,
        }
    }

    /// The same motion at `rate_hz`: samples at `i / rate_hz` over the
    /// recording's time span, positions, velocities and angles interpolated
    /// linearly, orientations by normalised linear interpolation of the
    /// quaternions (shortest arc). Events keep their times; reference angles
    /// are resampled the same way.
    pub fn resample(&self, rate_hz: f64) -> Result<Recording, RecordingError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(RecordingError::BadValue {
                what: "resampling rate".into(),
                value: rate_hz.to_string(),
            });
        }
        let (Some(first), Some(last)) = (self.samples.first(), self.samples.last()) else {
            return Err(RecordingError::NoFrames);
        };
        let t0 = first.time;
        let span = last.time - t0;
        let n = (span * rate_hz + 1e-9).floor() as usize + 1;
        let mut out = Vec::with_capacity(n);
        let mut refs: Vec<ReferenceAngles> = self
            .reference_angles
            .iter()
            .map(|r| ReferenceAngles {
                label: r.label.clone(),
                side: r.side,
                values_deg: Vec::with_capacity(n),
            })
            .collect();
        let mut j = 0;
        for i in 0..n {
            let t = t0 + i as f64 / rate_hz;
            while j + 2 < self.samples.len() && self.samples[j + 1].time <= t {
                j += 1;
            }
            let a = &self.samples[j];
            let b = self.samples.get(j + 1).unwrap_or(a);
            let u = if b.time > a.time {
                ((t - a.time) / (b.time - a.time)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut s = interpolate(a, b, u);
            s.time = t;
            out.push(s);
            for (r, src) in refs.iter_mut().zip(&self.reference_angles) {
                let va = src.values_deg.get(j).copied().unwrap_or([f64::NAN; 3]);
                let vb = src.values_deg.get(j + 1).copied().unwrap_or(va);
                r.values_deg
                    .push([0, 1, 2].map(|k| va[k] + u * (vb[k] - va[k])));
            }
        }
        Ok(Recording {
            format: self.format,
            rate_hz,
            samples: out,
            events: self.events.clone(),
            reference_angles: refs,
            segments_found: self.segments_found.clone(),
            joints_found: self.joints_found.clone(),
            notes: self.notes.clone(),
        })
    }
}

fn lerp3(a: [f64; 3], b: [f64; 3], u: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| a[k] + u * (b[k] - a[k]))
}

fn nlerp(a: [f64; 4], b: [f64; 4], u: f64) -> [f64; 4] {
    let d: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    let sb = if d < 0.0 { -1.0 } else { 1.0 };
    let q = [0, 1, 2, 3].map(|k| a[k] + u * (sb * b[k] - a[k]));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n > 1e-12 { q.map(|v| v / n) } else { a }
}

/// Interpolates between two samples (`u` in 0..1).
pub fn interpolate(a: &HumanSample, b: &HumanSample, u: f64) -> HumanSample {
    let mut s = *a;
    s.time = a.time + u * (b.time - a.time);
    for i in 0..SEGMENTS {
        s.segments[i] = SegmentPose {
            position: lerp3(a.segments[i].position, b.segments[i].position, u),
            orientation: nlerp(a.segments[i].orientation, b.segments[i].orientation, u),
        };
    }
    s.segments_present = a.segments_present & b.segments_present;
    for k in 0..2 {
        for d in 0..6 {
            s.legs[k][d] = a.legs[k][d] + u * (b.legs[k][d] - a.legs[k][d]);
        }
        let p = |x: &PointState, y: &PointState| PointState {
            position: lerp3(x.position, y.position, u),
            velocity: lerp3(x.velocity, y.velocity, u),
        };
        s.feet[k] = p(&a.feet[k], &b.feet[k]);
        s.toes[k] = p(&a.toes[k], &b.toes[k]);
    }
    s.com = match (a.com, b.com) {
        (Some(x), Some(y)) => Some(PointState {
            position: lerp3(x.position, y.position, u),
            velocity: lerp3(x.velocity, y.velocity, u),
        }),
        _ => None,
    };
    s
}

/// The Y-up to Z-up change of axes used for BVH (and MVN type 01):
/// `(x, y, z)_Zup = (z, x, y)_Yup`, a proper rotation.
pub(crate) const Z_FROM_Y: rot::Mat3 = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
