//! The hip strategy: a standing robot shoved beyond what its ankles can
//! take swings its trunk toward the fall.
//!
//! # Why
//! Standing on flat feet, a shove that gives the COM a horizontal velocity
//! `v` is caught by the ankles alone only while the capture point
//! `c + v/ω` (`ω = √(g/c_z)`, the linear inverted pendulum) stays on the
//! support polygon: the impulse is bounded by `M ω d`, `d` the distance
//! from the COM to the edge the shove drives it toward. Beyond that the
//! ZMP sits on the edge and the robot tips over it.
//!
//! Angular momentum is what moves the ground reaction past the ZMP. With
//! the ZMP `p` on the edge, the moment balance about the COM along the
//! edge is `L̇ = d f_z + h f_t` (`h` the COM height, `f_t` the horizontal
//! force toward the fall, `d` the COM's distance from the edge), so the
//! horizontal force that brakes the COM is `f_t = −(d f_z − L̇)/h`: a rate
//! of angular momentum *with* the fall (the trunk's top turning toward
//! it, `L̇` of that sign) brakes harder than the ZMP alone can
//! (the centroidal moment pivot moves beyond the edge by `L̇/f_z`). The
//! trunk must then stop and come back, which gives the momentum back,
//! but later and more slowly, once the COM has been turned around.
//!
//! # What it does
//! While the robot stands (both feet down, the reference COM at rest)
//! and its measured ZMP lies within [`HipParams::edge_margin`] of the
//! support polygon's edge, the body-tilt reference turns toward the fall
//! (out through the polygon's boundary where the measured ZMP is nearest
//! it: the outer normal of that edge, the diagonal round a corner;
//! [`SupportPolygon::outward`](super::balance::SupportPolygon::outward)) to
//! [`HipParams::tilt_max`], as fast as [`HipParams::acceleration_max`] and
//! [`HipParams::rate_max`] allow (a critically damped approach at
//! [`HipParams::response`]; the limits bound the lengths of the tilt's
//! acceleration and rate, so a diagonal fall swings no faster or further
//! than one along an axis). Once the ZMP is off
//! the edge the tilt comes back to upright, critically damped at
//! [`HipParams::recovery`], slow enough that its own reaction does not
//! shove the robot the other way: about 2.5 s to within a third of the
//! full tilt, so a walk that starts within a few seconds of a shove
//! starts with the trunk still coming back (the tilt also decays while
//! walking; it only grows while the robot stands). A push that keeps the
//! ZMP on the edge keeps the trunk at the full tilt and the lean held for
//! as long as it lasts; such a push topples the robot in any case
//! (pushes that leave the ZMP inside the polygon are met by the lean).
//! The QP follows the tilt as its body-orientation reference (a cost for
//! the imitation, an equality for the conventional controller, which
//! otherwise holds the body upright), with the COM, the feet and every
//! joint limit as always. Without a measured ZMP (no force sensors, or
//! the balance feedback off) nothing triggers it.
//!
//! While the ZMP is on the edge the lean's force estimate also holds
//! (`balance`'s module docs, "External forces"): the offset there is the
//! edge the robot pivots on, not a steady force, and leaning on it after a
//! shove threw TORO over the other foot on the way back.
//!
//! # Measured (MuJoCo, `mujoco_push`, 2026-12-24)
//! The largest lateral shove (0.1 s on the pelvis; by bisection to 0.1 N s,
//! the column "before" to 0.5 N s) TORO stands; the capture-point bound
//! is 37.2 N s for the imitation (COM 1.02 m high) and 39.1 N s for the
//! conventional controller (0.92 m):
//!
//! | controller | no feedback | feedback, before | lean held | + hip strategy |
//! |---|---|---|---|---|
//! | imitation | 35.8 | 28.4 | 35.3 | 36.9 |
//! | conventional | 36.8 | 27.5 | 36.6 | 38.7 |
//!
//! The edge margin trades the shove against a steady push: the largest
//! steady lateral force (rising over 2 s, held 4 s; to 2 N) is 110 / 119
//! N with no margin (the estimate then holds, and the trunk swings, only
//! once the ZMP is outside), 108 / 119 N with 5 mm, 106 / 118 N with 1 cm
//! (imitation / conventional; 86 / 88 N without the feedback), and the
//! largest shove 30.0 / 31.9, 36.9 / 38.7 and 37.0 / 38.7 N s. Larger or
//! faster swings took more on the conventional controller (0.4 rad at 40
//! rad/s²: 39.5 N s) but made the imitation, which stands on nearly
//! straight knees, fall after shoves of 15-35 N s it stood without them:
//! its trunk overshot to 23° and it toppled over the other foot. With the
//! defaults every shove from 5 N s to the largest above is stood by both
//! controllers.
//!
//! Forward and backward shoves (the same 0.1 s on the pelvis, along x)
//! gain too: 21.9 / 22.1 N s (imitation) and 23.8 / 23.8 N s
//! (conventional) with the hip strategy, 20.5 / 20.5 and 21.8 / 21.9 N s
//! with the feedback but without it, 20.6 / 20.5 and 21.8 / 21.9 N s
//! without the feedback (every shove of 5-20 N s stood).
//!
//! A diagonal shove (45° between forward and left) falls toward a corner
//! of the left sole. With the direction taken from the reference ZMP to
//! the measured one and the limits per axis, as first built, TORO stood
//! 29.4 N s (imitation) and 32.2 N s (conventional); with the direction
//! out through the nearest boundary and the limits as lengths 30.7 and
//! 33.1 N s (without the hip strategy 28.4 / 30.2, without the feedback
//! 28.8 / 30.1 N s). The lateral, forward and backward figures above
//! are unchanged by it (to 0.1 N s).
//!
//! With the imitation's balance gains for the conventional controller
//! (`BalanceGains::CONVENTIONAL`) its figures are: lateral 38.5 N s,
//! diagonal 33.0, forward 23.8, backward 23.7 N s, steady push 116 N (the
//! imitation's unchanged). With each controller's physical-robot
//! stabiliser (`PHYSICAL_IMITATION_STABILIZER`,
//! `PHYSICAL_CONVENTIONAL_STABILIZER`) the conventional's lateral figure
//! is 38.6 N s; every other figure is unchanged (to 0.1 N s, 1 N), also
//! with the imitation's physical ZMP feedback (`PHYSICAL_IMITATION_K_P`
//! 1.5, `T_f` 0.16 s; backward 22.15 N s instead of 22.09).

