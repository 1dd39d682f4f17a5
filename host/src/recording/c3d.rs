//! C3D reader: joint centres and segment axes to anatomical frames, plus the
//! file's own gait events and angle outputs.
//!
//! Point data come through the `c3dio` crate. Its event reader (0.8.0)
//! loses the event times (`EVENT:TIMES` is read with `len % 2` rows instead of
//! `len / 2`), so the `EVENT` group is read here from the parameter section
//! against the C3D specification (Intel, DEC and MIPS processor formats).
//!
//! Points used (first label found, case-insensitive, plain Plug-in Gait
//! names before `_CGM_2.4` variants): hip, knee, ankle and forefoot joint
//! centres (`LHJC`, `LKJC`, `LAJC`, `LFJC`; the toe marker `LTOE` if there
//! is no forefoot centre), the pelvis origin `PELO` (else the midpoint of the
//! hip centres), and when present the segment axis points `<SEG>O/A/L/P`
//! (origin, anterior, lateral, proximal) of `PEL`, `LFE`/`RFE`, `LTI`/`RTI`,
//! `LFO`/`RFO`, `LTO`/`RTO`, whose rotations are calibrated to anatomical
//! frames as described in [`super::skeleton`]. Without axis points the frames
//! come from the joint centres alone.
//!
//! Time: the recording's clock starts at the first stored frame. C3D frame
//! numbers are 1-based and event times count from frame 1 at 0 s, so the
//! first stored frame is at `(first_frame - 1) / rate` on the event clock
//! (0.62 s for the shared gait-lab walk) and events are shifted by that.
//!
//! Missing samples: a point sample with a negative residual (the C3D
//! "invalid" flag) or stored as exactly (0, 0, 0) is missing. Interior gaps
//! up to [`C3dOptions::max_gap_s`] are filled by linear interpolation (and
//! noted); longer gaps and gaps at either end are
//! [`RecordingError::MissingSamples`].
use super::skeleton::{RawFrame, build_samples};
use super::{EventKind, Format, GaitEvent, Recording, RecordingError, ReferenceAngles, read_file};
use std::path::Path;
use walkmimic_core::human::Segment;
use walkmimic_core::human::rot::{self, Mat3};
use walkmimic_core::model::Side;

/// Options of the C3D reader.
#[derive(Clone, Debug)]
pub struct C3dOptions {
    /// Longest interior gap (s) of missing samples filled by interpolation.
    pub max_gap_s: f64,
}

impl Default for C3dOptions {
    fn default() -> Self {
        C3dOptions { max_gap_s: 0.1 }
    }
}

/// Reads a C3D file.
pub fn load_c3d(path: &Path, opts: &C3dOptions) -> Result<Recording, RecordingError> {
    let bytes = read_file(path)?;
    from_c3d_bytes(&bytes, opts)
}

/// One parameter of the C3D parameter section.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// Character data, one string per column (trimmed).
    Chars(Vec<String>),
    /// Bytes.
    Bytes(Vec<u8>),
    /// 16-bit integers.
    Ints(Vec<i16>),
    /// Floats.
    Floats(Vec<f32>),
}

#[derive(Clone, Copy)]
enum Proc {
    Intel,
    Dec,
    Mips,
}

impl Proc {
    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Proc::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }
    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Proc::Intel => f32::from_le_bytes(b),
            Proc::Mips => f32::from_be_bytes(b),
            // VAX F-float: words swapped, exponent bias 128 and hidden bit 0.1:
            // reinterpreted as IEEE it is 4 x too large.
            Proc::Dec => f32::from_le_bytes([b[2], b[3], b[0], b[1]]) / 4.0,
        }
    }
}

fn c3d_err(message: impl Into<String>) -> RecordingError {
    RecordingError::C3d {
        message: message.into(),
    }
}

