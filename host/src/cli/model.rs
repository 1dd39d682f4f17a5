//! `walkmimic model`: a human-readable summary of the robot the build
//! selected (bodies, joints, limits, mass, COM at zero).
use super::CliResult;
use walkmimic_core::kinematics::{Data, center_of_mass, forward_kinematics, frame_placement};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

/// Arguments of `walkmimic model`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Prints the summary.
pub fn run(_args: Args) -> CliResult {
    let m = &MODEL;
    println!("robot {} (URDF sha256 {})", m.name, m.urdf_sha256);
    println!(
        "{} controlled joints, {} velocity coordinates (6 floating base + joints), {} frames",
        NQ,
        NV,
        m.frames.len()
    );
    println!(
        "base body '{}': {:.4} kg (with every held and fixed link merged in)",
        m.base_link, m.base_inertia.mass
    );
    println!(
        "{:>2} {:<16} {:<14} {:>17} {:>19} {:>9} {:>8} {:>9}",
        "#", "joint", "parent", "axis", "limits (rad)", "vel rad/s", "eff N m", "body kg"
    );
    for (i, j) in m.joints.iter().enumerate() {
        let parent = j.parent.map_or(m.base_link, |p| m.joints[p].name);
        println!(
            "{:>2} {:<16} {:<14} [{:+.2} {:+.2} {:+.2}] [{:+.4}, {:+.4}] {:>9.4} {:>8.1} {:>9.4}",
            i,
            j.name,
            parent,
            j.axis[0],
            j.axis[1],
            j.axis[2],
            j.limits.lower,
            j.limits.upper,
            j.limits.velocity,
            j.limits.effort,
            j.inertia.mass
        );
    }
    for leg in &ROBOT.legs {
        println!(
            "{:?} leg: knee '{}', sole frame '{}', sole x [{:+.4}, {:+.4}] y [{:+.4}, {:+.4}] m",
            leg.side,
            m.joints[leg.knee].name,
            m.frames[leg.sole_frame].name,
            leg.sole.x_min,
            leg.sole.x_max,
            leg.sole.y_min,
            leg.sole.y_max
        );
    }
    let held: Vec<String> = ROBOT
        .held
        .iter()
        .map(|h| format!("{}={}", h.name, h.angle))
        .collect();
    println!("held joints: {}", held.join(", "));
    let mut data: Data<NQ, NV> = Data::new(m);
    let base = super::kinematics::standing_base(m)?;
    forward_kinematics(m, &mut data, &base, &nalgebra::SVector::zeros())?;
    center_of_mass(m, &mut data);
    let sole = frame_placement(m, &data, ROBOT.legs[0].sole_frame)?;
    println!("total mass {:.4} kg", data.mass);
    println!(
        "at zero angles with the soles on z = 0: base origin at z = {:.4} m, COM at [{:+.4}, {:+.4}, {:.4}] m (sole z {:+.1e})",
        base.translation.vector.z, data.com.x, data.com.y, data.com.z, sole.translation.vector.z
    );
    Ok(())
}
