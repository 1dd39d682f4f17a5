//! URDF + sidecar -> [`Description`]: validation, and merging of fixed and
//! held joints into rigid bodies.
use crate::CodegenError;
use crate::math::{Mat3, add3, mat_mul, mat_t, mat_vec, rot_axis_angle, rot_rpy};
use crate::sidecar::{HUMAN_DOFS, Sidecar, SoleSpec};
use std::collections::HashMap;

/// A rigid transform `a_from_b` (as in `walkmimic_core::model::Placement`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Origin of `b` in `a`.
    pub translation: [f64; 3],
    /// Rotation, row-major.
    pub rotation: Mat3,
}

impl Placement {
    /// Identity.
    pub const IDENTITY: Placement = Placement {
        translation: [0.0; 3],
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// `self * other`.
    pub fn compose(&self, other: &Placement) -> Placement {
        Placement {
            translation: add3(self.translation, mat_vec(&self.rotation, other.translation)),
            rotation: mat_mul(&self.rotation, &other.rotation),
        }
    }

    /// Maps a point of `b` into `a`.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        add3(self.translation, mat_vec(&self.rotation, p))
    }
}

/// Spatial inertia in a body frame: mass, COM, rotational inertia about the
/// COM as a full symmetric matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// kg.
    pub mass: f64,
    /// COM in the body frame.
    pub com: [f64; 3],
    /// Inertia about the COM, body axes.
    pub inertia: Mat3,
}

impl Inertia {
    /// Zero inertia.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };

    /// This inertia expressed in frame `a`, given `a_from_b` with `self` in `b`.
    pub fn transformed(&self, a_from_b: &Placement) -> Inertia {
        let r = &a_from_b.rotation;
        Inertia {
            mass: self.mass,
            com: a_from_b.apply(self.com),
            inertia: mat_mul(&mat_mul(r, &self.inertia), &mat_t(r)),
        }
    }

    /// The combined inertia of two bodies expressed in the same frame.
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertia::ZERO;
        }
        let mut com = [0.0; 3];
        for (k, c) in com.iter_mut().enumerate() {
            *c = (self.mass * self.com[k] + other.mass * other.com[k]) / m;
        }
        let mut inertia = [[0.0; 3]; 3];
        for part in [self, other] {
            let d = [
                part.com[0] - com[0],
                part.com[1] - com[1],
                part.com[2] - com[2],
            ];
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for i in 0..3 {
                for j in 0..3 {
                    let delta = if i == j { dd } else { 0.0 };
                    inertia[i][j] += part.inertia[i][j] + part.mass * (delta - d[i] * d[j]);
                }
            }
        }
        Inertia {
            mass: m,
            com,
            inertia,
        }
    }
}

/// Kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Revolute with limits.
    Revolute,
    /// Continuous (no position limits).
    Continuous,
}

/// One moving joint and the body it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingJoint {
    /// URDF name.
    pub name: String,
    /// Kind.
    pub kind: Kind,
    /// Parent body (`None` = base).
    pub parent: Option<usize>,
    /// Joint frame in the parent body frame.
    pub parent_from_joint: Placement,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// lower, upper, velocity, effort.
    pub limits: [f64; 4],
    /// Inertia of the carried body (all links merged into it), body frame.
    pub inertia: Inertia,
    /// URDF links merged into this body.
    pub links: Vec<String>,
}

/// A named frame (one per URDF link).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Link name.
    pub name: String,
    /// Body (`None` = base).
    pub body: Option<usize>,
    /// Frame placement in the body.
    pub body_from_frame: Placement,
}

/// One leg of the description.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Joint indices, hip to ankle.
    pub joints: [usize; 6],
    /// Knee joint index.
    pub knee: usize,
    /// Sole frame index.
    pub sole_frame: usize,
    /// Sole rectangle.
    pub sole: [f64; 4],
}

/// How one leg joint follows a human joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapping {
    /// Index into [`HUMAN_DOFS`].
    pub human: usize,
    /// ±1.
    pub sign: f64,
    /// rad.
    pub offset: f64,
}