fn processor(bytes: &[u8]) -> Result<Proc, RecordingError> {
    let start_block = *bytes.first().ok_or_else(|| c3d_err("empty file"))? as usize;
    let at = start_block.checked_sub(1).map(|b| b * 512 + 3);
    match at.and_then(|a| bytes.get(a)) {
        Some(84) => Ok(Proc::Intel),
        Some(85) => Ok(Proc::Dec),
        Some(86) => Ok(Proc::Mips),
        Some(p) => Err(c3d_err(format!("unknown processor type {p}"))),
        None => Err(c3d_err("parameter section past the end of the file")),
    }
}

/// The header's frame range and layout must fit the file: a file cut short
/// is an error, not fewer frames.
fn check_length(bytes: &[u8]) -> Result<(), RecordingError> {
    let proc = processor(bytes)?;
    let h = bytes
        .get(..512)
        .ok_or_else(|| c3d_err(format!("{} bytes: no 512-byte header", bytes.len())))?;
    let w = |i: usize| proc.i16([h[2 * i], h[2 * i + 1]]) as u16 as usize;
    let (points, analog, first, last, data_block) = (w(1), w(2), w(3), w(4), w(8));
    let scale = proc.f32([h[12], h[13], h[14], h[15]]);
    let word = if scale < 0.0 { 4 } else { 2 };
    let frames = (last + 1).saturating_sub(first);
    let need = data_block.saturating_sub(1) * 512 + frames * (4 * points + analog) * word;
    if bytes.len() < need {
        return Err(c3d_err(format!(
            "truncated: {frames} frames of {points} points and {analog} analog values need {need} bytes, the file has {}",
            bytes.len()
        )));
    }
    Ok(())
}

/// Reads every parameter of the file's parameter section as
/// `(GROUP, PARAMETER, value)`, names upper-cased.
pub fn read_parameters(bytes: &[u8]) -> Result<Vec<(String, String, ParamValue)>, RecordingError> {
    let start_block = *bytes.first().ok_or_else(|| c3d_err("empty file"))? as usize;
    if start_block == 0 {
        return Err(c3d_err("parameter section start block is 0"));
    }
    let base = (start_block - 1) * 512;
    let head = bytes
        .get(base..base + 4)
        .ok_or_else(|| c3d_err("parameter section past the end of the file"))?;
    let proc = match head[3] {
        84 => Proc::Intel,
        85 => Proc::Dec,
        86 => Proc::Mips,
        p => return Err(c3d_err(format!("unknown processor type {p}"))),
    };
    let mut groups: Vec<(i8, String)> = Vec::new();
    let mut params: Vec<(i8, String, ParamValue)> = Vec::new();
    let mut pos = base + 4;
    let get = |a: usize, n: usize| {
        bytes
            .get(a..a + n)
            .ok_or_else(|| c3d_err(format!("parameter record at byte {a} runs past the end")))
    };
    loop {
        let h = get(pos, 2)?;
        let name_len = (h[0] as i8).unsigned_abs() as usize;
        let id = h[1] as i8;
        if name_len == 0 || id == 0 {
            break;
        }
        let name = String::from_utf8_lossy(get(pos + 2, name_len)?)
            .trim()
            .to_ascii_uppercase();
        let off_at = pos + 2 + name_len;
        let o = get(off_at, 2)?;
        let offset = proc.i16([o[0], o[1]]);
        let body = off_at + 2;
        if id < 0 {
            groups.push((-id, name));
        } else {
            let t = get(body, 2)?;
            let ty = t[0] as i8;
            let nd = t[1] as usize;
            let dims: Vec<usize> = get(body + 2, nd)?.iter().map(|&d| d as usize).collect();
            let count: usize = dims.iter().product();
            let data_at = body + 2 + nd;
            let value = match ty {
                -1 => {
                    let raw = get(data_at, count)?;
                    let col = dims.first().copied().unwrap_or(count).max(1);
                    let strings = if nd <= 1 {
                        vec![String::from_utf8_lossy(raw).trim().to_string()]
                    } else {
                        raw.chunks(col)
                            .map(|c| String::from_utf8_lossy(c).trim().to_string())
                            .collect()
                    };
                    ParamValue::Chars(strings)
                }
                1 => ParamValue::Bytes(get(data_at, count)?.to_vec()),
                2 => ParamValue::Ints(
                    get(data_at, 2 * count)?
                        .chunks(2)
                        .map(|c| proc.i16([c[0], c[1]]))
                        .collect(),
                ),
                4 => ParamValue::Floats(
                    get(data_at, 4 * count)?
                        .chunks(4)
                        .map(|c| proc.f32([c[0], c[1], c[2], c[3]]))
                        .collect(),
                ),
                other => {
                    return Err(c3d_err(format!(
                        "parameter {name}: unknown data type {other}"
                    )));
                }
            };
            params.push((id, name, value));
        }
        if offset <= 0 {
            break;
        }
        pos = off_at + offset as usize;
    }
    Ok(params
        .into_iter()
        .map(|(gid, name, v)| {
            let g = groups
                .iter()
                .find(|(i, _)| *i == gid)
                .map(|(_, n)| n.clone())
                .unwrap_or_default();
            (g, name, v)
        })
        .collect())
}

