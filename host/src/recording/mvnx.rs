//! MVNX (Xsens MVN XML) reader, versions 3 and 4, and a writer.
//!
//! Parsed by element name with `quick-xml`'s streaming reader (never by
//! position: files differ in the elements they carry). Read:
//! `subject@frameRate`; `segments/segment@label` (the order of the per-frame
//! arrays) with `points/point@label`; `joints/joint@label` with
//! `connector1`/`connector2` (`"Segment/point"`); frames of type `normal`
//! (calibration frames `identity`, `tpose`, `tpose-isb`, `npose` are
//! skipped) with `orientation`, `position`, optionally `velocity`,
//! `jointAngle` and `centerOfMass`. Each frame then goes through
//! [`walkmimic_core::human::mvn::from_mvn`] exactly like a live sample:
//! MVNX positions and quaternions are the type-02 ones, `jointAngle` the
//! type-20 ones, `velocity` the type-21 ones. Without `velocity` the foot
//! velocities are central differences (see [`super::skeleton`]).
use super::skeleton::fill_velocities;
use super::{Format, Recording, RecordingError, read_file};
use quick_xml::events::Event;
use std::io::Write;
use std::path::Path;
use walkmimic_core::human::mvn::{MvnParts, from_mvn};
use walkmimic_core::human::{HumanSample, Segment, VelocitySource};
use walkmimic_core::model::{HumanDof, Side};
use walkmimic_core::mvn::{CenterOfMass, JointAngleItem, LinearItem, PoseItem};

#[derive(Default)]
struct Frame {
    time_ms: f64,
    kind: String,
    fields: Vec<(String, String)>,
}

fn attr(
    e: &quick_xml::events::BytesStart<'_>,
    name: &str,
) -> Result<Option<String>, RecordingError> {
    for a in e.attributes() {
        let a = a.map_err(|err| RecordingError::Syntax {
            line: 0,
            message: format!("XML attribute: {err}"),
        })?;
        if a.key.local_name().as_ref() == name.as_bytes() {
            let v = a.unescape_value().map_err(|err| RecordingError::Syntax {
                line: 0,
                message: format!("XML attribute {name}: {err}"),
            })?;
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

fn numbers(what: &str, frame: usize, text: &str) -> Result<Vec<f64>, RecordingError> {
    text.split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| RecordingError::BadValue {
                    what: format!("MVNX frame {frame} <{what}> number"),
                    value: t.to_string(),
                })
        })
        .collect()
}

/// Reads an MVNX file.
pub fn load_mvnx(path: &Path) -> Result<Recording, RecordingError> {
    let bytes = read_file(path)?;
    from_mvnx_bytes(&bytes)
}

