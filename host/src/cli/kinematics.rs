//! `walkmimic kinematics`: forward kinematics, frame and COM Jacobians at
//! one configuration, as JSON.
use super::CliResult;
use nalgebra::{Quaternion, SMatrix, SVector, Translation3, UnitQuaternion};
use serde_json::{Value, json};
use walkmimic_core::kinematics::{
    Data, Pose, centroidal_map, forward_kinematics, frame_jacobian, frame_placement,
};
use walkmimic_core::model::Model;
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

/// Arguments of `walkmimic kinematics`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The leg joint angles (rad) in the sidecar's leg order, comma separated.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    q: Vec<f64>,
    /// Base (pelvis) position and orientation body-to-world as a quaternion:
    /// x,y,z,qw,qx,qy,qz. Default: the zero-angle standing pose with the
    /// soles on z = 0.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    base: Option<Vec<f64>>,
    /// Print JSON (the only output format).
    #[arg(long)]
    json: bool,
}

/// The base placement that puts the soles on z = 0 at zero joint angles
/// (base level, x = y = 0).
pub fn standing_base(model: &Model<NQ>) -> Result<Pose, Box<dyn std::error::Error>> {
    let mut data: Data<NQ, NV> = Data::new(model);
    forward_kinematics(model, &mut data, &Pose::identity(), &SVector::zeros())?;
    let z = frame_placement(model, &data, ROBOT.legs[0].sole_frame)?
        .translation
        .vector
        .z;
    Ok(Pose::from_parts(
        Translation3::new(0.0, 0.0, -z),
        nalgebra::Rotation3::identity(),
    ))
}

fn rows<const R: usize>(m: &SMatrix<f64, R, NV>) -> Value {
    Value::Array(
        (0..R)
            .map(|r| json!((0..NV).map(|c| m[(r, c)]).collect::<Vec<_>>()))
            .collect(),
    )
}

/// Runs the command.
pub fn run(args: Args) -> CliResult {
    if args.q.len() != NQ {
        return Err(format!(
            "--q needs {NQ} joint angles in the order {}; got {}",
            MODEL.joints.map(|j| j.name).join(","),
            args.q.len()
        )
        .into());
    }
    let q = SVector::<f64, NQ>::from_iterator(args.q.iter().copied());
    for (i, j) in MODEL.joints.iter().enumerate() {
        if !(j.limits.lower..=j.limits.upper).contains(&q[i]) {
            eprintln!(
                "walkmimic: note: {} = {} is outside its limits [{}, {}]",
                j.name, q[i], j.limits.lower, j.limits.upper
            );
        }
    }
    let base = match &args.base {
        None => standing_base(&MODEL)?,
        Some(b) => {
            let [x, y, z, qw, qx, qy, qz] = b[..] else {
                return Err(
                    format!("--base needs 7 numbers x,y,z,qw,qx,qy,qz; got {}", b.len()).into(),
                );
            };
            let quat = Quaternion::new(qw, qx, qy, qz);
            let n = quat.norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(format!(
                    "--base quaternion [{qw}, {qx}, {qy}, {qz}] cannot be normalised"
                )
                .into());
            }
            Pose::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_quaternion(quat).to_rotation_matrix(),
            )
        }
    };
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    forward_kinematics(&MODEL, &mut data, &base, &q)?;
    centroidal_map(&MODEL, &mut data);
    let mut frames = serde_json::Map::new();
    let names = [
        MODEL.frames[ROBOT.legs[0].sole_frame].name,
        MODEL.frames[ROBOT.legs[1].sole_frame].name,
        MODEL.frames[ROBOT.base_frame].name,
    ];
    let mut jac = SMatrix::<f64, 6, NV>::zeros();
    for name in names {
        let idx = MODEL.frame_index(name).ok_or("frame vanished")?;
        let pose = frame_placement(&MODEL, &data, idx)?;
        frame_jacobian(&MODEL, &data, idx, &mut jac)?;
        let uq = UnitQuaternion::from_rotation_matrix(&pose.rotation);
        let t = pose.translation.vector;
        frames.insert(
            name.to_string(),
            json!({
                "position": [t.x, t.y, t.z],
                "quaternion_wxyz": [uq.w, uq.i, uq.j, uq.k],
                "jacobian": rows(&jac),
            }),
        );
    }
    let out = json!({
        "robot": MODEL.name,
        "urdf_sha256": MODEL.urdf_sha256,
        "mass": data.mass,
        "com": [data.com.x, data.com.y, data.com.z],
        "frames": frames,
        "com_jacobian": rows(&data.j_com),
    });
    let _ = args.json; // JSON is the only format; the flag is accepted for clarity.
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
