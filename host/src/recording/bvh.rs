//! BVH (Biovision hierarchy) reader.
//!
//! Any skeleton, through a [`JointMap`] from MVN segments to BVH joint
//! names; built-in maps for the CMU skeleton, the Bandai Namco research
//! motion dataset skeleton and Xsens MVN BVH exports are tried in turn when
//! none is given. Rotation channels in any order (the local rotation is the
//! product of the elementary rotations in channel order, as BVH defines
//! them), 3- and 6-channel joints (position channels replace the matching
//! offset components), units given or detected from the leg length, Y-up
//! (default) or Z-up files; the result is Z-up metres as everywhere in
//! [`walkmimic_core::human`] (`(x, y, z)_Zup = (z, x, y)_Yup`).
//!
//! Segment frames: the BVH bone rotations are calibrated to anatomical
//! frames (see [`super::skeleton`]); knee flexion is the angle between thigh
//! and shank from forward kinematics, since BVH bone axes need not coincide
//! with anatomical axes (the Bandai skeleton's zero pose is not a T-pose).
use super::skeleton::{RawFrame, build_samples, estimate_com};
use super::{Format, Recording, RecordingError, Z_FROM_Y, read_file};
use std::path::Path;
use walkmimic_core::human::Segment;
use walkmimic_core::human::rot::{self, Mat3};

/// Which axis of the file points up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// Y up (most BVH files).
    #[default]
    Y,
    /// Z up.
    Z,
}

/// A map from MVN segments to the BVH joints whose origins and rotations
/// stand for them.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMap {
    /// Name of the map (for messages).
    pub name: String,
    /// Entries; the pelvis and the four segments of each leg are required.
    pub entries: Vec<(Segment, String)>,
}

fn map(name: &str, entries: &[(Segment, &str)]) -> JointMap {
    JointMap {
        name: name.into(),
        entries: entries
            .iter()
            .map(|(s, j)| (*s, (*j).to_string()))
            .collect(),
    }
}

impl JointMap {
    /// The CMU motion capture database skeleton (BVH conversions).
    pub fn cmu() -> JointMap {
        use Segment::*;
        map(
            "cmu",
            &[
                (Pelvis, "Hips"),
                (L5, "LowerBack"),
                (L3, "Spine"),
                (T8, "Spine1"),
                (Neck, "Neck"),
                (Head, "Head"),
                (RightShoulder, "RightShoulder"),
                (RightUpperArm, "RightArm"),
                (RightForeArm, "RightForeArm"),
                (RightHand, "RightHand"),
                (LeftShoulder, "LeftShoulder"),
                (LeftUpperArm, "LeftArm"),
                (LeftForeArm, "LeftForeArm"),
                (LeftHand, "LeftHand"),
                (RightUpperLeg, "RightUpLeg"),
                (RightLowerLeg, "RightLeg"),
                (RightFoot, "RightFoot"),
                (RightToe, "RightToeBase"),
                (LeftUpperLeg, "LeftUpLeg"),
                (LeftLowerLeg, "LeftLeg"),
                (LeftFoot, "LeftFoot"),
                (LeftToe, "LeftToeBase"),
            ],
        )
    }

    /// The Bandai Namco research motion dataset skeleton.
    pub fn bandai_namco() -> JointMap {
        use Segment::*;
        map(
            "bandai-namco",
            &[
                (Pelvis, "Hips"),
                (L3, "Spine"),
                (T8, "Chest"),
                (Neck, "Neck"),
                (Head, "Head"),
                (RightShoulder, "Shoulder_R"),
                (RightUpperArm, "UpperArm_R"),
                (RightForeArm, "LowerArm_R"),
                (RightHand, "Hand_R"),
                (LeftShoulder, "Shoulder_L"),
                (LeftUpperArm, "UpperArm_L"),
                (LeftForeArm, "LowerArm_L"),
                (LeftHand, "Hand_L"),
                (RightUpperLeg, "UpperLeg_R"),
                (RightLowerLeg, "LowerLeg_R"),
                (RightFoot, "Foot_R"),
                (RightToe, "Toes_R"),
                (LeftUpperLeg, "UpperLeg_L"),
                (LeftLowerLeg, "LowerLeg_L"),
                (LeftFoot, "Foot_L"),
                (LeftToe, "Toes_L"),
            ],
        )
    }