/// Converts MVNX XML in memory.
pub fn from_mvnx_bytes(bytes: &[u8]) -> Result<Recording, RecordingError> {
    let mut reader = quick_xml::Reader::from_reader(bytes);
    let mut buf = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    let mut rate_hz: Option<f64> = None;
    let mut version = String::new();
    let mut segments: Vec<String> = Vec::new();
    let mut joints: Vec<(String, String, String)> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut current: Option<Frame> = None;
    let mut text = String::new();
    let syntax = |reader: &quick_xml::Reader<&[u8]>, message: String| {
        let pos = reader.buffer_position() as usize;
        let line = bytes
            .get(..pos.min(bytes.len()))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count() + 1)
            .unwrap_or(0);
        RecordingError::Syntax { line, message }
    };
    loop {
        let ev = reader
            .read_event_into(&mut buf)
            .map_err(|e| syntax(&reader, format!("XML: {e}")))?;
        match ev {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
                let parent = stack.last().map(String::as_str).unwrap_or("");
                match (parent, name.as_str()) {
                    (_, "mvnx") => version = attr(e, "version")?.unwrap_or_default(),
                    (_, "subject") => {
                        let r = attr(e, "frameRate")?
                            .ok_or_else(|| syntax(&reader, "subject without frameRate".into()))?;
                        let v = r
                            .trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite() && *v > 0.0);
                        rate_hz = Some(v.ok_or(RecordingError::BadValue {
                            what: "MVNX frameRate".into(),
                            value: r,
                        })?);
                    }
                    ("segments", "segment") => segments.push(attr(e, "label")?.unwrap_or_default()),
                    ("joints", "joint") => joints.push((
                        attr(e, "label")?.unwrap_or_default(),
                        String::new(),
                        String::new(),
                    )),
                    ("frames", "frame") => {
                        let t = attr(e, "time")?.unwrap_or_default();
                        let time_ms = t
                            .trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite())
                            .ok_or(RecordingError::BadValue {
                                what: "MVNX frame time".into(),
                                value: t,
                            })?;
                        let kind = attr(e, "type")?.unwrap_or_else(|| "normal".into());
                        let f = Frame {
                            time_ms,
                            kind,
                            fields: Vec::new(),
                        };
                        if matches!(ev, Event::Empty(_)) {
                            frames.push(f);
                        } else {
                            current = Some(f);
                        }
                    }
                    _ => {}
                }
                if matches!(ev, Event::Start(_)) {
                    stack.push(name);
                    text.clear();
                }
            }
            Event::Text(t) => {
                let s = t
                    .decode()
                    .map_err(|e| syntax(&reader, format!("XML text: {e}")))?;
                text.push_str(&s);
            }
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                let parent = stack.last().map(String::as_str).unwrap_or("");
                match (parent, name.as_str()) {
                    ("joint", "connector1") => {
                        if let Some(j) = joints.last_mut() {
                            j.1 = text.trim().to_string();
                        }
                    }
                    ("joint", "connector2") => {
                        if let Some(j) = joints.last_mut() {
                            j.2 = text.trim().to_string();
                        }
                    }
                    ("frames", "frame") => {
                        if let Some(f) = current.take() {
                            frames.push(f);
                        }
                    }
                    ("frame", field) => {
                        if let Some(f) = current.as_mut() {
                            f.fields
                                .push((field.to_string(), std::mem::take(&mut text)));
                        }
                    }
                    _ => {}
                }
                text.clear();
            }
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    if !matches!(version.trim(), "3" | "4" | "") {
        return Err(RecordingError::BadValue {
            what: "MVNX version (3 or 4 supported)".into(),
            value: version,
        });
    }
    let rate_hz = rate_hz.ok_or(RecordingError::Syntax {
        line: 0,
        message: "no <subject frameRate=...>".into(),
    })?;
    let seg_ids: Vec<Option<Segment>> = segments
        .iter()
        .map(|l| Segment::ALL.into_iter().find(|s| s.name() == l))
        .collect();
    let conn_seg = |c: &str| {
        let label = c.split('/').next().unwrap_or("");
        segments
            .iter()
            .position(|s| s == label)
            .and_then(|i| seg_ids[i])
    };
    let joint_pairs: Vec<Option<(Segment, Segment)>> = joints
        .iter()
        .map(|(_, a, b)| Some((conn_seg(a)?, conn_seg(b)?)))
        .collect();
    let normal: Vec<&Frame> = frames.iter().filter(|f| f.kind == "normal").collect();
    let Some(first) = normal.first() else {
        return Err(RecordingError::NoFrames);
    };
    let t0 = first.time_ms;
    let mut samples: Vec<HumanSample> = Vec::with_capacity(normal.len());
    let mut all_measured = true;
    let nseg = segments.len();
    for (fi, f) in normal.iter().enumerate() {
        let field = |n: &str| {
            f.fields
                .iter()
                .find(|(k, _)| k == n)
                .map(|(_, v)| v.as_str())
        };
        let need = |n: &str, per: usize| -> Result<Option<Vec<f64>>, RecordingError> {
            let Some(t) = field(n) else { return Ok(None) };
            let v = numbers(n, fi, t)?;
            if v.len() != per * nseg && !(n == "jointAngle" && v.len() == per * joints.len()) {
                return Err(RecordingError::BadValue {
                    what: format!("MVNX frame {fi} <{n}>: count of values"),
                    value: v.len().to_string(),
                });
            }
            Ok(Some(v))
        };
        let ori = need("orientation", 4)?.ok_or(RecordingError::BadValue {
            what: format!("MVNX frame {fi}"),
            value: "no <orientation>".into(),
        })?;
        let pos = need("position", 3)?.ok_or(RecordingError::BadValue {
            what: format!("MVNX frame {fi}"),
            value: "no <position>".into(),
        })?;
        let vel = need("velocity", 3)?;
        let mut poses = Vec::new();
        let mut linear = Vec::new();
        for (i, s) in seg_ids.iter().enumerate() {
            let Some(s) = s else { continue };
            let p = [
                pos[3 * i] as f32,
                pos[3 * i + 1] as f32,
                pos[3 * i + 2] as f32,
            ];
            let q = [
                ori[4 * i] as f32,
                ori[4 * i + 1] as f32,
                ori[4 * i + 2] as f32,
                ori[4 * i + 3] as f32,
            ];
            poses.push(PoseItem {
                segment_id: s.id(),
                position: p,
                quaternion_wxyz: q,
            });
            if let Some(v) = &vel {
                linear.push(LinearItem {
                    segment_id: s.id(),
                    position: p,
                    velocity: [v[3 * i] as f32, v[3 * i + 1] as f32, v[3 * i + 2] as f32],
                    acceleration: [0.0; 3],
                });
            }
        }
        let mut jitems = Vec::new();
        if let Some(t) = field("jointAngle") {
            let v = numbers("jointAngle", fi, t)?;
            if v.len() != 3 * joints.len() {
                return Err(RecordingError::BadValue {
                    what: format!(
                        "MVNX frame {fi} <jointAngle>: values for {} joints",
                        joints.len()
                    ),
                    value: v.len().to_string(),
                });
            }
            for (k, pair) in joint_pairs.iter().enumerate() {
                if let Some((a, b)) = pair {
                    jitems.push(JointAngleItem {
                        parent_point: a.id() * 256,
                        child_point: b.id() * 256,
                        angles_deg: [v[3 * k] as f32, v[3 * k + 1] as f32, v[3 * k + 2] as f32],
                    });
                }
            }
        }
        let com = match field("centerOfMass") {
            Some(t) => {
                let v = numbers("centerOfMass", fi, t)?;
                let pos = |k: usize| [v[k] as f32, v[k + 1] as f32, v[k + 2] as f32];
                match v.len() {
                    3 => Some(CenterOfMass {
                        position: pos(0),
                        velocity_acceleration: None,
                    }),
                    9 => Some(CenterOfMass {
                        position: pos(0),
                        velocity_acceleration: Some((pos(3), pos(6))),
                    }),
                    n => {
                        return Err(RecordingError::BadValue {
                            what: format!("MVNX frame {fi} <centerOfMass>: count of values"),
                            value: n.to_string(),
                        });
                    }
                }
            }
            None => None,
        };
        let parts = MvnParts {
            time: (f.time_ms - t0) / 1000.0,
            poses: &poses,
            joints: (!jitems.is_empty()).then_some(&jitems[..]),
            linear: vel.is_some().then_some(&linear[..]),
            com: com.as_ref(),
        };
        let s = from_mvn(&parts, None).map_err(RecordingError::Human)?;
        all_measured &= s.velocity_source == VelocitySource::Measured;
        samples.push(s);
    }
    if !all_measured {
        fill_velocities(&mut samples, rate_hz);
    }
    Ok(Recording {
        format: Format::Mvnx,
        rate_hz,
        samples,
        events: Vec::new(),
        reference_angles: Vec::new(),
        segments_found: seg_ids
            .iter()
            .zip(&segments)
            .filter_map(|(s, l)| s.map(|s| (s, l.clone())))
            .collect(),
        joints_found: joints.iter().map(|j| j.0.clone()).collect(),
        notes: vec![format!(
            "MVNX version {}",
            if version.is_empty() { "?" } else { &version }
        )],
    })
}

