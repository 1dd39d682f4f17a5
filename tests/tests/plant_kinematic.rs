//! The kinematic plant: exact joint integration, base hanging from the
//! support foot, and the multibody ZMP against the LIPM formula.
use walkmimic::joint::JointInterface;
use walkmimic::plant::{KinematicPlant, PlantNoise};
use walkmimic_core::control::pose::standing_pose;

#[test]
fn standing_still_zmp_is_under_the_com() {
    let (base, q) = standing_pose(0.95).unwrap();
    let mut p = KinematicPlant::new(base, q, 0.001, PlantNoise::default()).unwrap();
    for _ in 0..100 {
        p.write(&q).unwrap();
    }
    let s = p.read().unwrap();
    let zmp = s.zmp.unwrap();
    let c = p.data().com;
    assert!(
        (zmp[0] - c.x).abs() < 1e-9 && (zmp[1] - c.y).abs() < 1e-9,
        "zmp {zmp:?} com {c:?}"
    );
    assert_eq!(s.q, q);
}

#[test]
fn a_run_tail_out_of_range_is_refused_by_name() {
    use walkmimic::sim::{SimError, SimOptions, run_in_thread, simulate};
    use walkmimic_core::control::imitation::Mode;
    let rec = walkmimic::builtin::generate(&Default::default()).expect("built-in human");
    for tail in [-0.5, f64::NAN] {
        let options = SimOptions {
            tail,
            ..SimOptions::new(Mode::Imitation)
        };
        let rec = rec.clone();
        match run_in_thread(move || simulate(&rec, &options).err()) {
            Some(SimError::BadOption {
                name: "tail",
                value,
            }) => {
                assert!(value.is_nan() || value == tail)
            }
            other => panic!("tail {tail}: {other:?}"),
        }
    }
}