    /// Xsens MVN BVH exports.
    pub fn xsens() -> JointMap {
        use Segment::*;
        map(
            "xsens",
            &[
                (Pelvis, "Hips"),
                (L5, "Chest"),
                (L3, "Chest2"),
                (T12, "Chest3"),
                (T8, "Chest4"),
                (Neck, "Neck"),
                (Head, "Head"),
                (RightShoulder, "RightCollar"),
                (RightUpperArm, "RightShoulder"),
                (RightForeArm, "RightElbow"),
                (RightHand, "RightWrist"),
                (LeftShoulder, "LeftCollar"),
                (LeftUpperArm, "LeftShoulder"),
                (LeftForeArm, "LeftElbow"),
                (LeftHand, "LeftWrist"),
                (RightUpperLeg, "RightHip"),
                (RightLowerLeg, "RightKnee"),
                (RightFoot, "RightAnkle"),
                (RightToe, "RightToe"),
                (LeftUpperLeg, "LeftHip"),
                (LeftLowerLeg, "LeftKnee"),
                (LeftFoot, "LeftAnkle"),
                (LeftToe, "LeftToe"),
            ],
        )
    }

    /// The built-in maps, in the order they are tried.
    pub fn builtin() -> [JointMap; 3] {
        [JointMap::bandai_namco(), JointMap::cmu(), JointMap::xsens()]
    }

    /// Parses a map file: one `Segment = JointName` per line (MVN segment
    /// names, e.g. `LeftUpperLeg = l_thigh`), `#` comments.
    pub fn parse(name: &str, text: &str) -> Result<JointMap, RecordingError> {
        let mut entries = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let syntax = |message: String| RecordingError::Syntax {
                line: i + 1,
                message,
            };
            let (seg, joint) = line
                .split_once('=')
                .ok_or_else(|| syntax(format!("expected `Segment = Joint`, got {line:?}")))?;
            let seg = seg.trim();
            let s = Segment::ALL
                .into_iter()
                .find(|s| s.name() == seg)
                .ok_or_else(|| syntax(format!("unknown MVN segment {seg:?}")))?;
            entries.push((s, joint.trim().to_string()));
        }
        Ok(JointMap {
            name: name.into(),
            entries,
        })
    }

    fn joint_for(&self, s: Segment) -> Option<&str> {
        self.entries
            .iter()
            .find(|(e, _)| *e == s)
            .map(|(_, j)| j.as_str())
    }
}

/// Options of the BVH reader.
#[derive(Clone, Debug, Default)]
pub struct BvhOptions {
    /// Metres per file unit; `None` detects it from the leg length.
    pub metres_per_unit: Option<f64>,
    /// Up axis of the file.
    pub up: UpAxis,
    /// Joint map; `None` tries the built-in maps.
    pub map: Option<JointMap>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Channel {
    Pos(usize),
    Rot(usize),
}

#[derive(Clone, Debug)]
struct Joint {
    name: String,
    parent: Option<usize>,
    offset: [f64; 3],
    channels: Vec<Channel>,
}

/// A parsed BVH file (hierarchy and raw channel values).
#[derive(Clone, Debug)]
pub struct Bvh {
    joints: Vec<Joint>,
    frame_time: f64,
    frames: usize,
    values: Vec<f64>,
    n_channels: usize,
}

struct Tokens<'a> {
    it: std::iter::Peekable<Box<dyn Iterator<Item = (usize, &'a str)> + 'a>>,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let it: Box<dyn Iterator<Item = (usize, &'a str)> + 'a> = Box::new(
            text.lines()
                .enumerate()
                .flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t))),
        );
        Tokens {
            it: it.peekable(),
            line: 1,
        }
    }
    fn next(&mut self) -> Result<&'a str, RecordingError> {
        match self.it.next() {
            Some((l, t)) => {
                self.line = l;
                Ok(t)
            }
            None => Err(RecordingError::Syntax {
                line: self.line,
                message: "unexpected end of file".into(),
            }),
        }
    }
    fn expect(&mut self, want: &str) -> Result<(), RecordingError> {
        let t = self.next()?;
        if t.eq_ignore_ascii_case(want) {
            Ok(())
        } else {
            Err(self.err(format!("expected {want:?}, found {t:?}")))
        }
    }
    fn number(&mut self) -> Result<f64, RecordingError> {
        let t = self.next()?;
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(format!("expected a number, found {t:?}")))
    }
    fn err(&self, message: String) -> RecordingError {
        RecordingError::Syntax {
            line: self.line,
            message,
        }
    }
}

