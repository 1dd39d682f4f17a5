//! Foot stabiliser for a position-controlled robot with foot force/torque
//! sensors, after the foot force difference control and ankle damping
//! control of Kajita et al., "Biped walking stabilization based on linear
//! inverted pendulum tracking", IROS 2010.
//!
//! The tracker plans a robot whose feet are rigidly on the floor. A real
//! leg under position control lags its command and deflects under load, so
//! a landing foot touches the floor early or late and the stance foot rolls
//! onto an edge. Two leaky integrators turn what the foot sensors measure
//! into small offsets of the contact feet's targets, which the QP then
//! realises with the legs:
//!
//! ```text
//!   force difference:  Δż = ((f_L − f_R) − (f_L* − f_R*)) / D_z − Δz / T_z
//!   ankle damping:     θ̇_i = (τ_i − τ_i*) / D_θ − θ_i / T_θ
//! ```
//!
//! `f*` splits the measured total normal force between the feet in contact
//! in proportion to where the reference ZMP lies between them (all of it
//! on the support foot of a single support); `Δz > 0` raises the left foot
//! (`Δz < 0` the right one: a foot is only ever raised, so no target goes
//! below the floor). `τ_i*` is the torque about sole `i`'s origin that puts
//! its centre of pressure at the reference ZMP clamped into the sole
//! (`cop_margin` inside the edges); `θ_i` (roll, pitch in the sole's axes)
//! turns the foot the way the excess torque pushes it, so an edge that
//! carries too much yields, and the leg, not the foot, takes up the tilt.
//! Both are clamped (`dz_max`, `tilt_max`) and leak back to zero when the
//! sensors give nothing (the kinematic plant), so they never accumulate.
use super::balance::FootWrench;
use crate::model::{Side, SoleRect};

/// Gains and limits of the [`Stabilizer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilizerParams {
    /// Whether the stabiliser acts (default false). A kinematic plant puts
    /// the feet exactly where they are commanded and its foot wrenches are
    /// synthetic (all the load on one foot), so there is nothing to
    /// correct; the physical backends (MuJoCo, EtherCAT) turn it on.
    /// Without foot wrenches it stays at zero.
    pub enabled: bool,
    /// `D_z` (N s/m, default 5 000: a 500 N error moves the feet apart
    /// at 10 cm/s).
    pub force_damping: f64,
    /// `T_z` (s, default 0.5).
    pub force_leak: f64,
    /// Largest `|Δz|` (m, default 0.02).
    pub dz_max: f64,
    /// `D_θ` (N m s/rad, default 300: a 20 N m excess, 3 cm of centre of
    /// pressure under 700 N, turns the foot at 0.07 rad/s).
    pub torque_damping: f64,
    /// `T_θ` (s, default 0.5).
    pub torque_leak: f64,
    /// Largest `|θ|` per axis (rad, default 0.05).
    pub tilt_max: f64,
    /// Below this normal force (N, default 50) a foot is unloaded: its
    /// tilt only leaks.
    pub min_force: f64,
    /// The desired centre of pressure stays this far inside the sole
    /// (m, default 0.02).
    pub cop_margin: f64,
    /// `k` of the desired ZMP `p* = p_ref + k (ξ − ξ_ref)`, with the
    /// divergent component of motion `ξ = c + ċ / ω` of the measured and
    /// the reference COM (default 1): the ZMP that pushes a diverging COM
    /// back, so the feet do not yield to a push.
    pub dcm_gain: f64,
    /// Time constant (s, default 0.02) of the low-pass filter on the
    /// measured COM's velocity.
    pub velocity_filter: f64,
    /// `D_z` while the robot stands (both feet in contact, the reference
    /// COM at rest; N s/m, default 50 000, ten times the walking
    /// default): no foot lands to be cushioned, and a steady push must not
    /// make the feet yield (see `balance`'s module docs).
    pub standing_force_damping: f64,
    /// `D_θ` while the robot stands (N m s/rad, default 3 000), likewise.
    /// Held apart from the walking `D_θ`, so that tuning the walk leaves
    /// the standing robot's push recovery as it was measured.
    pub standing_torque_damping: f64,
}

