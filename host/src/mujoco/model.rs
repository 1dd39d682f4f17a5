//! The MuJoCo model (MJCF), generated from the same URDF and sidecar the
//! controller's model is generated from.
//!
//! [`walkmimic_codegen::describe_files`] gives the parsed, validated
//! description: the 12 leg joints in controller order with their placements,
//! axes, limits (position, velocity, effort) and the merged body inertias
//! (every fixed and every *held* joint of the sidecar is merged into a rigid
//! body at its held angle, exactly as in `walkmimic_core::robot::MODEL`).
//! The URDF is read a second time (with `urdf-rs`) only for the links'
//! collision and visual shapes. The generated MJCF adds what a URDF cannot
//! say:
//!
//! * a free joint on the base (pelvis);
//! * under each foot a box contact geom of the sidecar's sole rectangle
//!   (190 × 95 mm on TORO), [`PhysicsParams::sole_thickness`] thick, its
//!   bottom face in the sole plane; it replaces the URDF collision shapes
//!   of the foot body;
//! * a position servo on each leg joint: torque
//!   `τ = kp (q_cmd − q) − kv q̇`, clamped to the joint's URDF effort limit
//!   (gains: [`ServoGains`], documented defaults in [`PhysicsParams::default`]),
//!   and a reflected rotor inertia ([`PhysicsParams::armature`]);
//! * the held joints (torso, arms, neck) are welded at their held angles,
//!   which is what a perfect holding servo does and what the controller's
//!   model assumes;
//! * a ground plane (`z = 0`) with the friction of
//!   [`PhysicsParams::friction`];
//! * a 6-axis force/torque sensor at each ankle (a site at the origin of
//!   the foot body, i.e. on the ankle axes, axes of the sole frame) and an
//!   IMU at the pelvis (orientation, gyro, accelerometer);
//! * a site at each sole frame origin (where the wrenches are reduced to).
//!
//! Collision filtering: the floor collides with every robot geom; robot
//! geoms do not collide with each other (no self-collision).
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use walkmimic_codegen::Description;
use walkmimic_codegen::analyze::{Inertia, Kind, Placement};

/// PD gains of one servo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoGains {
    /// Stiffness (N m / rad).
    pub kp: f64,
    /// Damping (N m s / rad).
    pub kv: f64,
}

/// Everything about the physics that the URDF and sidecar do not say.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsParams {
    /// Physics time step (s); the control period must be a whole multiple.
    pub timestep: f64,
    /// Servo gains per leg joint slot, hip to ankle in the sidecar's order
    /// (the same for both legs; TORO: hip roll, hip pitch, hip yaw, knee,
    /// ankle roll, ankle pitch).
    pub gains: [ServoGains; 6],
    /// Reflected rotor inertia of every leg joint (kg m²).
    pub armature: f64,
    /// Viscous friction of every leg joint (N m s / rad), besides the servo's
    /// own damping.
    pub joint_damping: f64,
    /// Ground/sole friction: sliding, torsional (m), rolling (m), as
    /// MuJoCo's `friction` attribute.
    pub friction: [f64; 3],
    /// Thickness of the sole contact boxes (m).
    pub sole_thickness: f64,
    /// Contact `solref` (time constant s, damping ratio).
    pub solref: [f64; 2],
    /// Width and height of the offscreen buffer for snapshots (pixels).
    pub offscreen: [u32; 2],
    /// Velocity feed-forward of the servos, a fraction `f` in [0, 1] of
    /// the commanded joint velocity (a drive's velocity offset in cyclic
    /// synchronous position mode): `τ = kp (q_cmd − q) + kv (f q̇_cmd − q̇)`
    /// with `q̇_cmd` the difference of consecutive commands over the
    /// control period. 0 is the plain PD servo above, which lags a moving
    /// command by `kv / kp` = 25 ms; the default is 0.75 (see `default`).
    pub velocity_feedforward: f64,
}

