//! [`Description`] -> plain Rust source using the types of
//! `walkmimic_core::model` (which the including module must bring into
//! scope: `use walkmimic_core::model::*;` or `use crate::model::*;`).
use crate::analyze::{Description, Inertia, Kind, Placement};
use crate::sidecar::HUMAN_DOFS;
use std::collections::HashSet;
use std::fmt::Write;

/// A float as a Rust literal that reads back to the same value.
fn f(x: f64) -> String {
    if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        // `+ 0.0` turns -0.0 into 0.0; Debug prints the shortest round-trip form.
        format!("{:?}", x + 0.0)
    }
}

fn v3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", f(v[0]), f(v[1]), f(v[2]))
}

fn placement(p: &Placement, indent: &str) -> String {
    let r = &p.rotation;
    format!(
        "Placement {{\n{indent}    translation: {},\n{indent}    rotation: [\n{indent}        {},\n{indent}        {},\n{indent}        {},\n{indent}    ],\n{indent}}}",
        v3(p.translation),
        v3(r[0]),
        v3(r[1]),
        v3(r[2]),
    )
}

fn inertia(i: &Inertia, indent: &str) -> String {
    let m = &i.inertia;
    format!(
        "Inertia {{\n{indent}    mass: {},\n{indent}    com: {},\n{indent}    inertia: [{}, {}, {}, {}, {}, {}],\n{indent}}}",
        f(i.mass),
        v3(i.com),
        f(m[0][0]),
        f(m[1][1]),
        f(m[2][2]),
        f(m[0][1]),
        f(m[0][2]),
        f(m[1][2]),
    )
}

fn body(b: Option<usize>) -> String {
    match b {
        None => "None".into(),
        Some(i) => format!("Some({i})"),
    }
}

/// `r_hip-roll.1` -> `R_HIP_ROLL_1`, unique within `used`.
fn const_name(name: &str, used: &mut HashSet<String>) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    let mut candidate = s.clone();
    let mut k = 2;
    while !used.insert(candidate.clone()) {
        candidate = format!("{s}_{k}");
        k += 1;
    }
    candidate
}

/// Escapes a name for a Rust string literal.
fn lit(s: &str) -> String {
    format!("{s:?}")
}

