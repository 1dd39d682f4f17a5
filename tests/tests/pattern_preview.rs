//! Preview control of the cart-table model ([P] eq. 2, Kajita et al. 2003)
//! on a synthetic steady walk: 0.3 m steps, 0.8 s per step, feet ±0.1 m
//! apart; the reference ZMP shifts in 0.1 s (the pattern's default) or
//! jumps ([P]). Kajita reports that the ZMP follows the reference; here
//! the error is measured.
use walkmimic_core::pattern::preview::{CartTable, PREVIEW, PreviewGains, PreviewParams};

const DT: f64 = 0.001;

fn gains() -> Box<PreviewGains> {
    let mut g = Box::new(PreviewGains::ZERO);
    g.compute(&PreviewParams::DEFAULT, DT)
        .expect("the Riccati iteration converges");
    g
}

/// Kajita's walk: step k on foot (−1)^k at x = 0.3 k, y = ±0.1, 0.8 s per
/// step; the reference moves to the next foot in `shift` seconds.
fn reference(t: f64, shift: f64) -> [f64; 2] {
    let period = 0.8;
    let k = (t / period).floor();
    let foot = |k: f64| {
        [
            0.3 * k.max(0.0),
            if (k as i64) % 2 == 0 { 0.1 } else { -0.1 },
        ]
    };
    let (a, b) = (foot(k - 1.0), foot(k));
    let tau = t - k * period;
    let w = if shift <= 0.0 || tau >= shift || k < 1.0 {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * tau / shift).cos()
    };
    [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
}

/// ZMP errors (m) from 2 s to 8 s.
fn simulate(g: &PreviewGains, shift: f64) -> Vec<f64> {
    let n = 10_000;
    let refs: Vec<[f64; 2]> = (0..n + PREVIEW + 1)
        .map(|k| reference(k as f64 * DT, shift))
        .collect();
    let mut cart = CartTable::at_rest(refs[0]);
    let mut err = Vec::new();
    for k in 0..n {
        let s = cart.state(g);
        // The cart-table ZMP is p = c - (c_z / g) c̈ ([P] eq. 2).
        for axis in 0..2 {
            let p = s.com[axis] - 0.92 / 9.81 * s.com_acceleration[axis];
            assert!((p - s.zmp[axis]).abs() < 1e-12);
        }
        let t = k as f64 * DT;
        if (2.0..8.0).contains(&t) {
            err.push(((s.zmp[0] - refs[k][0]).powi(2) + (s.zmp[1] - refs[k][1]).powi(2)).sqrt());
        }
        cart.step(g, refs[k], (&refs[k + 1..k + 1 + PREVIEW], &[]));
    }
    err.sort_by(f64::total_cmp);
    err
}

#[test]
fn steady_walking_zmp_error_is_below_one_centimetre() {
    let g = gains();
    let e = simulate(&g, 0.1);
    let max = e[e.len() - 1];
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    println!(
        "smooth 0.1 s shifts: ZMP error max {:.2} mm, rms {:.2} mm",
        max * 1e3,
        rms * 1e3
    );
    assert!(max < 0.01, "max ZMP error {max} m");
    // [P]'s jumps: the model's ZMP is continuous, so the error peaks at
    // about half a jump for a few milliseconds; it is small elsewhere.
    let e = simulate(&g, 0.0);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let p90 = e[e.len() * 90 / 100];
    println!(
        "jumps: ZMP error max {:.1} mm, rms {:.1} mm, p90 {:.2} mm",
        e[e.len() - 1] * 1e3,
        rms * 1e3,
        p90 * 1e3
    );
    assert!(p90 < 0.01, "90th percentile {p90} m");
}

#[test]
fn gains_are_kajitas() {
    let g = gains();
    println!(
        "Riccati: {} iterations; G_i {:.3}, G_x {:?}, G_p(1) {:.3}, G_p(N) {:.4}, tail {:.1}",
        g.iterations,
        g.gi,
        g.gx,
        g.gp[0],
        g.gp[PREVIEW - 1],
        g.gp_tail
    );
    assert_eq!(g.gp[0], -g.gi);
    // Independent solution (numpy, fixed-point DARE to 1e-13) for
    // Q_e = 1, Q_x = 0, R = 1e-6, c_z = 0.92 m, Δt = 1 ms.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * b.abs();
    assert!(close(g.gi, 802.010_710_4), "G_i {}", g.gi);
    assert!(
        close(g.gx[0], 4.949_600_66e5)
            && close(g.gx[1], 1.529_795_22e5)
            && close(g.gx[2], 433.186_088)
    );
    assert!(close(g.gp[399], -441.856_946_7) && close(g.gp[1599], -8.779_913_63));
    // Translation invariance of the infinite-horizon law.
    let total: f64 = g.gp.iter().sum::<f64>() + g.gp_tail;
    assert!(
        (g.gx[0] + total).abs() < 1e-3 * g.gx[0],
        "G_x,0 + ΣG_p = {}",
        g.gx[0] + total
    );
    // The preview gains grow for a few samples, then decay monotonically to
    // about 1 % of G_p(1).
    let peak = (0..PREVIEW)
        .max_by(|&a, &b| g.gp[a].abs().total_cmp(&g.gp[b].abs()))
        .unwrap_or(0);
    assert!(peak < 100, "peak at sample {peak}");
    assert!(g.gp[peak..].windows(2).all(|w| w[1].abs() <= w[0].abs()));
    assert!(g.gp[PREVIEW - 1].abs() < 0.02 * g.gi);
}

#[test]
fn bad_preview_parameters_are_rejected() {
    let mut g = Box::new(PreviewGains::ZERO);
    for (p, dt) in [
        (
            PreviewParams {
                com_height: -1.0,
                ..PreviewParams::DEFAULT
            },
            DT,
        ),
        (
            PreviewParams {
                r: 0.0,
                ..PreviewParams::DEFAULT
            },
            DT,
        ),
        (
            PreviewParams {
                q_x: f64::NAN,
                ..PreviewParams::DEFAULT
            },
            DT,
        ),
        (PreviewParams::DEFAULT, 0.0),
    ] {
        assert!(g.compute(&p, dt).is_err(), "{p:?} dt {dt}");
    }
}