impl Default for PhysicsParams {
    /// The defaults, with their reasons:
    /// * time step 0.5 ms (two physics steps per 1 kHz control tick):
    ///   the stiffest servo on the lightest body (ankle pitch on the 1.4 kg
    ///   foot with its armature) has a natural frequency near 400 rad/s,
    ///   `ω Δt ≈ 0.2`; the servo damping is integrated implicitly
    ///   (`implicitfast`);
    /// * gains from the URDF effort limits: `kp = effort / 0.01 rad` (a
    ///   joint reaches its torque limit 0.57° off its command: stiff position
    ///   control, as TORO's joint position mode), `kv = 0.025 s · kp`. On
    ///   TORO (efforts 176, 100, 100, 165, 50, 165 N m, hip roll to ankle
    ///   pitch) `kp` = 17600, 10000, 10000, 16500, 5000, 16500 N m/rad and
    ///   `kv` = 440, 250, 250, 412.5, 125, 412.5 N m s/rad. The damping is
    ///   sized for the whole-body sway on the ankles (about 54 kg m² about
    ///   the ankle axis, 4 Hz): damping ratio about 0.3. Softer servos
    ///   (`kp` a few thousand, `kv = kp / 100`) leave that mode with a
    ///   damping ratio near 0.06, and the robot rocks heel to toe as soon as
    ///   the balance loop acts. The torque is clamped to the effort limits;
    /// * armature 0.1 kg m² (estimate: the reflected rotor inertia of a
    ///   harmonic-drive joint, rotor ~1e-5 kg m² × gear ratio² 100²);
    /// * joint damping 1 N m s/rad (gear friction, estimate);
    /// * friction 1.0 (rubber sole on a floor), torsional 0.005 m, rolling
    ///   0.0001 m (MuJoCo's defaults for the last two);
    /// * sole boxes 20 mm thick;
    /// * contact solref (0.005 s, 1): stiffer than MuJoCo's default 0.02 s
    ///   (≥ 2 time steps as MuJoCo advises), so the 75 kg robot sinks about
    ///   a millimetre;
    /// * velocity feed-forward 0.85. Single runs of the 14 walks (seven
    ///   inputs, both controllers) are a poor guide: with `K_c` moved by
    ///   0.2 % a different walk falls. Over 98 runs (the 14 with `K_c`
    ///   scaled by 0.99 to 1.01, before `lift_off_wait`) 0 / 0.4 / 0.6 /
    ///   0.75 stood 78 / 87 / 89 / 91. With today's controller every run
    ///   of 0.75, 0.85 and 1.0 stands (182 runs with `K_c` scaled by 0.99
    ///   to 1.01; 108 recordings joined at 0.2 to 1.2 s for 0.85 and 1.0),
    ///   and the sensor ZMP left the support polygon on 112 527 / 105 104 /
    ///   108 634 ticks of the 182 (the 14 defaults: 9 186 / 7 805 / 8 385).
    ///   The feed-forward takes the 25 ms servo lag out of the knees,
    ///   `(1 − f)` of it remaining: the imitation's measured knee μ came
    ///   out 2.8-25.7 / 2.3-18.1 / 0.7-12.9 % above the kinematic plant's
    ///   (dataset-2 walks 1 and 2 the highest; at most 25 % is asked).
    ///   0.85 keeps the sensor ZMP inside best with the knees well within.
    fn default() -> Self {
        let g = |effort: f64| ServoGains {
            kp: effort / 0.01,
            kv: effort / 0.01 * 0.025,
        };
        PhysicsParams {
            timestep: 0.0005,
            gains: [g(176.0), g(100.0), g(100.0), g(165.0), g(50.0), g(165.0)],
            armature: 0.1,
            joint_damping: 1.0,
            friction: [1.0, 0.005, 0.0001],
            sole_thickness: 0.02,
            solref: [0.005, 1.0],
            offscreen: [640, 720],
            velocity_feedforward: crate::joint::DEFAULT_VELOCITY_FEEDFORWARD,
        }
    }
}