/// Gains and limits of the [`HipStrategy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HipParams {
    /// Whether it acts (default true).
    pub enabled: bool,
    /// The measured ZMP is on the edge when it lies less than this inside
    /// the support polygon (m, default 0.005).
    pub edge_margin: f64,
    /// Largest tilt of the body toward the fall (rad, default 0.3).
    pub tilt_max: f64,
    /// Largest angular acceleration of the tilt reference (rad/s², default
    /// 20; the length of the 2-axis vector).
    pub acceleration_max: f64,
    /// Largest rate of the tilt reference (rad/s, default 2; the length of
    /// the 2-axis vector).
    pub rate_max: f64,
    /// Natural frequency of the approach to the full tilt while the ZMP is
    /// on the edge (1/s, default 10).
    pub response: f64,
    /// Natural frequency of the return to upright (1/s, default 1).
    pub recovery: f64,
}

impl Default for HipParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl HipParams {
    /// The defaults (see the module docs).
    pub const DEFAULT: Self = HipParams {
        enabled: true,
        edge_margin: 0.005,
        tilt_max: 0.3,
        acceleration_max: 20.0,
        rate_max: 2.0,
        response: 10.0,
        recovery: 1.0,
    };

    /// `Ok` when every gain and limit is in range, else the first that is
    /// not, with its value: the rates and gains positive, the edge margin
    /// in `[0, 0.05)` m (a wider one would hold the lean whenever the
    /// ZMP is off centre) and the tilt in `[0, π/4)`.
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        crate::param::positive(&[
            ("hip.acceleration_max", self.acceleration_max),
            ("hip.rate_max", self.rate_max),
            ("hip.response", self.response),
            ("hip.recovery", self.recovery),
        ])?;
        crate::param::nonnegative(&[
            ("hip.edge_margin", self.edge_margin),
            ("hip.tilt_max", self.tilt_max),
        ])?;
        if self.edge_margin >= 0.05 {
            return Err(("hip.edge_margin", self.edge_margin));
        }
        if self.tilt_max >= core::f64::consts::FRAC_PI_4 {
            return Err(("hip.tilt_max", self.tilt_max));
        }
        Ok(())
    }
}