/// The gait events of the `EVENT` group, times on the event clock (s from
/// frame 1).
fn read_events(bytes: &[u8]) -> Result<Vec<GaitEvent>, RecordingError> {
    let params = read_parameters(bytes)?;
    let find = |n: &str| {
        params
            .iter()
            .find(|(g, p, _)| g == "EVENT" && p == n)
            .map(|(_, _, v)| v)
    };
    let used = match find("USED") {
        Some(ParamValue::Ints(v)) => v.first().copied().unwrap_or(0).max(0) as usize,
        _ => return Ok(Vec::new()),
    };
    let times = match find("TIMES") {
        Some(ParamValue::Floats(v)) => v.clone(),
        _ => return Err(c3d_err("EVENT:USED without EVENT:TIMES")),
    };
    let strings = |n: &str| match find(n) {
        Some(ParamValue::Chars(v)) => v.clone(),
        _ => Vec::new(),
    };
    let labels = strings("LABELS");
    let contexts = strings("CONTEXTS");
    let mut out = Vec::with_capacity(used);
    for i in 0..used {
        let (Some(m), Some(s)) = (times.get(2 * i), times.get(2 * i + 1)) else {
            return Err(c3d_err(format!(
                "EVENT:TIMES has no entry for event {i} of {used}"
            )));
        };
        let label = labels.get(i).cloned().unwrap_or_default();
        let context = contexts
            .get(i)
            .map(|c| c.to_ascii_lowercase())
            .unwrap_or_default();
        let side = match context.as_str() {
            "left" => Some(Side::Left),
            "right" => Some(Side::Right),
            _ => None,
        };
        let kind = match label.to_ascii_lowercase().as_str() {
            "foot strike" => EventKind::FootStrike,
            "foot off" => EventKind::FootOff,
            _ => EventKind::Other,
        };
        out.push(GaitEvent {
            time: 60.0 * f64::from(*m) + f64::from(*s),
            side,
            kind,
            label,
        });
    }
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(out)
}

/// Fills missing samples of one point track (see the module docs).
fn fill_gaps(
    label: &str,
    track: &mut [Option<[f64; 3]>],
    max_gap: usize,
    notes: &mut Vec<String>,
) -> Result<(), RecordingError> {
    let n = track.len();
    let mut i = 0;
    while i < n {
        if track[i].is_some() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && track[i].is_none() {
            i += 1;
        }
        let count = i - start;
        if start == 0 || i == n || count > max_gap {
            return Err(RecordingError::MissingSamples {
                point: label.to_string(),
                first_frame: start,
                count,
            });
        }
        let (Some(a), Some(b)) = (track[start - 1], track[i]) else {
            return Err(RecordingError::MissingSamples {
                point: label.to_string(),
                first_frame: start,
                count,
            });
        };
        for (k, slot) in track[start..i].iter_mut().enumerate() {
            let u = (k + 1) as f64 / (count + 1) as f64;
            *slot = Some([0, 1, 2].map(|c| a[c] + u * (b[c] - a[c])));
        }
        notes.push(format!(
            "{label}: filled {count} missing samples from frame {start}"
        ));
    }
    Ok(())
}