impl Default for StabilizerParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl StabilizerParams {
    /// The defaults (see the fields).
    pub const DEFAULT: StabilizerParams = StabilizerParams {
        enabled: false,
        force_damping: 5_000.0,
        force_leak: 0.5,
        dz_max: 0.02,
        torque_damping: 300.0,
        torque_leak: 0.5,
        tilt_max: 0.05,
        min_force: 50.0,
        cop_margin: 0.02,
        dcm_gain: 1.0,
        velocity_filter: 0.02,
        standing_force_damping: 50_000.0,
        standing_torque_damping: 3_000.0,
    };

    /// The first parameter out of range, by name.
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        crate::param::positive(&[
            ("stabilizer.force_damping", self.force_damping),
            ("stabilizer.force_leak", self.force_leak),
            ("stabilizer.torque_damping", self.torque_damping),
            ("stabilizer.torque_leak", self.torque_leak),
            ("stabilizer.velocity_filter", self.velocity_filter),
            (
                "stabilizer.standing_force_damping",
                self.standing_force_damping,
            ),
            (
                "stabilizer.standing_torque_damping",
                self.standing_torque_damping,
            ),
        ])?;
        crate::param::nonnegative(&[
            ("stabilizer.dz_max", self.dz_max),
            ("stabilizer.tilt_max", self.tilt_max),
            ("stabilizer.min_force", self.min_force),
            ("stabilizer.cop_margin", self.cop_margin),
            ("stabilizer.dcm_gain", self.dcm_gain),
        ])
    }
}

/// What the stabiliser needs of one foot this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootLoad {
    /// Whether the tracker holds the foot on the floor.
    pub contact: bool,
    /// Sole origin (world, m).
    pub origin: [f64; 3],
    /// Sole heading (rad).
    pub yaw: f64,
    /// The sole rectangle in the sole's axes.
    pub sole: SoleRect,
    /// Measured wrench on the foot, world axes, about the sole origin.
    pub wrench: FootWrench,
}

/// The stabiliser's state: the foot height difference and both feet's
/// tilts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stabilizer {
    dz: f64,
    tilt: [[f64; 2]; 2],
    /// The previous measured COM (x, y) and its filtered velocity.
    com: Option<([f64; 2], [f64; 2])>,
}

impl Stabilizer {
    /// At rest.
    pub const ZERO: Stabilizer = Stabilizer {
        dz: 0.0,
        tilt: [[0.0; 2]; 2],
        com: None,
    };