impl Bvh {
    /// Parses BVH text.
    pub fn parse(text: &str) -> Result<Bvh, RecordingError> {
        let mut t = Tokens::new(text);
        t.expect("HIERARCHY")?;
        t.expect("ROOT")?;
        let mut joints = Vec::new();
        let name = t.next()?.to_string();
        parse_joint(&mut t, &mut joints, name, None)?;
        let tok = t.next()?;
        if tok.eq_ignore_ascii_case("ROOT") {
            return Err(t.err("several ROOT joints are not supported".into()));
        }
        if !tok.eq_ignore_ascii_case("MOTION") {
            return Err(t.err(format!("expected MOTION, found {tok:?}")));
        }
        t.expect("Frames:")?;
        let frames_v = t.number()?;
        if frames_v < 0.0 || frames_v.fract() != 0.0 {
            return Err(t.err(format!("bad frame count {frames_v}")));
        }
        let frames = frames_v as usize;
        t.expect("Frame")?;
        t.expect("Time:")?;
        let frame_time = t.number()?;
        if frame_time <= 0.0 {
            return Err(RecordingError::BadValue {
                what: "BVH frame time".into(),
                value: frame_time.to_string(),
            });
        }
        let n_channels: usize = joints.iter().map(|j| j.channels.len()).sum();
        let expected = frames * n_channels;
        let mut values = Vec::with_capacity(expected);
        while values.len() < expected {
            match t.it.next() {
                Some((l, tok)) => {
                    t.line = l;
                    let v = tok
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| t.err(format!("expected a channel value, found {tok:?}")))?;
                    values.push(v);
                }
                None => {
                    return Err(RecordingError::TruncatedMotion {
                        frames,
                        expected_values: expected,
                        found_values: values.len(),
                    });
                }
            }
        }
        if let Some((l, tok)) = t.it.next() {
            return Err(RecordingError::Syntax {
                line: l,
                message: format!("{tok:?} after the {frames} announced frames"),
            });
        }
        Ok(Bvh {
            joints,
            frame_time,
            frames,
            values,
            n_channels,
        })
    }

    /// Joint names in file order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Frame time (s).
    pub fn frame_time(&self) -> f64 {
        self.frame_time
    }

    /// World rotations and positions (file units, file axes) of every joint
    /// in frame `f`.
    fn forward_kinematics(&self, f: usize) -> Vec<(Mat3, [f64; 3])> {
        let vals = &self.values[f * self.n_channels..(f + 1) * self.n_channels];
        let mut k = 0;
        let mut out: Vec<(Mat3, [f64; 3])> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let mut t = j.offset;
            let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            for c in &j.channels {
                let v = vals[k];
                k += 1;
                match *c {
                    Channel::Pos(a) => t[a] = v,
                    Channel::Rot(a) => {
                        let e = match a {
                            0 => rot::rx(v.to_radians()),
                            1 => rot::ry(v.to_radians()),
                            _ => rot::rz(v.to_radians()),
                        };
                        r = rot::mat_mul(&r, &e);
                    }
                }
            }
            let (w, p) = match j.parent {
                None => (r, t),
                Some(pi) => {
                    let (wp, pp) = out[pi];
                    let tw =
                        rot::mat_mul(&wp, &[[t[0], 0.0, 0.0], [t[1], 0.0, 0.0], [t[2], 0.0, 0.0]]);
                    (
                        rot::mat_mul(&wp, &r),
                        [pp[0] + tw[0][0], pp[1] + tw[1][0], pp[2] + tw[2][0]],
                    )
                }
            };
            out.push((w, p));
        }
        out
    }
}

