//! JSON views of datagrams and live samples (for `walkmimic mvn`).
use super::LiveSample;
use serde_json::{Value, json};
use walkmimic_core::human::{DOFS, HumanSample, Segment};
use walkmimic_core::model::Side;
use walkmimic_core::mvn::{Datagram, Payload};

fn dof_name(i: usize) -> &'static str {
    [
        "hip_flexion",
        "hip_abduction",
        "hip_internal_rotation",
        "knee_flexion",
        "ankle_dorsiflexion",
        "ankle_inversion",
    ]
    .get(i)
    .copied()
    .unwrap_or("?")
}

/// One datagram as JSON: header fields, then the payload by type
/// (`segments` for 01/02/05, `points`, `joints`, `kinematics`, `com`,
/// `meta`, `scale`, `time_of_day`).
pub fn datagram_json(d: &Datagram) -> Value {
    let h = &d.header;
    let mut v = json!({
        "type": h.message_type.number(),
        "sample_counter": h.sample_counter,
        "datagram_counter": h.datagram_counter,
        "items": h.item_count,
        "time_code_ms": h.time_code_ms,
        "character_id": h.character_id,
        "body_segment_count": h.body_segment_count,
        "prop_count": h.prop_count,
        "finger_segment_count": h.finger_segment_count,
        "payload_size": h.payload_size,
    });
    let body = match &d.payload {
        Payload::PoseEuler(items) => json!({"segments": items.iter().map(|i| json!({
            "id": i.segment_id, "position": i.position, "euler_deg": i.euler_deg})).collect::<Vec<_>>()}),
        Payload::PoseQuaternion(items) | Payload::PoseUnity(items) => {
            json!({"segments": items.iter().map(|i| json!({
            "id": i.segment_id, "position": i.position, "quaternion_wxyz": i.quaternion_wxyz})).collect::<Vec<_>>()})
        }
        Payload::PointPositions(items) => json!({"points": items.iter().map(|i| json!({
            "id": i.point_id, "position": i.position})).collect::<Vec<_>>()}),
        Payload::JointAngles(items) => json!({"joints": items.iter().map(|i| json!({
            "parent": i.parent_point, "child": i.child_point, "angles_deg": i.angles_deg})).collect::<Vec<_>>()}),
        Payload::LinearKinematics(items) => json!({"kinematics": items.iter().map(|i| json!({
            "id": i.segment_id, "position": i.position, "velocity": i.velocity,
            "acceleration": i.acceleration})).collect::<Vec<_>>()}),
        Payload::AngularKinematics(items) => json!({"kinematics": items.iter().map(|i| json!({
            "id": i.segment_id, "quaternion_wxyz": i.quaternion_wxyz, "angular_velocity": i.angular_velocity,
            "angular_acceleration": i.angular_acceleration})).collect::<Vec<_>>()}),
        Payload::CenterOfMass(c) => json!({"com": {
            "position": c.position,
            "velocity": c.velocity_acceleration.map(|(v, _)| v),
            "acceleration": c.velocity_acceleration.map(|(_, a)| a)}}),
        Payload::MetaData(m) => {
            json!({"meta": m.pairs().map(|(k, v)| json!([k, v])).collect::<Vec<_>>()})
        }
        Payload::ScaleInfo(s) => json!({"scale": {
            "segments": s.segments.iter().map(|g| json!({"name": g.name.as_str(), "position": g.position})).collect::<Vec<_>>(),
            "points": s.points.iter().map(|p| json!({"segment": p.segment_id, "point": p.point_id,
                "name": p.name.as_str(), "flags": p.flags, "position": p.position})).collect::<Vec<_>>()}}),
        Payload::TimeCode(t) => {
            json!({"time_of_day": format!("{:02}:{:02}:{:02}.{:03}", t.hours, t.minutes, t.seconds, t.millis)})
        }
    };
    if let (Value::Object(a), Value::Object(b)) = (&mut v, body) {
        a.extend(b);
    }
    v
}

/// A human sample as JSON (time, leg angles in degrees, feet, toes,
/// pelvis, COM).
pub fn human_json(s: &HumanSample) -> Value {
    let leg = |side: Side| {
        let mut m = serde_json::Map::new();
        for (i, d) in DOFS.iter().enumerate() {
            m.insert(dof_name(i).into(), json!(s.angle(side, *d).to_degrees()));
        }
        Value::Object(m)
    };
    let pt = |p: &walkmimic_core::human::PointState| json!({"position": p.position, "velocity": p.velocity});
    json!({
        "time": s.time,
        "angles_deg": {"right": leg(Side::Right), "left": leg(Side::Left)},
        "feet": {"right": pt(s.foot(Side::Right)), "left": pt(s.foot(Side::Left))},
        "toes": {"right": pt(s.toe(Side::Right)), "left": pt(s.toe(Side::Left))},
        "pelvis": {"position": s.segment(Segment::Pelvis).position, "quaternion_wxyz": s.segment(Segment::Pelvis).orientation},
        "velocity_source": format!("{:?}", s.velocity_source),
        "com": s.com.map(|c| pt(&c)),
    })
}

/// A live sample as JSON.
pub fn live_json(s: &LiveSample) -> Value {
    let mut v =
        json!({"seq": s.seq, "sample_counter": s.sample_counter, "time_code_ms": s.time_code_ms});
    if let (Value::Object(a), Value::Object(b)) = (&mut v, human_json(&s.human)) {
        a.extend(b);
    }
    v
}