    /// One tick of `dt` with the feet's loads (`None`: nothing measured,
    /// everything leaks), the reference ZMP and COM (position, velocity),
    /// the measured COM (x, y), the pendulum's `ω = √(g / z_c)` and
    /// whether the robot stands (then `D_z` and `D_θ` are
    /// [`StabilizerParams::standing_force_damping`] and
    /// [`StabilizerParams::standing_torque_damping`]).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        p: &StabilizerParams,
        dt: f64,
        feet: Option<&[FootLoad; 2]>,
        reference: ([f64; 2], [[f64; 2]; 2]),
        com: [f64; 2],
        omega: f64,
        standing: bool,
    ) {
        let stiffened;
        let p = if standing {
            stiffened = StabilizerParams {
                force_damping: p.standing_force_damping,
                torque_damping: p.standing_torque_damping,
                ..*p
            };
            &stiffened
        } else {
            p
        };
        let (zmp_ref, com_ref) = reference;
        let vel = match self.com {
            Some((c0, v0)) => {
                let a = (dt / (p.velocity_filter + dt)).min(1.0);
                [
                    v0[0] + a * ((com[0] - c0[0]) / dt - v0[0]),
                    v0[1] + a * ((com[1] - c0[1]) / dt - v0[1]),
                ]
            }
            None => com_ref[1],
        };
        self.com = Some((com, vel));
        let mut zmp = zmp_ref;
        for k in 0..2 {
            let xi = com[k] + vel[k] / omega;
            let xi_ref = com_ref[0][k] + com_ref[1][k] / omega;
            zmp[k] += p.dcm_gain * (xi - xi_ref);
        }
        // x ← x + Δt (drive − x / T), clamped; the drive is zero where
        // nothing acts, which leaves the leak (its step at most x itself)
        let integrate = |x: f64, drive: f64, t: f64, max: f64| {
            (x + dt * drive - x * (dt / t).min(1.0)).clamp(-max, max)
        };
        let feet = feet.filter(|_| p.enabled);
        let dz_drive = feet.map_or(0.0, |f| force_difference_drive(p, f, zmp));
        self.dz = integrate(self.dz, dz_drive, p.force_leak, p.dz_max);
        for (i, tilt) in self.tilt.iter_mut().enumerate() {
            let drive = feet.map_or([0.0; 2], |f| ankle_damping_drive(p, &f[i], zmp));
            for (t, d) in tilt.iter_mut().zip(drive) {
                *t = integrate(*t, d, p.torque_leak, p.tilt_max);
            }
        }
    }

    /// How far to raise `side`'s foot target (m, ≥ 0).
    pub fn lift(&self, side: Side) -> f64 {
        match side {
            Side::Left => self.dz.max(0.0),
            Side::Right => (-self.dz).max(0.0),
        }
    }

    /// `side`'s foot tilt (roll, pitch in the sole's axes, rad).
    pub fn tilt(&self, side: Side) -> [f64; 2] {
        self.tilt[side.index()]
    }

    /// The foot height difference `Δz = z_L − z_R` (m).
    pub fn dz(&self) -> f64 {
        self.dz
    }
}

/// `Δż` without its leak: `((f_L − f_R) − (f_L* − f_R*)) / D_z`, the
/// measured total shared between the feet in contact by where `zmp` lies
/// between them; zero with no foot in contact or under `min_force`.
fn force_difference_drive(p: &StabilizerParams, feet: &[FootLoad; 2], zmp: [f64; 2]) -> f64 {
    let fz = [feet[0].wrench.force[2], feet[1].wrench.force[2]];
    let total = fz[0] + fz[1];
    // the share of the right foot
    let alpha_r = match (feet[0].contact, feet[1].contact) {
        (true, true) => {
            let (r, l) = (feet[0].origin, feet[1].origin);
            let d = [l[0] - r[0], l[1] - r[1]];
            let n = d[0] * d[0] + d[1] * d[1];
            if n > 1e-12 {
                (((l[0] - zmp[0]) * d[0] + (l[1] - zmp[1]) * d[1]) / n).clamp(0.0, 1.0)
            } else {
                0.5
            }
        }
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) => return 0.0,
    };
    if total <= p.min_force {
        return 0.0;
    }
    let want = total * (1.0 - 2.0 * alpha_r);
    ((fz[1] - fz[0]) - want) / p.force_damping
}