/// The body-tilt reference of the hip strategy (rotation vector x, y in
/// world axes, applied after the heading) and its rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HipStrategy {
    tilt: [f64; 2],
    rate: [f64; 2],
}

impl HipStrategy {
    /// Upright, at rest.
    pub const UPRIGHT: Self = HipStrategy {
        tilt: [0.0; 2],
        rate: [0.0; 2],
    };

    /// One tick of length `dt`. `fall` is the horizontal direction the
    /// robot falls in (any length) while it stands with its measured ZMP
    /// on the support polygon's edge, `None` otherwise (or not finite).
    pub fn update(&mut self, params: &HipParams, dt: f64, fall: Option<[f64; 2]>) {
        let toward = fall.filter(|_| params.enabled).and_then(|f| {
            let n = libm::hypot(f[0], f[1]);
            (n > 0.0 && n.is_finite()).then(|| [f[0] / n, f[1] / n])
        });
        // the top of the body turns toward the fall: about z × fall
        let (target, k) = match toward {
            Some(f) => (
                [-f[1] * params.tilt_max, f[0] * params.tilt_max],
                params.response,
            ),
            None => ([0.0; 2], params.recovery),
        };
        // the limits bound the vectors' lengths, whatever the direction
        let acc = limit_norm(
            [0, 1].map(|i| k * k * (target[i] - self.tilt[i]) - 2.0 * k * self.rate[i]),
            params.acceleration_max,
        );
        let rate = limit_norm([0, 1].map(|i| self.rate[i] + acc[i] * dt), params.rate_max);
        if rate.iter().all(|r| r.is_finite()) {
            self.rate = rate;
            for (tilt, r) in self.tilt.iter_mut().zip(rate) {
                *tilt += r * dt;
            }
        }
    }

    /// The tilt reference (rad).
    pub fn tilt(&self) -> [f64; 2] {
        self.tilt
    }

    /// Its rate (rad/s).
    pub fn rate(&self) -> [f64; 2] {
        self.rate
    }
}