/// Why the MuJoCo model could not be made or loaded.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// The URDF/sidecar description failed (codegen's error).
    Description(String),
    /// The URDF differs from the one the controller was built from.
    UrdfMismatch {
        /// The URDF read now.
        path: PathBuf,
        /// Its sha256.
        found: String,
        /// The sha256 stamped into `walkmimic_core::robot`.
        built: String,
    },
    /// A physics parameter is out of range.
    Parameter {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// MuJoCo refused the generated model.
    Compile(String),
    /// An element the model needs is missing after compilation.
    Missing(String),
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::Description(m) => write!(f, "robot description: {m}"),
            ModelError::UrdfMismatch { path, found, built } => write!(
                f,
                "{} (sha256 {found}) is not the URDF walkmimic-core was built from (sha256 {built}): \
                 rebuild, or point WALKMIMIC_ROBOT at the same robot",
                path.display()
            ),
            ModelError::Parameter { name, value } => {
                write!(f, "physics parameter {name} = {value} is out of range")
            }
            ModelError::Compile(m) => write!(f, "MuJoCo could not compile the model: {m}"),
            ModelError::Missing(m) => write!(f, "MuJoCo model: {m} is missing"),
        }
    }
}

impl std::error::Error for ModelError {}

impl PhysicsParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ModelError> {
        let pos = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ModelError::Parameter { name, value })
            }
        };
        let nonneg = |name: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ModelError::Parameter { name, value })
            }
        };
        pos("timestep", self.timestep)?;
        for g in &self.gains {
            pos("gains.kp", g.kp)?;
            nonneg("gains.kv", g.kv)?;
        }
        nonneg("armature", self.armature)?;
        nonneg("joint_damping", self.joint_damping)?;
        pos("friction[0]", self.friction[0])?;
        nonneg("friction[1]", self.friction[1])?;
        nonneg("friction[2]", self.friction[2])?;
        pos("sole_thickness", self.sole_thickness)?;
        pos("solref[0]", self.solref[0])?;
        pos("solref[1]", self.solref[1])?;
        if !(0.0..=1.0).contains(&self.velocity_feedforward) {
            return Err(ModelError::Parameter {
                name: "velocity_feedforward (a fraction in [0, 1])",
                value: self.velocity_feedforward,
            });
        }
        if self.solref[0] < 2.0 * self.timestep {
            return Err(ModelError::Parameter {
                name: "solref[0] (must be at least two time steps)",
                value: self.solref[0],
            });
        }
        Ok(())
    }
}

/// The sidecar the controller's model was generated from: `WALKMIMIC_ROBOT`
/// at build time (relative to the workspace root), default
/// `robots/toro.toml`, as in `core/build.rs`.
pub fn built_sidecar() -> PathBuf {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let chosen =
        PathBuf::from(option_env!("WALKMIMIC_ROBOT").unwrap_or(walkmimic_codegen::DEFAULT_ROBOT));
    if chosen.is_absolute() {
        chosen
    } else {
        workspace.join(chosen)
    }
}

/// Names of the generated elements, for the backend.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelNames {
    /// Base body.
    pub base_body: String,
    /// Leg joints in controller order.
    pub joints: Vec<String>,
    /// Per foot (right, left): the body carrying the sole.
    pub foot_bodies: [String; 2],
    /// Per foot: the sole contact geom.
    pub sole_geoms: [String; 2],
    /// Per foot: the sole-frame site.
    pub sole_sites: [String; 2],
    /// Per foot: the F/T sensor site.
    pub ft_sites: [String; 2],
    /// The floor geom.
    pub floor: String,
}

/// A generated MJCF document.
#[derive(Clone, Debug, PartialEq)]
pub struct Mjcf {
    /// The XML.
    pub xml: String,
    /// Element names.
    pub names: ModelNames,
    /// The URDF it came from.
    pub urdf: PathBuf,
    /// Shapes of the URDF that MuJoCo does not get (meshes), one line each.
    pub notes: Vec<String>,
}

fn quat_wxyz(r: &[[f64; 3]; 3]) -> [f64; 4] {
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    [q.w, q.i, q.j, q.k]
}