fn parse_joint(
    t: &mut Tokens<'_>,
    joints: &mut Vec<Joint>,
    name: String,
    parent: Option<usize>,
) -> Result<(), RecordingError> {
    t.expect("{")?;
    let me = joints.len();
    joints.push(Joint {
        name,
        parent,
        offset: [0.0; 3],
        channels: Vec::new(),
    });
    loop {
        let tok = t.next()?;
        match tok {
            "OFFSET" => joints[me].offset = [t.number()?, t.number()?, t.number()?],
            "CHANNELS" => {
                let n = t.number()?;
                if !(n == 3.0 || n == 6.0 || n == 0.0) {
                    return Err(t.err(format!(
                        "joint {}: {n} channels (need 0, 3 or 6)",
                        joints[me].name
                    )));
                }
                for _ in 0..n as usize {
                    let c = t.next()?;
                    let ch = match c.to_ascii_lowercase().as_str() {
                        "xposition" => Channel::Pos(0),
                        "yposition" => Channel::Pos(1),
                        "zposition" => Channel::Pos(2),
                        "xrotation" => Channel::Rot(0),
                        "yrotation" => Channel::Rot(1),
                        "zrotation" => Channel::Rot(2),
                        _ => return Err(t.err(format!("unknown channel {c:?}"))),
                    };
                    joints[me].channels.push(ch);
                }
            }
            "JOINT" => {
                let name = t.next()?.to_string();
                parse_joint(t, joints, name, Some(me))?;
            }
            "End" => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                for _ in 0..3 {
                    t.number()?;
                }
                t.expect("}")?;
            }
            "}" => return Ok(()),
            other => {
                return Err(t.err(format!("unexpected {other:?} in joint {}", joints[me].name)));
            }
        }
    }
}

/// Unit candidates for detection: (name, metres per unit).
const UNITS: [(&str, f64); 5] = [
    ("m", 1.0),
    ("cm", 0.01),
    ("mm", 0.001),
    ("inch", 0.0254),
    ("cmu", 0.056444),
];

/// Reads a BVH file.
pub fn load_bvh(path: &Path, opts: &BvhOptions) -> Result<Recording, RecordingError> {
    let bytes = read_file(path)?;
    let text = String::from_utf8_lossy(&bytes);
    from_bvh(&Bvh::parse(&text)?, opts)
}