/// `v` shortened to length `max` if it is longer; for a `max` that is not
/// positive (parameters `check` refuses) the zero vector, for a NaN one `v`
/// made NaN (so the caller keeps its state).
fn limit_norm(v: [f64; 2], max: f64) -> [f64; 2] {
    let n = libm::hypot(v[0], v[1]);
    if max.is_nan() {
        [f64::NAN; 2]
    } else if n <= max {
        v
    } else if max > 0.0 {
        [v[0] * max / n, v[1] * max / n]
    } else {
        [0.0; 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.001;

    #[test]
    fn it_turns_the_top_toward_the_fall_within_its_limits_and_comes_back() {
        let p = HipParams::DEFAULT;
        let mut h = HipStrategy::UPRIGHT;
        // falling toward +y: a rotation about −x (the top moves to +y)
        for _ in 0..1000 {
            h.update(&p, DT, Some([0.0, 0.5]));
            assert!(h.rate()[0].abs() <= p.rate_max + 1e-12);
            assert!(h.tilt()[0] >= -p.tilt_max - 1e-3, "{:?}", h.tilt());
            assert_eq!(h.tilt()[1], 0.0);
        }
        assert!((h.tilt()[0] + p.tilt_max).abs() < 1e-3, "{:?}", h.tilt());
        // falling forward (+x): about +y
        let mut f = HipStrategy::UPRIGHT;
        for _ in 0..100 {
            f.update(&p, DT, Some([1.0, 0.0]));
        }
        assert!(f.tilt()[1] > 0.0 && f.tilt()[0] == 0.0, "{:?}", f.tilt());
        // off the edge: back to upright, without overshoot
        for _ in 0..10_000 {
            h.update(&p, DT, None);
            assert!(h.tilt()[0] <= 1e-9, "{:?}", h.tilt());
        }
        assert!(h.tilt()[0].abs() < 1e-3, "{:?}", h.tilt());
    }

    #[test]
    fn a_diagonal_fall_keeps_the_limits_as_lengths() {
        // (largest rate, largest tilt, final tilt) of a fall along `fall`
        let run = |p: &HipParams, fall: [f64; 2]| {
            let mut h = HipStrategy::UPRIGHT;
            let (mut rate, mut tilt, mut prev) = (0.0f64, 0.0f64, [0.0; 2]);
            for _ in 0..2000 {
                h.update(p, DT, Some(fall));
                let r = h.rate();
                let acc = libm::hypot(r[0] - prev[0], r[1] - prev[1]) / DT;
                assert!(acc <= p.acceleration_max + 1e-9, "{fall:?}: {acc} rad/s²");
                prev = r;
                rate = rate.max(libm::hypot(r[0], r[1]));
                tilt = tilt.max(libm::hypot(h.tilt()[0], h.tilt()[1]));
            }
            (rate, tilt, h.tilt())
        };
        // tight limits, so that both bind
        let p = HipParams {
            acceleration_max: 5.0,
            rate_max: 0.5,
            ..HipParams::DEFAULT
        };
        let (axis_rate, axis_tilt, _) = run(&p, [0.0, 1.0]);
        let (rate, tilt, t) = run(&p, [1.0, 1.0]);
        // as fast and as far as a fall along an axis, not √2 times
        assert!(
            (rate - axis_rate).abs() < 1e-9 && rate <= p.rate_max + 1e-12,
            "{rate}"
        );
        assert!(
            (tilt - axis_tilt).abs() < 1e-9,
            "{tilt} against {axis_tilt}"
        );
        assert!((tilt - p.tilt_max).abs() < 1e-3, "{tilt}");
        // the top toward +x +y: a rotation about (−1, 1)
        assert!(t[0] < 0.0 && (t[0] + t[1]).abs() < 1e-9, "{t:?}");
    }

    #[test]
    fn disabled_or_without_a_direction_it_stays_upright() {
        let off = HipParams {
            enabled: false,
            ..HipParams::DEFAULT
        };
        let on = HipParams::DEFAULT;
        for (p, fall) in [
            (off, Some([0.0, 1.0])),
            (on, Some([0.0, 0.0])),
            (on, Some([f64::NAN, 1.0])),
            (on, Some([f64::INFINITY, 1.0])),
            (on, None),
        ] {
            let mut h = HipStrategy::UPRIGHT;
            for _ in 0..100 {
                h.update(&p, DT, fall);
            }
            assert_eq!(h, HipStrategy::UPRIGHT, "{fall:?}");
        }
    }

    #[test]
    fn a_parameter_out_of_range_is_named() {
        let bad = HipParams {
            rate_max: 0.0,
            ..HipParams::DEFAULT
        };
        assert_eq!(bad.check(), Err(("hip.rate_max", 0.0)));
        let nan = HipParams {
            edge_margin: f64::NAN,
            ..HipParams::DEFAULT
        };
        assert_eq!(nan.check().map_err(|e| e.0), Err("hip.edge_margin"));
        let wide = HipParams {
            edge_margin: 0.05,
            ..HipParams::DEFAULT
        };
        assert_eq!(wide.check(), Err(("hip.edge_margin", 0.05)));
        let steep = HipParams {
            tilt_max: 1.0,
            ..HipParams::DEFAULT
        };
        assert_eq!(steep.check(), Err(("hip.tilt_max", 1.0)));
        // unchecked parameters do not make `update` panic
        let mut h = HipStrategy::UPRIGHT;
        for p in [
            bad,
            nan,
            HipParams {
                rate_max: f64::NAN,
                acceleration_max: -1.0,
                ..HipParams::DEFAULT
            },
        ] {
            h.update(&p, DT, Some([0.0, 1.0]));
            assert!(h.tilt().iter().all(|t| t.is_finite()));
        }
        assert_eq!(HipParams::DEFAULT.check(), Ok(()));
    }
}