/// Emits the generated module source for `d`. `sidecar_file` is only named
/// in the header.
pub fn emit(d: &Description, sidecar_file: &str) -> String {
    let mut o = String::new();
    let nq = d.joints.len();
    let w = &mut o;
    // Writing into a String cannot fail; `let _ =` keeps clippy quiet.
    let _ = writeln!(w, "// generated, do not edit");
    let _ = writeln!(
        w,
        "// walkmimic-codegen {} from sidecar {} and URDF {}",
        env!("CARGO_PKG_VERSION"),
        sidecar_file,
        d.urdf_file
    );
    let _ = writeln!(w, "// urdf sha256: {}", d.urdf_sha256);
    let _ = writeln!(w);
    let _ = writeln!(w, "/// Robot name (from the sidecar).");
    let _ = writeln!(w, "pub const NAME: &str = {};", lit(&d.name));
    let _ = writeln!(w, "/// sha256 of the URDF this source was generated from.");
    let _ = writeln!(w, "pub const URDF_SHA256: &str = {};", lit(&d.urdf_sha256));
    let _ = writeln!(w, "/// Number of moving (controlled leg) joints.");
    let _ = writeln!(w, "pub const NQ: usize = {nq};");
    let _ = writeln!(
        w,
        "/// Number of velocity coordinates: 6 for the floating base, then the joints."
    );
    let _ = writeln!(w, "pub const NV: usize = {};", nq + 6);
    let _ = writeln!(w, "/// Number of named frames.");
    let _ = writeln!(w, "pub const NF: usize = {};", d.frames.len());
    let _ = writeln!(w, "/// Total mass (kg).");
    let _ = writeln!(w, "pub const TOTAL_MASS: f64 = {};", f(d.total_mass()));
    let _ = writeln!(w);

    let _ = writeln!(w, "/// Every named frame (one per URDF link).");
    let _ = writeln!(w, "pub static FRAMES: [Frame; NF] = [");
    for fr in &d.frames {
        let _ = writeln!(w, "    Frame {{");
        let _ = writeln!(w, "        name: {},", lit(&fr.name));
        let _ = writeln!(w, "        body: {},", body(fr.body));
        let _ = writeln!(
            w,
            "        body_from_frame: {},",
            placement(&fr.body_from_frame, "        ")
        );
        let _ = writeln!(w, "    }},");
    }
    let _ = writeln!(w, "];");
    let _ = writeln!(w);

    let _ = writeln!(w, "/// The kinematic and inertial model.");
    let _ = writeln!(w, "pub static MODEL: Model<NQ> = Model {{");
    let _ = writeln!(w, "    name: NAME,");
    let _ = writeln!(w, "    urdf_sha256: URDF_SHA256,");
    let _ = writeln!(w, "    base_link: {},", lit(&d.base_link));
    let _ = writeln!(w, "    // base body: {}", d.base_links.join(", "));
    let _ = writeln!(w, "    base_inertia: {},", inertia(&d.base_inertia, "    "));
    let _ = writeln!(w, "    joints: [");
    for j in &d.joints {
        let _ = writeln!(w, "        // body: {}", j.links.join(", "));
        let _ = writeln!(w, "        Joint {{");
        let _ = writeln!(w, "            name: {},", lit(&j.name));
        let kind = match j.kind {
            Kind::Revolute => "Revolute",
            Kind::Continuous => "Continuous",
        };
        let _ = writeln!(w, "            kind: JointKind::{kind},");
        let _ = writeln!(w, "            parent: {},", body(j.parent));
        let _ = writeln!(
            w,
            "            parent_from_joint: {},",
            placement(&j.parent_from_joint, "            ")
        );
        let _ = writeln!(w, "            axis: {},", v3(j.axis));
        let [lo, hi, vel, eff] = j.limits;
        let _ = writeln!(
            w,
            "            limits: JointLimits {{\n                lower: {},\n                upper: {},\n                velocity: {},\n                effort: {},\n            }},",
            f(lo),
            f(hi),
            f(vel),
            f(eff)
        );
        let _ = writeln!(
            w,
            "            inertia: {},",
            inertia(&j.inertia, "            ")
        );
        let _ = writeln!(w, "        }},");
    }
    let _ = writeln!(w, "    ],");
    let _ = writeln!(w, "    frames: &FRAMES,");
    let _ = writeln!(w, "}};");
    let _ = writeln!(w);

    let _ = writeln!(
        w,
        "/// Joints held fixed (merged into their parent body), with their angles."
    );
    let _ = writeln!(w, "pub static HELD: [HeldJoint; {}] = [", d.held.len());
    for (name, angle) in &d.held {
        let _ = writeln!(
            w,
            "    HeldJoint {{\n        name: {},\n        angle: {},\n    }},",
            lit(name),
            f(*angle)
        );
    }
    let _ = writeln!(w, "];");
    let _ = writeln!(w);

    let _ = writeln!(
        w,
        "/// What the controller knows beyond the URDF (from the sidecar)."
    );
    let _ = writeln!(w, "pub static ROBOT: RobotInfo<NQ> = RobotInfo {{");
    let _ = writeln!(w, "    legs: [");
    for (s, leg) in d.legs.iter().enumerate() {
        let side = ["Right", "Left"][s];
        let js: Vec<String> = leg.joints.iter().map(|j| j.to_string()).collect();
        let _ = writeln!(
            w,
            "        Leg {{\n            side: Side::{side},\n            joints: [{}],\n            knee: {},\n            sole_frame: {},\n            sole: SoleRect {{\n                x_min: {},\n                x_max: {},\n                y_min: {},\n                y_max: {},\n            }},\n        }},",
            js.join(", "),
            leg.knee,
            leg.sole_frame,
            f(leg.sole[0]),
            f(leg.sole[1]),
            f(leg.sole[2]),
            f(leg.sole[3]),
        );
    }
    let _ = writeln!(w, "    ],");
    let _ = writeln!(w, "    human_map: [");
    for (j, m) in d.joints.iter().zip(&d.human_map) {
        let _ = writeln!(
            w,
            "        // {}\n        HumanMapping {{\n            human: HumanDof::{},\n            sign: {},\n            offset: {},\n        }},",
            j.name,
            HUMAN_DOFS[m.human].1,
            f(m.sign),
            f(m.offset)
        );
    }
    let _ = writeln!(w, "    ],");
    let _ = writeln!(w, "    held: &HELD,");
    let _ = writeln!(w, "    base_frame: {},", d.base_frame);
    let _ = writeln!(w, "}};");
    let _ = writeln!(w);

    let _ = writeln!(w, "/// Joint indices (controller order) by name.");
    let _ = writeln!(w, "pub mod joints {{");
    let mut used = HashSet::new();
    for (i, j) in d.joints.iter().enumerate() {
        let _ = writeln!(w, "    /// `{}`", j.name);
        let _ = writeln!(
            w,
            "    pub const {}: usize = {i};",
            const_name(&j.name, &mut used)
        );
    }
    let _ = writeln!(w, "}}");
    let _ = writeln!(w);
    let _ = writeln!(w, "/// Frame indices by name.");
    let _ = writeln!(w, "pub mod frames {{");
    let mut used = HashSet::new();
    for (i, fr) in d.frames.iter().enumerate() {
        let _ = writeln!(w, "    /// `{}`", fr.name);
        let _ = writeln!(
            w,
            "    pub const {}: usize = {i};",
            const_name(&fr.name, &mut used)
        );
    }
    let _ = writeln!(w, "}}");
    o
}