fn placement_of(origin: &urdf_rs::Pose) -> Placement {
    let [r, p, y] = origin.rpy.0;
    let m = Rotation3::from_euler_angles(r, p, y);
    let m = m.matrix();
    Placement {
        translation: origin.xyz.0,
        rotation: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
    }
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn fmt4(v: [f64; 4]) -> String {
    format!("{} {} {} {}", v[0], v[1], v[2], v[3])
}

fn pose_attr(p: &Placement) -> String {
    format!(
        "pos=\"{}\" quat=\"{}\"",
        fmt3(p.translation),
        fmt4(quat_wxyz(&p.rotation))
    )
}

fn inertial(i: &Inertia) -> String {
    let t = &i.inertia;
    format!(
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        fmt3(i.com),
        i.mass,
        t[0][0],
        t[1][1],
        t[2][2],
        t[0][1],
        t[0][2],
        t[1][2]
    )
}

/// Geom XML of a URDF shape placed at `body_from_geom`; `None` for a mesh.
fn shape(geometry: &urdf_rs::Geometry, body_from_geom: &Placement, attrs: &str) -> Option<String> {
    let pose = pose_attr(body_from_geom);
    match geometry {
        urdf_rs::Geometry::Box { size } => Some(format!(
            "<geom type=\"box\" size=\"{} {} {}\" {pose} {attrs}/>",
            size.0[0] / 2.0,
            size.0[1] / 2.0,
            size.0[2] / 2.0
        )),
        urdf_rs::Geometry::Cylinder { radius, length } => Some(format!(
            "<geom type=\"cylinder\" size=\"{radius} {}\" {pose} {attrs}/>",
            length / 2.0
        )),
        urdf_rs::Geometry::Capsule { radius, length } => Some(format!(
            "<geom type=\"capsule\" size=\"{radius} {}\" {pose} {attrs}/>",
            length / 2.0
        )),
        urdf_rs::Geometry::Sphere { radius } => Some(format!(
            "<geom type=\"sphere\" size=\"{radius}\" {pose} {attrs}/>"
        )),
        urdf_rs::Geometry::Mesh { .. } => None,
    }
}

/// The body tree being written.
struct Tree<'a> {
    d: &'a Description,
    params: &'a PhysicsParams,
    geoms: &'a [Vec<String>],
    children: &'a [Vec<usize>],
    name_of: &'a dyn Fn(Option<usize>) -> String,
}

impl Tree<'_> {
    /// Writes the body of joint `j` and its subtree, indented `depth` levels.
    fn emit(&self, j: usize, depth: usize, out: &mut String) {
        let joint = &self.d.joints[j];
        let pad = "  ".repeat(depth);
        let _ = writeln!(
            out,
            "{pad}<body name=\"{}\" {}>",
            (self.name_of)(Some(j)),
            pose_attr(&joint.parent_from_joint)
        );
        let range = match joint.kind {
            Kind::Revolute => format!(
                " range=\"{} {}\" limited=\"true\"",
                joint.limits[0], joint.limits[1]
            ),
            Kind::Continuous => " limited=\"false\"".into(),
        };
        let _ = writeln!(
            out,
            "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{range} armature=\"{}\" damping=\"{}\"/>",
            joint.name,
            fmt3(joint.axis),
            self.params.armature,
            self.params.joint_damping
        );
        let _ = writeln!(out, "{pad}  {}", inertial(&joint.inertia));
        for g in &self.geoms[j + 1] {
            let _ = writeln!(out, "{pad}  {g}");
        }
        for &c in &self.children[j + 1] {
            self.emit(c, depth + 1, out);
        }
        let _ = writeln!(out, "{pad}</body>");
    }
}

/// Generates the MJCF of the robot described by `sidecar` (and the URDF it
/// names), checking that the URDF is the one `walkmimic-core` was built
/// from.
pub fn generate(sidecar: &Path, params: &PhysicsParams) -> Result<Mjcf, ModelError> {
    params.validate()?;
    let (_, urdf_path, d) = walkmimic_codegen::describe_files(sidecar, None)
        .map_err(|e| ModelError::Description(e.to_string()))?;
    if d.urdf_sha256 != walkmimic_core::robot::URDF_SHA256 {
        return Err(ModelError::UrdfMismatch {
            path: urdf_path,
            found: d.urdf_sha256,
            built: walkmimic_core::robot::URDF_SHA256.to_string(),
        });
    }
    let robot = urdf_rs::read_file(&urdf_path)
        .map_err(|e| ModelError::Description(format!("{}: {e}", urdf_path.display())))?;
    generate_from(&d, &robot, urdf_path, params)
}