/// Everything the generator knows about a robot, after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// Robot name.
    pub name: String,
    /// Hex sha256 of the URDF bytes.
    pub urdf_sha256: String,
    /// URDF file name (no directories), for the stamp.
    pub urdf_file: String,
    /// Root link (base body).
    pub base_link: String,
    /// Base body inertia.
    pub base_inertia: Inertia,
    /// Links merged into the base.
    pub base_links: Vec<String>,
    /// Moving joints in controller order.
    pub joints: Vec<MovingJoint>,
    /// All frames, in URDF link order.
    pub frames: Vec<Frame>,
    /// Right, left.
    pub legs: [Leg; 2],
    /// Per joint.
    pub human_map: Vec<Mapping>,
    /// Held joints with angles, in URDF joint order.
    pub held: Vec<(String, f64)>,
    /// Index of the base link frame.
    pub base_frame: usize,
}

impl Description {
    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        self.joints
            .iter()
            .fold(self.base_inertia.mass, |m, j| m + j.inertia.mass)
    }
}

fn finite3(v: &[f64; 3], element: impl Fn() -> String) -> Result<(), CodegenError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(CodegenError::NotFinite {
            element: element(),
            value: format!("{} {} {}", v[0], v[1], v[2]),
        })
    }
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, CodegenError> {
    let i = &link.inertial;
    let elem = || format!("link '{}' <inertial>", link.name);
    finite3(&i.origin.xyz.0, elem)?;
    finite3(&i.origin.rpy.0, elem)?;
    let t = &i.inertia;
    let vals = [i.mass.value, t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz];
    if let Some(bad) = vals.iter().find(|x| !x.is_finite()) {
        return Err(CodegenError::NotFinite {
            element: elem(),
            value: bad.to_string(),
        });
    }
    if i.mass.value < 0.0 {
        return Err(CodegenError::Invalid {
            element: elem(),
            message: format!("negative mass {}", i.mass.value),
        });
    }
    let local = Inertia {
        mass: i.mass.value,
        com: [0.0; 3],
        inertia: [
            [t.ixx, t.ixy, t.ixz],
            [t.ixy, t.iyy, t.iyz],
            [t.ixz, t.iyz, t.izz],
        ],
    };
    let link_from_inertial = Placement {
        translation: i.origin.xyz.0,
        rotation: rot_rpy(i.origin.rpy.0),
    };
    Ok(local.transformed(&link_from_inertial))
}