/// Converts a parsed BVH file.
pub fn from_bvh(bvh: &Bvh, opts: &BvhOptions) -> Result<Recording, RecordingError> {
    let names = bvh.joint_names();
    if bvh.frames == 0 {
        return Err(RecordingError::NoFrames);
    }
    let index = |n: &str| names.iter().position(|j| j == n);
    let required = [
        Segment::Pelvis,
        Segment::RightUpperLeg,
        Segment::RightLowerLeg,
        Segment::RightFoot,
        Segment::RightToe,
        Segment::LeftUpperLeg,
        Segment::LeftLowerLeg,
        Segment::LeftFoot,
        Segment::LeftToe,
    ];
    let map = match &opts.map {
        Some(m) => {
            for (s, j) in &m.entries {
                if index(j).is_none() {
                    return Err(RecordingError::MapJointNotFound {
                        segment: s.name(),
                        joint: j.clone(),
                    });
                }
            }
            if let Some(s) = required.iter().find(|s| m.joint_for(**s).is_none()) {
                return Err(RecordingError::BadValue {
                    what: format!(
                        "joint map {} (no joint for required segment {})",
                        m.name,
                        s.name()
                    ),
                    value: String::new(),
                });
            }
            m.clone()
        }
        None => {
            let mut missing = Vec::new();
            let mut found = None;
            for m in JointMap::builtin() {
                let miss: Vec<&'static str> = required
                    .iter()
                    .filter(|s| m.joint_for(**s).and_then(index).is_none())
                    .map(|s| s.name())
                    .collect();
                if miss.is_empty() {
                    found = Some(m);
                    break;
                }
                missing.push((m.name.clone(), miss));
            }
            found.ok_or_else(|| RecordingError::UnknownSkeleton {
                missing,
                joints: names.clone(),
            })?
        }
    };
    let mapped: Vec<(Segment, usize)> = map
        .entries
        .iter()
        .filter_map(|(s, j)| index(j).map(|i| (*s, i)))
        .collect();
    let ji = |s: Segment| {
        mapped
            .iter()
            .find(|(m, _)| *m == s)
            .map(|(_, i)| *i)
            .unwrap_or(0)
    };
    let mut notes = vec![format!("joint map: {}", map.name)];
    // Units.
    let scale = match opts.metres_per_unit {
        Some(s) if s.is_finite() && s > 0.0 => s,
        Some(s) => {
            return Err(RecordingError::BadValue {
                what: "BVH unit (m per unit)".into(),
                value: s.to_string(),
            });
        }
        None => {
            let fk = bvh.forward_kinematics(0);
            let d = |a: Segment, b: Segment| rot::norm(rot::sub(fk[ji(a)].1, fk[ji(b)].1));
            let leg = 0.5
                * (d(Segment::LeftUpperLeg, Segment::LeftLowerLeg)
                    + d(Segment::LeftLowerLeg, Segment::LeftFoot)
                    + d(Segment::RightUpperLeg, Segment::RightLowerLeg)
                    + d(Segment::RightLowerLeg, Segment::RightFoot));
            let (name, s) = UNITS
                .iter()
                .min_by(|a, b| {
                    ((leg * a.1) / 0.85)
                        .ln()
                        .abs()
                        .total_cmp(&((leg * b.1) / 0.85).ln().abs())
                })
                .copied()
                .unwrap_or(("m", 1.0));
            let ratio = leg * s / 0.85;
            if !(0.6..=1.5).contains(&ratio) {
                return Err(RecordingError::BadValue {
                    what: "BVH units (cannot detect: hip-to-ankle length in file units; give the unit)".into(),
                    value: leg.to_string(),
                });
            }
            notes.push(format!(
                "units detected: {name} (leg length {:.3} m)",
                leg * s
            ));
            s
        }
    };
    let axes: Mat3 = match opts.up {
        UpAxis::Y => Z_FROM_Y,
        UpAxis::Z => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    // 0.0333333 s is 30 Hz: snap rates within 0.01 % of an integer.
    let rate_hz = match 1.0 / bvh.frame_time {
        r if (r - r.round()).abs() < 1e-4 * r => r.round(),
        r => r,
    };
    let mut frames = Vec::with_capacity(bvh.frames);
    for f in 0..bvh.frames {
        let fk = bvh.forward_kinematics(f);
        let mut raw = RawFrame::new(f as f64 / rate_hz);
        for &(s, i) in &mapped {
            let (w, p) = fk[i];
            let pw = rot::mat_mul(
                &axes,
                &[[p[0], 0.0, 0.0], [p[1], 0.0, 0.0], [p[2], 0.0, 0.0]],
            );
            raw.origin[s.index()] = Some([pw[0][0] * scale, pw[1][0] * scale, pw[2][0] * scale]);
            raw.source_rot[s.index()] = Some(rot::mat_mul(&axes, &w));
        }
        raw.com = estimate_com(&raw.origin);
        frames.push(raw);
    }
    if frames.iter().all(|f| f.com.is_some()) {
        notes.push(
            "centre of mass estimated from segment positions (de Leva 1996 mass fractions)".into(),
        );
    }
    let samples = build_samples(&frames, rate_hz)?;
    Ok(Recording {
        format: Format::Bvh,
        rate_hz,
        samples,
        events: Vec::new(),
        reference_angles: Vec::new(),
        segments_found: mapped
            .iter()
            .map(|(s, i)| (*s, names[*i].clone()))
            .collect(),
        joints_found: names,
        notes,
    })
}