/// [`generate`] from an already parsed description and URDF (no check
/// against the built model).
pub fn generate_from(
    d: &Description,
    robot: &urdf_rs::Robot,
    urdf: PathBuf,
    params: &PhysicsParams,
) -> Result<Mjcf, ModelError> {
    params.validate()?;
    let mut notes = Vec::new();
    let frame_of = |name: &str| d.frames.iter().find(|f| f.name == name);
    // body index (None = base) -> its links, with body_from_link
    let body_name = |b: Option<usize>| -> String {
        match b {
            None => d.base_link.clone(),
            Some(j) => d.joints[j]
                .links
                .first()
                .cloned()
                .unwrap_or_else(|| format!("{}_body", d.joints[j].name)),
        }
    };
    let sole_body: [Option<usize>; 2] = [
        d.frames[d.legs[0].sole_frame].body,
        d.frames[d.legs[1].sole_frame].body,
    ];
    let sides = ["r", "l"];
    let mut names = ModelNames {
        base_body: body_name(None),
        joints: d.joints.iter().map(|j| j.name.clone()).collect(),
        foot_bodies: [body_name(sole_body[0]), body_name(sole_body[1])],
        sole_geoms: ["r_sole_box".into(), "l_sole_box".into()],
        sole_sites: ["r_sole_site".into(), "l_sole_site".into()],
        ft_sites: ["r_ft_site".into(), "l_ft_site".into()],
        floor: "floor".into(),
    };
    // make the generated names unique against the URDF's link names
    for (i, s) in sides.iter().enumerate() {
        if frame_of(&names.sole_sites[i]).is_some() {
            names.sole_sites[i] = format!("{s}_sole_site_wm");
        }
    }

    // geoms of every body
    let mut geoms: Vec<Vec<String>> = vec![Vec::new(); d.joints.len() + 1];
    let slot = |b: Option<usize>| b.map_or(0, |j| j + 1);
    for link in &robot.links {
        let Some(frame) = frame_of(&link.name) else {
            continue;
        };
        let is_sole_body = sole_body.contains(&frame.body);
        for c in &link.collision {
            if is_sole_body {
                continue; // the sole box replaces the foot's collision shapes
            }
            let p = frame.body_from_frame.compose(&placement_of(&c.origin));
            match shape(&c.geometry, &p, "class=\"collision\"") {
                Some(g) => geoms[slot(frame.body)].push(g),
                None => notes.push(format!(
                    "link '{}': a mesh collision shape is left out (MuJoCo gets primitives only)",
                    link.name
                )),
            }
        }
        for v in &link.visual {
            let p = frame.body_from_frame.compose(&placement_of(&v.origin));
            let rgba = v
                .material
                .as_ref()
                .and_then(|m| m.color.as_ref())
                .map(|c| format!(" rgba=\"{}\"", fmt4(c.rgba.0)))
                .unwrap_or_default();
            match shape(&v.geometry, &p, &format!("class=\"visual\"{rgba}")) {
                Some(g) => geoms[slot(frame.body)].push(g),
                None => notes.push(format!(
                    "link '{}': a mesh visual shape is left out",
                    link.name
                )),
            }
        }
    }
    // sole boxes, sole sites, F/T sites
    for (i, leg) in d.legs.iter().enumerate() {
        let sole = &d.frames[leg.sole_frame];
        let [x_min, x_max, y_min, y_max] = leg.sole;
        let t = params.sole_thickness;
        let centre =
            sole.body_from_frame
                .apply([(x_min + x_max) / 2.0, (y_min + y_max) / 2.0, t / 2.0]);
        let rot = quat_wxyz(&sole.body_from_frame.rotation);
        let g = &mut geoms[slot(sole.body)];
        g.push(format!(
            "<geom name=\"{}\" class=\"sole\" type=\"box\" size=\"{} {} {}\" pos=\"{}\" quat=\"{}\"/>",
            names.sole_geoms[i],
            (x_max - x_min) / 2.0,
            (y_max - y_min) / 2.0,
            t / 2.0,
            fmt3(centre),
            fmt4(rot)
        ));
        g.push(format!(
            "<site name=\"{}\" {} size=\"0.01\" rgba=\"1 0.3 0.1 1\"/>",
            names.sole_sites[i],
            pose_attr(&sole.body_from_frame)
        ));
        g.push(format!(
            "<site name=\"{}\" pos=\"0 0 0\" quat=\"{}\" size=\"0.015\" rgba=\"0.1 0.5 1 1\"/>",
            names.ft_sites[i],
            fmt4(rot)
        ));
    }

    // the tree
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); d.joints.len() + 1];
    for (j, joint) in d.joints.iter().enumerate() {
        children[slot(joint.parent)].push(j);
    }
    let tree = Tree {
        d,
        params,
        geoms: &geoms,
        children: &children,
        name_of: &body_name,
    };
    let mut body_xml = String::new();
    for &c in &children[0] {
        tree.emit(c, 3, &mut body_xml);
    }

    // actuators: leg joint slot k of each leg
    let mut actuators = String::new();
    for leg in &d.legs {
        for (k, &j) in leg.joints.iter().enumerate() {
            let joint = &d.joints[j];
            let g = params.gains[k];
            let effort = joint.limits[3];
            let ctrl = match joint.kind {
                Kind::Revolute => format!(
                    " ctrlrange=\"{} {}\" ctrllimited=\"true\"",
                    joint.limits[0], joint.limits[1]
                ),
                Kind::Continuous => String::new(),
            };
            let force = if effort.is_finite() && effort > 0.0 {
                format!(" forcerange=\"{} {effort}\" forcelimited=\"true\"", -effort)
            } else {
                String::new()
            };
            let _ = writeln!(
                actuators,
                "    <position name=\"{}_servo\" joint=\"{}\" kp=\"{}\" kv=\"{}\"{ctrl}{force}/>",
                joint.name, joint.name, g.kp, g.kv
            );
        }
    }
    let mut sensors = String::new();
    for (side, site) in sides.iter().zip(&names.ft_sites) {
        let _ = writeln!(
            sensors,
            "    <force name=\"{side}_ft_force\" site=\"{site}\"/>\n    <torque name=\"{side}_ft_torque\" site=\"{site}\"/>"
        );
    }
    let _ = writeln!(
        sensors,
        "    <framequat name=\"imu_quat\" objtype=\"site\" objname=\"imu\"/>\n    \
         <gyro name=\"imu_gyro\" site=\"imu\"/>\n    <accelerometer name=\"imu_acc\" site=\"imu\"/>"
    );

    let [f0, f1, f2] = params.friction;
    let base_geoms: String = geoms[0].iter().map(|g| format!("      {g}\n")).collect();
    let xml = format!(
        r#"<mujoco model="{name}">
  <!-- generated by walkmimic (host/src/mujoco/model.rs) from {urdf} (sha256 {sha})
       and its sidecar; do not edit -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{ts}" integrator="implicitfast" gravity="0 0 -{g}"/>
  <visual>
    <global offwidth="{ow}" offheight="{oh}"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.97 0.98 1" rgb2="0.78 0.84 0.9" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.68 0.71 0.74" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.05"/>
  </asset>
  <default>
    <default class="collision">
      <geom contype="2" conaffinity="1" group="3" rgba="0.8 0.3 0.3 0.4"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.72 0.74 0.78 1"/>
    </default>
    <default class="sole">
      <geom contype="2" conaffinity="1" group="0" friction="{f0} {f1} {f2}" solref="{sr0} {sr1}" rgba="0.15 0.15 0.18 1"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0.3 -1" directional="true" castshadow="true"/>
    <geom name="{floor}" type="plane" size="0 0 0.05" friction="{f0} {f1} {f2}" solref="{sr0} {sr1}" contype="1" conaffinity="1" material="grid"/>
    <body name="{base}">
      <freejoint name="root"/>
      {base_inertial}
      <site name="imu" pos="0 0 0" size="0.02" rgba="0.1 0.8 0.2 1"/>
{base_geoms}{body_xml}    </body>
  </worldbody>
  <actuator>
{actuators}  </actuator>
  <sensor>
{sensors}  </sensor>
</mujoco>
"#,
        name = d.name,
        urdf = d.urdf_file,
        sha = d.urdf_sha256,
        ts = params.timestep,
        g = walkmimic_core::control::balance::GRAVITY,
        ow = params.offscreen[0],
        oh = params.offscreen[1],
        sr0 = params.solref[0],
        sr1 = params.solref[1],
        floor = names.floor,
        base = names.base_body,
        base_inertial = inertial(&d.base_inertia),
    );
    Ok(Mjcf {
        xml,
        names,
        urdf,
        notes,
    })
}