/// Converts a C3D file in memory.
pub fn from_c3d_bytes(bytes: &[u8], opts: &C3dOptions) -> Result<Recording, RecordingError> {
    // `c3dio` indexes with `unwrap` in places: a panic on malformed input is
    // turned into an error here rather than taking the caller down.
    let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        c3dio::C3d::from_bytes(bytes).map_err(|e| e.to_string())
    }))
    .map_err(|_| c3d_err("the C3D reader failed on malformed data"))?;
    let c3d = parsed.map_err(c3d_err)?;
    check_length(bytes)?;
    let p = &c3d.points;
    let rate_hz = f64::from(p.frame_rate);
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(RecordingError::BadValue {
            what: "C3D point rate".into(),
            value: rate_hz.to_string(),
        });
    }
    let n = p.points.rows();
    if n == 0 || p.points.cols() == 0 {
        return Err(RecordingError::NoFrames);
    }
    let labels: Vec<String> = p.labels.iter().map(|l| l.trim().to_string()).collect();
    let unit = p
        .units
        .iter()
        .collect::<String>()
        .trim()
        .to_ascii_lowercase();
    let scale = match unit.as_str() {
        "mm" | "" => 0.001,
        "cm" => 0.01,
        "m" => 1.0,
        other => {
            return Err(RecordingError::BadValue {
                what: "C3D POINT:UNITS".into(),
                value: other.into(),
            });
        }
    };
    let mut notes = vec![format!(
        "point units: {}",
        if unit.is_empty() {
            "mm (assumed)"
        } else {
            &unit
        }
    )];
    let find = |names: &[&str]| -> Option<usize> {
        for want in names {
            if let Some(i) = labels.iter().position(|l| l.eq_ignore_ascii_case(want)) {
                return Some(i);
            }
        }
        None
    };
    let raw_track = |i: usize| -> Vec<Option<[f64; 3]>> {
        (0..n)
            .map(|f| {
                let m = &p.points[(f, i)];
                let v = m.point.map(f64::from);
                let missing = m.residual < 0.0 || v == [0.0; 3] || !v.iter().all(|x| x.is_finite());
                (!missing).then_some(v)
            })
            .collect()
    };
    let max_gap = (opts.max_gap_s * rate_hz).round() as usize;
    let track = |names: &[&str],
                 notes: &mut Vec<String>|
     -> Result<Option<Vec<[f64; 3]>>, RecordingError> {
        let Some(i) = find(names) else {
            return Ok(None);
        };
        let mut t = raw_track(i);
        fill_gaps(&labels[i], &mut t, max_gap, notes)?;
        Ok(Some(
            t.into_iter()
                .map(|v| v.unwrap_or([0.0; 3]).map(|x| x * scale))
                .collect(),
        ))
    };
    let jc = |side: &str, c: &str| [format!("{side}{c}"), format!("{side}{c}_CGM_2.4")];
    let mut origins: Vec<(Segment, Vec<[f64; 3]>)> = Vec::new();
    for (side, s) in [("L", Side::Left), ("R", Side::Right)] {
        let roles = [
            (Segment::upper_leg(s), vec![jc(side, "HJC")]),
            (Segment::lower_leg(s), vec![jc(side, "KJC")]),
            (Segment::foot(s), vec![jc(side, "AJC")]),
            (
                Segment::toe(s),
                vec![
                    jc(side, "FJC"),
                    [format!("{side}TOE"), format!("{side}TOE")],
                ],
            ),
        ];
        for (seg, cands) in roles {
            let names: Vec<&str> = cands.iter().flatten().map(String::as_str).collect();
            let t = track(&names, &mut notes)?.ok_or_else(|| RecordingError::MissingSegment {
                segment: seg.name(),
                frame: 0,
            })?;
            origins.push((seg, t));
        }
    }
    let pelvis = match track(&["PELO", "PELVIS_CGM_2.4O"], &mut notes)? {
        Some(t) => t,
        None => {
            let l = &origins
                .iter()
                .find(|(s, _)| *s == Segment::LeftUpperLeg)
                .map(|(_, t)| t.clone())
                .unwrap_or_default();
            let r = &origins
                .iter()
                .find(|(s, _)| *s == Segment::RightUpperLeg)
                .map(|(_, t)| t.clone())
                .unwrap_or_default();
            l.iter()
                .zip(r)
                .map(|(a, b)| [0, 1, 2].map(|k| 0.5 * (a[k] + b[k])))
                .collect()
        }
    };
    origins.push((Segment::Pelvis, pelvis));
    // Segment axes.
    let mut axes: Vec<(Segment, Vec<Mat3>)> = Vec::new();
    let axis_sets = [
        (Segment::Pelvis, "PEL", "PELVIS_CGM_2.4"),
        (Segment::LeftUpperLeg, "LFE", "LFEMUR_CGM_2.4"),
        (Segment::LeftLowerLeg, "LTI", "LTIBIA_CGM_2.4"),
        (Segment::LeftFoot, "LFO", "LFOOT_CGM_2.4"),
        (Segment::LeftToe, "LTO", "LTOES_CGM_2.4"),
        (Segment::RightUpperLeg, "RFE", "RFEMUR_CGM_2.4"),
        (Segment::RightLowerLeg, "RTI", "RTIBIA_CGM_2.4"),
        (Segment::RightFoot, "RFO", "RFOOT_CGM_2.4"),
        (Segment::RightToe, "RTO", "RTOES_CGM_2.4"),
    ];
    for (seg, a, b) in axis_sets {
        let mut pts = Vec::new();
        for k in ["O", "A", "L", "P"] {
            match track(&[&format!("{a}{k}"), &format!("{b}{k}")], &mut notes)? {
                Some(t) => pts.push(t),
                None => break,
            }
        }
        if pts.len() == 4 {
            let mut frames = Vec::with_capacity(n);
            for (f, ((&o, &l), &p)) in pts[0].iter().zip(&pts[2]).zip(&pts[3]).enumerate() {
                let z = rot::unit(rot::sub(p, o));
                let l = rot::sub(l, o);
                let m = z.and_then(|z| {
                    let y = rot::unit(rot::sub(l, z.map(|v| v * rot::dot(l, z))))?;
                    Some(rot::from_columns(rot::cross(y, z), y, z))
                });
                frames.push(m.ok_or(RecordingError::DegenerateFrame {
                    segment: seg.name(),
                    frame: f,
                })?);
            }
            axes.push((seg, frames));
        }
    }
    if !axes.is_empty() {
        notes.push(format!(
            "segment axes from the file for {} segments",
            axes.len()
        ));
    }
    let first_time = (f64::from(p.first_frame) - 1.0) / rate_hz;
    let mut frames = Vec::with_capacity(n);
    for f in 0..n {
        let mut raw = RawFrame::new(f as f64 / rate_hz);
        for (seg, t) in &origins {
            raw.origin[seg.index()] = Some(t[f]);
        }
        for (seg, t) in &axes {
            raw.source_rot[seg.index()] = Some(t[f]);
        }
        frames.push(raw);
    }
    let samples = build_samples(&frames, rate_hz)?;
    let mut events = read_events(bytes)?;
    for e in &mut events {
        e.time -= first_time;
    }
    notes.push(format!(
        "first stored frame {} at {first_time:.3} s of the capture clock",
        p.first_frame
    ));
    let reference_angles = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| l.contains("Angle"))
        .map(|(i, l)| ReferenceAngles {
            label: l.clone(),
            side: match l.chars().next() {
                Some('L') => Some(Side::Left),
                Some('R') => Some(Side::Right),
                _ => None,
            },
            values_deg: raw_track(i)
                .into_iter()
                .map(|v| v.unwrap_or([f64::NAN; 3]))
                .collect(),
        })
        .collect();
    let mut segments_found: Vec<(Segment, String)> = Vec::new();
    for (seg, _) in &origins {
        segments_found.push((*seg, seg.name().to_string()));
    }
    segments_found.sort_by_key(|(s, _)| s.index());
    Ok(Recording {
        format: Format::C3d,
        rate_hz,
        samples,
        events,
        reference_angles,
        segments_found,
        joints_found: labels,
        notes,
    })
}
