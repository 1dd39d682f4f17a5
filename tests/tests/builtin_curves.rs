//! The normative curves of the built-in human: their Fourier reductions are
//! the discrete Fourier transforms of the typed-in figures, stay within the
//! stated error of them, and keep the published landmarks.
use walkmimic::builtin::normative::{self, Fourier, HARMONICS, NormativeCurve, POINTS};

fn extreme(c: &NormativeCurve, a: f64, b: f64, max: bool) -> (f64, f64) {
    let mut best = (a, c.fourier.eval(a));
    let n = 2000;
    for i in 0..=n {
        let ph = a + (b - a) * i as f64 / n as f64;
        let v = c.fourier.eval(ph);
        if (max && v > best.1) || (!max && v < best.1) {
            best = (ph, v);
        }
    }
    best
}

#[test]
fn coefficients_are_the_dft_of_the_figures() {
    for c in normative::ALL {
        let dft = Fourier::from_points(&c.points_deg);
        assert!((dft.mean - c.fourier.mean).abs() < 1e-3, "{}: mean", c.name);
        for h in 0..HARMONICS {
            assert!(
                (dft.cos[h] - c.fourier.cos[h]).abs() < 1e-3
                    && (dft.sin[h] - c.fourier.sin[h]).abs() < 1e-3,
                "{}: harmonic {}",
                c.name,
                h + 1
            );
        }
        let err = (0..POINTS)
            .map(|i| (c.fourier.eval(i as f64 / POINTS as f64) - c.points_deg[i]).abs())
            .fold(0.0, f64::max);
        println!(
            "{:48} max |series - figure| = {:.2} deg (stated {:.1}); source: {}",
            c.name, err, c.max_error_deg, c.source
        );
        assert!(err <= c.max_error_deg, "{}: error {err}", c.name);
        assert!(
            err > c.max_error_deg - 0.11,
            "{}: stated error not tight",
            c.name
        );
        // Periodic and smooth: the derivative is the series' own.
        let h = 1e-6;
        for ph in [0.0, 0.37, 0.81] {
            let fd = (c.fourier.eval(ph + h) - c.fourier.eval(ph - h)) / (2.0 * h);
            assert!((fd - c.fourier.derivative(ph)).abs() < 1e-4);
            assert!((c.fourier.eval(ph) - c.fourier.eval(ph + 1.0)).abs() < 1e-9);
        }
    }
}

#[test]
fn knee_curve_has_the_published_landmarks() {
    let k = &normative::KNEE_FLEXION;
    let strike = k.fourier.eval(0.0);
    let lr = extreme(k, 0.0, 0.3, true);
    let ms = extreme(k, 0.25, 0.5, false);
    let to = k.fourier.eval(0.6);
    let sw = extreme(k, 0.6, 0.9, true);
    println!(
        "knee: strike {strike:.1}, loading peak {:.1} at {:.0}%, stance min {:.1} at {:.0}%, \
         toe off {to:.1}, swing peak {:.1} at {:.0}%",
        lr.1,
        lr.0 * 100.0,
        ms.1,
        ms.0 * 100.0,
        sw.1,
        sw.0 * 100.0
    );
    assert!((3.0..8.0).contains(&strike));
    assert!((15.0..21.0).contains(&lr.1) && (0.1..0.2).contains(&lr.0));
    assert!((3.0..8.0).contains(&ms.1) && (0.35..0.45).contains(&ms.0));
    assert!((33.0..41.0).contains(&to));
    assert!((60.0..65.0).contains(&sw.1) && (0.7..0.76).contains(&sw.0));
}

#[test]
fn hip_and_ankle_curves_have_the_published_landmarks() {
    let hip = &normative::HIP_FLEXION;
    let h0 = hip.fourier.eval(0.0);
    let ext = extreme(hip, 0.3, 0.7, false);
    let flex = extreme(hip, 0.7, 1.0, true);
    println!(
        "hip: strike {h0:.1}, extension {:.1} at {:.0}%, swing flexion {:.1} at {:.0}%",
        ext.1,
        ext.0 * 100.0,
        flex.1,
        flex.0 * 100.0
    );
    assert!((27.0..33.0).contains(&h0));
    assert!((-12.0..-7.0).contains(&ext.1) && (0.48..0.58).contains(&ext.0));
    assert!((30.0..36.0).contains(&flex.1) && (0.82..0.95).contains(&flex.0));

    let ank = &normative::ANKLE_DORSIFLEXION;
    let a0 = ank.fourier.eval(0.0);
    let pf1 = extreme(ank, 0.0, 0.15, false);
    let df = extreme(ank, 0.3, 0.55, true);
    let pf2 = extreme(ank, 0.55, 0.75, false);
    println!(
        "ankle: strike {a0:.1}, after strike {:.1} at {:.0}%, dorsiflexion {:.1} at {:.0}%, \
         toe off {:.1} at {:.0}%",
        pf1.1,
        pf1.0 * 100.0,
        df.1,
        df.0 * 100.0,
        pf2.1,
        pf2.0 * 100.0
    );
    assert!(a0.abs() < 2.0);
    assert!((-7.0..-3.5).contains(&pf1.1) && (0.03..0.12).contains(&pf1.0));
    assert!((9.0..12.0).contains(&df.1) && (0.42..0.52).contains(&df.0));
    assert!((-20.0..-15.0).contains(&pf2.1) && (0.6..0.68).contains(&pf2.0));
}

#[test]
fn frontal_and_transverse_curves_are_small_and_symmetric() {
    for c in [
        &normative::HIP_ADDUCTION,
        &normative::HIP_INTERNAL_ROTATION,
        &normative::PELVIC_TILT,
        &normative::PELVIC_OBLIQUITY,
        &normative::PELVIC_ROTATION,
    ] {
        let hi = extreme(c, 0.0, 1.0, true).1;
        let lo = extreme(c, 0.0, 1.0, false).1;
        println!("{}: {lo:.1} .. {hi:.1}", c.name);
        assert!(hi < 9.0 && lo > -9.0, "{}", c.name);
    }
    // The pelvis is shared by both legs: tilt repeats every half cycle,
    // obliquity and rotation change sign.
    for ph in [0.0, 0.13, 0.41] {
        let f = |c: &NormativeCurve, p: f64| c.fourier.eval(p);
        assert!(
            (f(&normative::PELVIC_TILT, ph) - f(&normative::PELVIC_TILT, ph + 0.5)).abs() < 1e-9
        );
        assert!(
            (f(&normative::PELVIC_OBLIQUITY, ph) + f(&normative::PELVIC_OBLIQUITY, ph + 0.5)).abs()
                < 1e-9
        );
        assert!(
            (f(&normative::PELVIC_ROTATION, ph) + f(&normative::PELVIC_ROTATION, ph + 0.5)).abs()
                < 1e-9
        );
    }
    // Hip adduction in loading response, abduction in early swing.
    assert!(extreme(&normative::HIP_ADDUCTION, 0.05, 0.3, true).1 > 6.0);
    assert!(extreme(&normative::HIP_ADDUCTION, 0.6, 0.8, false).1 < -5.0);
}