/// What [`write_mvnx`] puts in each frame.
#[derive(Clone, Copy, Debug)]
pub struct MvnxWriteOptions {
    /// MVNX version, 3 or 4 (point positions as `pos_s` or `pos_b`).
    pub version: u8,
    /// Write `jointAngle` for the six leg joints (from the samples' angles).
    pub joint_angles: bool,
    /// Write `velocity` (feet and toes from the samples, other segments
    /// by central differences of the positions).
    pub velocity: bool,
}

const LEG_JOINTS: [(&str, Segment, Segment); 6] = [
    ("jRightHip", Segment::Pelvis, Segment::RightUpperLeg),
    ("jRightKnee", Segment::RightUpperLeg, Segment::RightLowerLeg),
    ("jRightAnkle", Segment::RightLowerLeg, Segment::RightFoot),
    ("jLeftHip", Segment::Pelvis, Segment::LeftUpperLeg),
    ("jLeftKnee", Segment::LeftUpperLeg, Segment::LeftLowerLeg),
    ("jLeftAnkle", Segment::LeftLowerLeg, Segment::LeftFoot),
];

/// Writes `rec` as an MVNX file (used by tests to make MVNX files from
/// other recordings at run time). One `tpose` calibration frame precedes the
/// data; `centerOfMass` is written when every sample has one.
pub fn write_mvnx(
    rec: &Recording,
    out: &mut impl Write,
    opts: MvnxWriteOptions,
) -> std::io::Result<()> {
    let pos_attr = if opts.version >= 4 { "pos_b" } else { "pos_s" };
    writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        out,
        r#"<mvnx version="{}" xmlns="http://www.xsens.com/mvn/mvnx">"#,
        opts.version
    )?;
    writeln!(
        out,
        r#"<subject label="walkmimic" frameRate="{}" segmentCount="23">"#,
        rec.rate_hz
    )?;
    writeln!(out, "<segments>")?;
    for s in Segment::ALL {
        writeln!(
            out,
            r#"<segment label="{}" id="{}"><points><point label="p{}"><{pos_attr}>0 0 0</{pos_attr}></point></points></segment>"#,
            s.name(),
            s.id(),
            s.name()
        )?;
    }
    writeln!(out, "</segments>")?;
    if opts.joint_angles {
        writeln!(out, "<joints>")?;
        for (label, a, b) in LEG_JOINTS {
            writeln!(
                out,
                "<joint label=\"{label}\"><connector1>{}/{label}</connector1><connector2>{}/{label}</connector2></joint>",
                a.name(),
                b.name()
            )?;
        }
        writeln!(out, "</joints>")?;
    }
    writeln!(out, "<frames segmentCount=\"23\">")?;
    let join = |v: &mut dyn Iterator<Item = f64>| {
        v.map(|x| format!("{x:.9}")).collect::<Vec<_>>().join(" ")
    };
    writeln!(
        out,
        r#"<frame time="0" index="-1" tc="00:00:00:00" ms="0" type="tpose"><orientation>{}</orientation><position>{}</position></frame>"#,
        join(&mut (0..23).flat_map(|_| [1.0, 0.0, 0.0, 0.0])),
        join(&mut (0..69).map(|_| 0.0))
    )?;
    let n = rec.samples.len();
    let with_com = rec.samples.iter().all(|s| s.com.is_some());
    for (i, s) in rec.samples.iter().enumerate() {
        let ms = (s.time * 1000.0).round() as i64;
        write!(
            out,
            r#"<frame time="{ms}" index="{i}" tc="" ms="{ms}" type="normal">"#
        )?;
        write!(
            out,
            "<orientation>{}</orientation>",
            join(&mut s.segments.iter().flat_map(|p| p.orientation))
        )?;
        write!(
            out,
            "<position>{}</position>",
            join(&mut s.segments.iter().flat_map(|p| p.position))
        )?;
        if opts.velocity {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = rec.samples[b].time - rec.samples[a].time;
            let v: Vec<f64> = Segment::ALL
                .iter()
                .flat_map(|seg| {
                    let side_point = Side::BOTH.iter().find_map(|&side| {
                        if *seg == Segment::foot(side) {
                            Some(s.foot(side).velocity)
                        } else if *seg == Segment::toe(side) {
                            Some(s.toe(side).velocity)
                        } else {
                            None
                        }
                    });
                    side_point.unwrap_or_else(|| {
                        let pa = rec.samples[a].segment(*seg).position;
                        let pb = rec.samples[b].segment(*seg).position;
                        [0, 1, 2].map(|k| if dt > 0.0 { (pb[k] - pa[k]) / dt } else { 0.0 })
                    })
                })
                .collect();
            write!(out, "<velocity>{}</velocity>", join(&mut v.into_iter()))?;
        }
        if opts.joint_angles {
            let mut v = Vec::new();
            for side in [Side::Right, Side::Left] {
                let a = |d: HumanDof| s.angle(side, d).to_degrees();
                v.extend([
                    a(HumanDof::HipAbduction),
                    a(HumanDof::HipInternalRotation),
                    a(HumanDof::HipFlexion),
                ]);
                v.extend([0.0, 0.0, a(HumanDof::KneeFlexion)]);
                v.extend([
                    a(HumanDof::AnkleInversion),
                    0.0,
                    a(HumanDof::AnkleDorsiflexion),
                ]);
            }
            write!(out, "<jointAngle>{}</jointAngle>", join(&mut v.into_iter()))?;
        }
        if with_com && let Some(c) = s.com {
            write!(
                out,
                "<centerOfMass>{}</centerOfMass>",
                join(&mut c.position.into_iter())
            )?;
        }
        writeln!(out, "</frame>")?;
    }
    writeln!(out, "</frames>\n</subject>\n</mvnx>")?;
    Ok(())
}