/// `θ̇` without its leak, in the sole's axes: `(τ − τ*) / D_θ` with `τ*`
/// the torque that puts the centre of pressure at `zmp` clamped into the
/// sole; zero for a foot not in contact or under `min_force`.
fn ankle_damping_drive(p: &StabilizerParams, f: &FootLoad, zmp: [f64; 2]) -> [f64; 2] {
    let fz = f.wrench.force[2];
    if !(f.contact && fz > p.min_force) {
        return [0.0; 2];
    }
    let (s, c) = (libm::sin(f.yaw), libm::cos(f.yaw));
    let local = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
    let m = p.cop_margin;
    let clamp_inside = |v: f64, lo: f64, hi: f64| {
        if lo + m <= hi - m {
            v.clamp(lo + m, hi - m)
        } else {
            0.5 * (lo + hi)
        }
    };
    let z = local([zmp[0] - f.origin[0], zmp[1] - f.origin[1]]);
    let cop = [
        clamp_inside(z[0], f.sole.x_min, f.sole.x_max),
        clamp_inside(z[1], f.sole.y_min, f.sole.y_max),
    ];
    // torque of a normal force at `cop` about the origin
    let want = [cop[1] * fz, -cop[0] * fz];
    let have = local([f.wrench.torque[0], f.wrench.torque[1]]);
    [
        (have[0] - want[0]) / p.torque_damping,
        (have[1] - want[1]) / p.torque_damping,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOLE: SoleRect = SoleRect {
        x_min: -0.055,
        x_max: 0.135,
        y_min: -0.0475,
        y_max: 0.0475,
    };

    fn foot(y: f64, fz: f64, cop: [f64; 2]) -> FootLoad {
        FootLoad {
            contact: true,
            origin: [0.0, y, 0.0],
            yaw: 0.0,
            sole: SOLE,
            wrench: FootWrench {
                force: [0.0, 0.0, fz],
                torque: [cop[1] * fz, -cop[0] * fz, 0.0],
            },
        }
    }

    fn run(s: &mut Stabilizer, feet: Option<&[FootLoad; 2]>, zmp: [f64; 2], ticks: usize) {
        let p = StabilizerParams {
            enabled: true,
            ..StabilizerParams::DEFAULT
        };
        for _ in 0..ticks {
            s.update(&p, 0.001, feet, (zmp, [zmp, [0.0; 2]]), zmp, 3.13, false);
        }
    }

    #[test]
    fn an_overloaded_foot_is_raised_and_the_other_never_lowered() {
        // ZMP reference midway, but the left foot carries 600 of 700 N
        let feet = [foot(-0.1, 100.0, [0.0; 2]), foot(0.1, 600.0, [0.0; 2])];
        let mut s = Stabilizer::ZERO;
        run(&mut s, Some(&feet), [0.0, 0.0], 100);
        assert!(s.dz() > 0.0 && s.lift(Side::Left) > 0.0, "{s:?}");
        assert_eq!(s.lift(Side::Right), 0.0);
        run(&mut s, Some(&feet), [0.0, 0.0], 5000);
        assert!(s.dz() <= StabilizerParams::DEFAULT.dz_max + 1e-15);
    }

    #[test]
    fn an_edge_that_carries_too_much_yields() {
        // single support on the right foot, reference ZMP at its centre,
        // the pressure on the outer (right, -y) edge and at the toe
        let mut right = foot(-0.1, 700.0, [0.12, -0.045]);
        right.origin = [0.0, -0.1, 0.0];
        let mut left = foot(0.1, 0.0, [0.0; 2]);
        left.contact = false;
        let mut s = Stabilizer::ZERO;
        run(&mut s, Some(&[right, left]), [0.0, -0.1], 50);
        let [roll, pitch] = s.tilt(Side::Right);
        // negative roll lifts the -y edge, negative pitch lifts the toe
        assert!(roll < 0.0 && pitch < 0.0, "{roll} {pitch}");
        assert_eq!(s.tilt(Side::Left), [0.0; 2]);
        run(&mut s, Some(&[right, left]), [0.0, -0.1], 5000);
        let t = StabilizerParams::DEFAULT.tilt_max;
        assert!(s.tilt(Side::Right).iter().all(|v| v.abs() <= t + 1e-15));
    }

    #[test]
    fn without_measurements_everything_leaks_to_zero() {
        let feet = [foot(-0.1, 100.0, [0.1, 0.04]), foot(0.1, 600.0, [0.0; 2])];
        let mut s = Stabilizer::ZERO;
        run(&mut s, Some(&feet), [0.0, 0.0], 200);
        assert!(s.dz() != 0.0 && s.tilt(Side::Right) != [0.0; 2]);
        run(&mut s, None, [0.0, 0.0], 10_000);
        assert!(s.dz().abs() < 1e-6, "{s:?}");
        assert!(s.tilt(Side::Right).iter().all(|v| v.abs() < 1e-6));
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = StabilizerParams::DEFAULT;
        p.torque_damping = 0.0;
        assert_eq!(p.check(), Err(("stabilizer.torque_damping", 0.0)));
        p = StabilizerParams::DEFAULT;
        p.dz_max = f64::NAN;
        assert!(matches!(p.check(), Err(("stabilizer.dz_max", _))));
        assert_eq!(StabilizerParams::DEFAULT.check(), Ok(()));
    }
}