/// Validates `robot` against `sidecar` and builds the description.
pub fn describe(
    robot: &urdf_rs::Robot,
    sidecar: &Sidecar,
    urdf_sha256: String,
    urdf_file: String,
) -> Result<Description, CodegenError> {
    // --- links and joints: unique names, existing links, one tree ---
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(CodegenError::Invalid {
                element: format!("link '{}'", l.name),
                message: "defined twice".into(),
            });
        }
    }
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ji).is_some() {
            return Err(CodegenError::Invalid {
                element: format!("joint '{}'", j.name),
                message: "defined twice".into(),
            });
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_index.contains_key(link.as_str()) {
                return Err(CodegenError::MissingLink {
                    joint: j.name.clone(),
                    role,
                    link: link.clone(),
                });
            }
        }
        let child = link_index[j.child.link.as_str()];
        if let Some(other) = parent_joint[child] {
            return Err(CodegenError::NotATree {
                link: j.child.link.clone(),
                message: format!(
                    "it is the child of two joints, '{}' and '{}' (a closed loop)",
                    robot.joints[other].name, j.name
                ),
            });
        }
        parent_joint[child] = Some(ji);
        let elem = || format!("joint '{}' <origin>", j.name);
        finite3(&j.origin.xyz.0, elem)?;
        finite3(&j.origin.rpy.0, elem)?;
        finite3(&j.axis.xyz.0, || format!("joint '{}' <axis>", j.name))?;
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(CodegenError::NotATree {
                link: robot
                    .links
                    .first()
                    .map(|l| l.name.clone())
                    .unwrap_or_default(),
                message: "every link has a parent joint: the joints form a loop".into(),
            });
        }
        many => {
            return Err(CodegenError::NotATree {
                link: robot.links[many[1]].name.clone(),
                message: format!(
                    "more than one root link ('{}' and '{}'): the URDF is not one tree",
                    robot.links[many[0]].name, robot.links[many[1]].name
                ),
            });
        }
    };
    // children lists; reachability from the root (a loop detached from the
    // root leaves its links unreachable)
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        children[link_index[j.parent.link.as_str()]].push(ji);
    }
    let mut order = Vec::new(); // links in depth-first order from root
    let mut stack = vec![root];
    let mut seen = vec![false; robot.links.len()];
    while let Some(l) = stack.pop() {
        if seen[l] {
            continue;
        }
        seen[l] = true;
        order.push(l);
        for &ji in children[l].iter().rev() {
            stack.push(link_index[robot.joints[ji].child.link.as_str()]);
        }
    }
    if let Some(l) = (0..robot.links.len()).find(|&l| !seen[l]) {
        return Err(CodegenError::NotATree {
            link: robot.links[l].name.clone(),
            message: "not reachable from the root link: its joints form a closed loop".into(),
        });
    }

    // --- classify joints ---
    let sides = [&sidecar.legs.right, &sidecar.legs.left];
    let mut leg_slot: HashMap<&str, usize> = HashMap::new();
    for (s, leg) in sides.iter().enumerate() {
        if leg.joints.len() != 6 {
            return Err(CodegenError::Sidecar {
                key: "legs".into(),
                message: format!(
                    "the {} leg lists {} joints; a leg has exactly 6",
                    ["right", "left"][s],
                    leg.joints.len()
                ),
            });
        }
        for (k, name) in leg.joints.iter().enumerate() {
            if leg_slot.insert(name.as_str(), 6 * s + k).is_some() {
                return Err(CodegenError::Sidecar {
                    key: "legs".into(),
                    message: format!("joint '{name}' is listed twice"),
                });
            }
        }
    }
    for name in leg_slot
        .keys()
        .copied()
        .chain(sidecar.held.keys().map(|s| s.as_str()))
    {
        if !joint_names.contains_key(name) {
            return Err(CodegenError::Sidecar {
                key: "legs/held".into(),
                message: format!("joint '{name}' is not in the URDF"),
            });
        }
    }
    for (name, angle) in &sidecar.held {
        if leg_slot.contains_key(name.as_str()) {
            return Err(CodegenError::Sidecar {
                key: "held".into(),
                message: format!("joint '{name}' is both a leg joint and held"),
            });
        }
        if !angle.is_finite() {
            return Err(CodegenError::Sidecar {
                key: "held".into(),
                message: format!("held angle of '{name}' is {angle}"),
            });
        }
    }

    // --- walk the tree, merging links into bodies ---
    // per link: (body, body_from_link)
    let mut link_body: Vec<Option<(Option<usize>, Placement)>> = vec![None; robot.links.len()];
    link_body[root] = Some((None, Placement::IDENTITY));
    let mut moving: Vec<Option<MovingJoint>> = vec![None; 12];
    let mut held = Vec::new();
    for &l in &order {
        let (body, body_from_link) = link_body[l].expect("parents are visited first");
        for &ji in &children[l] {
            let j = &robot.joints[ji];
            let child = link_index[j.child.link.as_str()];
            let origin = Placement {
                translation: j.origin.xyz.0,
                rotation: rot_rpy(j.origin.rpy.0),
            };
            let body_from_origin = body_from_link.compose(&origin);
            use urdf_rs::JointType as T;
            let axis = || -> Result<[f64; 3], CodegenError> {
                let a = j.axis.xyz.0;
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if n < 1e-9 {
                    return Err(CodegenError::Invalid {
                        element: format!("joint '{}' <axis>", j.name),
                        message: "zero axis".into(),
                    });
                }
                Ok([a[0] / n, a[1] / n, a[2] / n])
            };
            let unsupported = |what: &str| CodegenError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: what.to_string(),
            };
            match j.joint_type {
                T::Fixed => {
                    link_body[child] = Some((body, body_from_origin));
                }
                T::Revolute | T::Continuous => {
                    if let Some(&slot) = leg_slot.get(j.name.as_str()) {
                        if j.mimic.is_some() {
                            return Err(unsupported("mimic (a leg joint must move on its own)"));
                        }
                        let kind = if j.joint_type == T::Continuous {
                            Kind::Continuous
                        } else {
                            Kind::Revolute
                        };
                        let lim = &j.limit;
                        let (lower, upper) = match kind {
                            Kind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                            Kind::Revolute => (lim.lower, lim.upper),
                        };
                        if kind == Kind::Revolute
                            && !(lower.is_finite() && upper.is_finite() && lower <= upper)
                        {
                            return Err(CodegenError::Invalid {
                                element: format!("joint '{}' <limit>", j.name),
                                message: format!("position limits [{lower}, {upper}]"),
                            });
                        }
                        if !(lim.velocity.is_finite() && lim.velocity > 0.0) {
                            return Err(CodegenError::Invalid {
                                element: format!("joint '{}' <limit>", j.name),
                                message: format!(
                                    "velocity limit {} (a leg joint needs a positive one)",
                                    lim.velocity
                                ),
                            });
                        }
                        if !(lim.effort.is_finite() && lim.effort >= 0.0) {
                            return Err(CodegenError::Invalid {
                                element: format!("joint '{}' <limit>", j.name),
                                message: format!("effort limit {}", lim.effort),
                            });
                        }
                        moving[slot] = Some(MovingJoint {
                            name: j.name.clone(),
                            kind,
                            parent: body,
                            parent_from_joint: body_from_origin,
                            axis: axis()?,
                            limits: [lower, upper, lim.velocity, lim.effort],
                            inertia: Inertia::ZERO,
                            links: Vec::new(),
                        });
                        link_body[child] = Some((Some(slot), Placement::IDENTITY));
                    } else if let Some(&angle) = sidecar.held.get(&j.name) {
                        let q = Placement {
                            translation: [0.0; 3],
                            rotation: rot_axis_angle(axis()?, angle),
                        };
                        link_body[child] = Some((body, body_from_origin.compose(&q)));
                        held.push((j.name.clone(), angle));
                    } else {
                        return Err(CodegenError::Sidecar {
                            key: "held".into(),
                            message: format!(
                                "joint '{}' moves but is neither a leg joint nor held: \
                                 list it under [held] with the angle to hold it at",
                                j.name
                            ),
                        });
                    }
                }
                T::Prismatic => return Err(unsupported("prismatic")),
                T::Floating => return Err(unsupported("floating")),
                T::Planar => return Err(unsupported("planar")),
                T::Spherical => return Err(unsupported("spherical")),
            }
        }
    }
    let mut joints: Vec<MovingJoint> = Vec::with_capacity(12);
    for (slot, m) in moving.into_iter().enumerate() {
        let m = m.expect("every leg joint was checked to exist and is reached from the root");
        if let Some(p) = m.parent
            && p >= slot
        {
            return Err(CodegenError::Sidecar {
                key: "legs".into(),
                message: format!(
                    "joint '{}' is listed before its parent joint '{}': list each leg hip to ankle",
                    m.name,
                    joints
                        .get(p)
                        .map(|j: &MovingJoint| j.name.as_str())
                        .unwrap_or("?")
                ),
            });
        }
        joints.push(m);
    }

    // --- inertias and frames ---
    let mut base_inertia = Inertia::ZERO;
    let mut base_links = Vec::new();
    let mut frames = Vec::new();
    for (li, link) in robot.links.iter().enumerate() {
        let (body, body_from_link) = link_body[li].expect("all links are reachable");
        let inertia = link_inertia(link)?.transformed(&body_from_link);
        match body {
            None => {
                base_inertia = base_inertia.combined(&inertia);
                base_links.push(link.name.clone());
            }
            Some(b) => {
                joints[b].inertia = joints[b].inertia.combined(&inertia);
                joints[b].links.push(link.name.clone());
            }
        }
        frames.push(Frame {
            name: link.name.clone(),
            body,
            body_from_frame: body_from_link,
        });
    }
    for j in &joints {
        if j.inertia.mass <= 0.0 {
            return Err(CodegenError::MissingInertia {
                joint: j.name.clone(),
                links: j.links.join(", "),
            });
        }
    }

    // --- legs, human map ---
    let frame_index = |name: &str| frames.iter().position(|f: &Frame| f.name == name);
    let mut legs = Vec::new();
    for (s, spec) in sides.iter().enumerate() {
        let side = ["right", "left"][s];
        let knee = leg_slot
            .get(spec.knee.as_str())
            .copied()
            .filter(|k| k / 6 == s)
            .ok_or_else(|| CodegenError::Sidecar {
                key: format!("legs.{side}.knee"),
                message: format!("'{}' is not one of the {side} leg's joints", spec.knee),
            })?;
        let sole_frame = frame_index(&spec.sole_frame).ok_or_else(|| CodegenError::Sidecar {
            key: format!("legs.{side}.sole_frame"),
            message: format!("'{}' is not a URDF link", spec.sole_frame),
        })?;
        let SoleSpec {
            x_min,
            x_max,
            y_min,
            y_max,
        } = spec.sole;
        let sole = [x_min, x_max, y_min, y_max];
        if !(sole.iter().all(|v| v.is_finite()) && x_min < x_max && y_min < y_max) {
            return Err(CodegenError::Sidecar {
                key: format!("legs.{side}.sole"),
                message: format!("not a rectangle: {sole:?}"),
            });
        }
        let mut js = [0; 6];
        for (k, slot) in js.iter_mut().enumerate() {
            *slot = 6 * s + k;
        }
        legs.push(Leg {
            joints: js,
            knee,
            sole_frame,
            sole,
        });
    }
    let mut human_map = Vec::new();
    for j in &joints {
        let e = sidecar
            .human_map
            .get(&j.name)
            .ok_or_else(|| CodegenError::Sidecar {
                key: "human_map".into(),
                message: format!("leg joint '{}' has no entry", j.name),
            })?;
        let human = HUMAN_DOFS
            .iter()
            .position(|(n, _)| *n == e.human)
            .ok_or_else(|| CodegenError::Sidecar {
                key: format!("human_map.{}", j.name),
                message: format!(
                    "unknown human DoF '{}' (one of: {})",
                    e.human,
                    HUMAN_DOFS.map(|d| d.0).join(", ")
                ),
            })?;
        if !(e.sign == 1.0 || e.sign == -1.0) || !e.offset.is_finite() {
            return Err(CodegenError::Sidecar {
                key: format!("human_map.{}", j.name),
                message: format!(
                    "sign must be 1 or -1 and offset finite, got {} and {}",
                    e.sign, e.offset
                ),
            });
        }
        human_map.push(Mapping {
            human,
            sign: e.sign,
            offset: e.offset,
        });
    }
    if let Some(k) = sidecar
        .human_map
        .keys()
        .find(|k| !leg_slot.contains_key(k.as_str()))
    {
        return Err(CodegenError::Sidecar {
            key: "human_map".into(),
            message: format!("'{k}' is not a leg joint"),
        });
    }
    let base_link = robot.links[root].name.clone();
    Ok(Description {
        name: sidecar.name.clone(),
        urdf_sha256,
        urdf_file,
        base_frame: frame_index(&base_link).expect("root is a link"),
        base_link,
        base_inertia,
        base_links,
        joints,
        frames,
        legs: [legs[0].clone(), legs[1].clone()],
        human_map,
        held,
    })
}
