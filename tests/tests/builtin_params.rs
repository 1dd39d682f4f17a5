//! The built-in human's parameters: defaults, and a typed error naming every
//! bad value.
use walkmimic::builtin::{BuiltinHuman, GaitError, GaitParams, MAX_SAMPLES, generate};

fn with(f: impl Fn(&mut GaitParams)) -> GaitParams {
    let mut p = GaitParams::default();
    f(&mut p);
    p
}

#[test]
fn defaults_are_the_papers_subject() {
    let p = GaitParams::default();
    assert_eq!(p.step_length, 0.35);
    assert_eq!(p.cadence, 75.0);
    assert_eq!(p.height, 1.8);
    assert_eq!(p.turn_rate, 0.0);
    assert_eq!(p.duration, 12.0);
    assert_eq!(p.stand_start, 1.5);
    assert!(p.validate().is_ok());
}

type Setter = fn(&mut GaitParams, f64);

const FIELDS: [(&str, Setter); 9] = [
    ("step_length", |p, v| p.step_length = v),
    ("cadence", |p, v| p.cadence = v),
    ("duration", |p, v| p.duration = v),
    ("turn_rate", |p, v| p.turn_rate = v),
    ("height", |p, v| p.height = v),
    ("rate_hz", |p, v| p.rate_hz = v),
    ("stand_start", |p, v| p.stand_start = v),
    ("stand_end", |p, v| p.stand_end = v),
    ("step_width", |p, v| p.step_width = v),
];

#[test]
fn non_finite_values_are_named() {
    for (name, set) in FIELDS {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let p = with(|p| set(p, bad));
            let e = p.validate().unwrap_err();
            match e {
                GaitError::NotFinite { name: n, .. } => assert_eq!(n, name),
                other => panic!("{name} = {bad}: {other:?}"),
            }
            assert!(e.to_string().contains(name), "{e}");
            assert_eq!(
                BuiltinHuman::new(&p).unwrap_err().to_string(),
                e.to_string()
            );
            assert!(generate(&p).is_err());
        }
    }
}

#[test]
fn out_of_range_values_are_named_with_their_value() {
    let cases: [(&str, f64); 14] = [
        ("step_length", 0.0),
        ("step_length", -0.3),
        ("step_length", 1.0),
        ("cadence", 10.0),
        ("cadence", 200.0),
        ("turn_rate", 90.0),
        ("turn_rate", -50.0),
        ("height", 0.5),
        ("height", 3.0),
        ("rate_hz", 0.0),
        ("rate_hz", 5000.0),
        ("stand_start", -1.0),
        ("stand_end", -0.1),
        ("step_width", 0.0),
    ];
    for (name, value) in cases {
        let set = FIELDS.iter().find(|f| f.0 == name).unwrap().1;
        let p = with(|p| set(p, value));
        let e = p.validate().unwrap_err();
        match e {
            GaitError::OutOfRange {
                name: n,
                value: v,
                min,
                max,
                ..
            } => {
                assert_eq!((n, v), (name, value));
                assert!(min <= max && !(min..=max).contains(&value));
            }
            other => panic!("{name} = {value}: {other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains(name) && msg.contains(&value.to_string()),
            "{msg}"
        );
    }
}

#[test]
fn a_duration_too_short_for_two_steps_is_refused() {
    let p = with(|p| p.duration = 4.0);
    let e = BuiltinHuman::new(&p).unwrap_err();
    let GaitError::TooShort { duration, minimum } = e else {
        panic!("{e:?}");
    };
    assert_eq!(duration, 4.0);
    assert!(minimum > 4.0);
    assert!(e.to_string().contains("duration = 4"), "{e}");
    // The minimum it names is enough.
    let ok = with(|p| p.duration = minimum + 1e-6);
    let h = BuiltinHuman::new(&ok).expect("the named minimum fits");
    assert_eq!(h.steps(), 2);
    assert!(h.recording().is_ok());
}

#[test]
fn a_turn_tighter_than_the_step_width_is_refused() {
    let p = with(|p| {
        p.step_length = 0.1;
        p.cadence = 40.0;
        p.turn_rate = 40.0;
    });
    let e = p.validate().unwrap_err();
    let GaitError::TurnTooTight {
        turn_rate,
        radius,
        minimum,
    } = e
    else {
        panic!("{e:?}");
    };
    assert_eq!(turn_rate, 40.0);
    assert!(radius < minimum && minimum == p.step_width);
    assert!(e.to_string().contains("turn_rate = 40"), "{e}");
}

#[test]
fn too_many_samples_are_refused() {
    let p = with(|p| {
        p.duration = 3000.0;
        p.rate_hz = 1000.0;
    });
    let e = p.validate().unwrap_err();
    assert!(
        matches!(e, GaitError::TooManySamples { max, .. } if max == MAX_SAMPLES),
        "{e:?}"
    );
}

#[test]
fn sampling_at_a_non_finite_time_is_an_error() {
    let h = BuiltinHuman::new(&GaitParams::default()).unwrap();
    assert!(matches!(
        h.sample(f64::NAN),
        Err(GaitError::NotFinite { name: "time", .. })
    ));
    // Any finite time is fine, also outside the recording.
    assert!(h.sample(-5.0).is_ok() && h.sample(100.0).is_ok());
}
