//! The optional `[ethercat]` section of a robot sidecar: parsed and checked
//! by `walkmimic_codegen::Sidecar` (every leg joint exactly once, distinct
//! ring positions, counts per radian positive, direction ±1), and turned
//! into `walkmimic_core::cia402::JointScaling`s.
use std::fmt::Write;
use std::path::Path;
use walkmimic_codegen::Sidecar;
use walkmimic_core::cia402::JointScaling;

fn toro_with(section: &str) -> Result<Sidecar, String> {
    let base = std::fs::read_to_string(walkmimic_tests::workspace_root().join("robots/toro.toml"))
        .unwrap();
    Sidecar::parse(
        &format!("{base}\n{section}"),
        Path::new("toro+ethercat.toml"),
    )
    .map_err(|e| e.to_string())
}

fn leg_joints(s: &Sidecar) -> Vec<String> {
    s.legs
        .right
        .joints
        .iter()
        .chain(&s.legs.left.joints)
        .cloned()
        .collect()
}

fn section(skip: Option<usize>, edit: impl Fn(usize, &mut String)) -> String {
    let s = toro_with("").unwrap();
    let mut t = String::from("[ethercat]\nfault_resets = 1\n");
    for (k, j) in leg_joints(&s).iter().enumerate() {
        if Some(k) == skip {
            continue;
        }
        let mut line = format!(
            "{j} = {{ position = {k}, vendor_id = 0x6a5, product_code = 0x201, counts_per_rad = {}, offset = {}, direction = {} }}",
            83443.0 + k as f64,
            -1000 * k as i32,
            if k % 2 == 0 { 1 } else { -1 }
        );
        edit(k, &mut line);
        writeln!(t, "[ethercat.joints]").ok();
        t.push_str(&line);
        t.push('\n');
    }
    // one table header is enough; TOML forbids repeating it
    let mut seen = false;
    t.lines()
        .filter(|l| {
            if *l == "[ethercat.joints]" {
                let keep = !seen;
                seen = true;
                keep
            } else {
                true
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_complete_section_parses_and_gives_the_scalings() {
    let s = toro_with(&section(None, |_, _| {})).unwrap();
    let e = s.ethercat.as_ref().expect("section");
    assert_eq!(e.fault_resets, 1);
    for (k, j) in leg_joints(&s).iter().enumerate() {
        let d = &e.joints[j];
        assert_eq!(d.position as usize, k);
        assert_eq!((d.vendor_id, d.product_code), (0x6a5, 0x201));
        let sc = JointScaling::new(d.counts_per_rad, d.offset, d.direction).unwrap();
        assert_eq!(sc.to_counts(0.0).unwrap(), d.offset);
        let q = 0.25;
        assert!((sc.to_rad(sc.to_counts(q).unwrap()) - q).abs() < 1e-5);
        let c = sc.to_counts(q).unwrap() - d.offset;
        assert_eq!(c.signum(), i32::from(d.direction));
    }
    // the velocity offset's fraction: the host's default unless given
    assert_eq!(e.velocity_feedforward, None);
    let with = |f: &str| {
        toro_with(&section(None, |_, _| {}).replace(
            "fault_resets = 1",
            &format!("fault_resets = 1\nvelocity_feedforward = {f}"),
        ))
    };
    let half = with("0.5").unwrap();
    assert_eq!(half.ethercat.unwrap().velocity_feedforward, Some(0.5));
    for bad in ["1.5", "-0.1", "nan"] {
        let e = with(bad).unwrap_err();
        assert!(
            e.contains("ethercat.velocity_feedforward") && e.contains("[0, 1]"),
            "{bad}: {e}"
        );
    }
    // without the section nothing changes
    assert!(toro_with("").unwrap().ethercat.is_none());
}

#[test]
fn bad_sections_are_errors_naming_the_joint() {
    let missing = toro_with(&section(Some(3), |_, _| {})).unwrap_err();
    assert!(
        missing.contains("r_knee") && missing.contains("no drive"),
        "{missing}"
    );
    let dup = toro_with(&section(None, |k, l| {
        if k == 5 {
            *l = l.replace("position = 5", "position = 4");
        }
    }))
    .unwrap_err();
    assert!(dup.contains("ring position 4"), "{dup}");
    let cpr = toro_with(&section(None, |k, l| {
        if k == 2 {
            *l = l.replace("counts_per_rad = 83445", "counts_per_rad = -1");
        }
    }))
    .unwrap_err();
    assert!(
        cpr.contains("r_hip_yaw") && cpr.contains("counts_per_rad"),
        "{cpr}"
    );
    let dir = toro_with(&section(None, |k, l| {
        if k == 0 {
            *l = l.replace("direction = 1", "direction = 2");
        }
    }))
    .unwrap_err();
    assert!(dir.contains("direction = 2"), "{dir}");
    let unknown = toro_with(&section(None, |k, l| {
        if k == 0 {
            *l = l.replace("offset", "ofset");
        }
    }))
    .unwrap_err();
    assert!(unknown.contains("ofset"), "{unknown}");
    let extra = toro_with(&format!(
        "{}\ntorso_yaw = {{ position = 40, vendor_id = 1, product_code = 1, counts_per_rad = 1.0 }}",
        section(None, |_, _| {})
    ))
    .unwrap_err();
    assert!(
        extra.contains("torso_yaw") && extra.contains("not a leg joint"),
        "{extra}"
    );
}
