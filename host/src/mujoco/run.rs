//! A simulation on MuJoCo: the runner of [`crate::sim`] with
//! [`MujocoRobot`] as the joint interface, and the physics metrics:
//!
//! * **fall**: whether and when (pelvis below
//!   [`super::robot::FALL_PELVIS_HEIGHT`], or any contact of the ground
//!   other than the soles);
//! * **ZMP against the support polygon**: the sensor ZMP (F/T sensors,
//!   true sole positions) against the convex hull of the soles the pattern
//!   has on the ground (*planned* support: its support state, at the soles'
//!   actual placements), leaving out the ticks within
//!   [`PhysicsOptions::support_change_window`] of a support change of the
//!   pattern; and, for comparison, against the soles actually carrying load
//!   (more than [`LOADED`] of the weight). Beside it the same count for
//!   the true centre of pressure of MuJoCo's contact forces: the sensor
//!   ZMP is an estimate (the feet's own dynamics are not compensated, as
//!   on the robot), and this tells a foot that really rolled onto its edge
//!   from an estimate that strayed past it;
//! * **ZMP error**: sensor ZMP minus the pattern's reference ZMP while
//!   walking (RMS and largest);
//! * **contact forces**: per foot the largest normal force and the largest
//!   friction use `|f_t| / f_n` while loaded;
//! * **foot slip**, measured at the contacts: while a sole is loaded, the
//!   material point of the sole under its centre of pressure (from
//!   MuJoCo's contact forces on that sole) is followed from one tick to
//!   the next, and its horizontal displacements are summed; the slip is
//!   the largest length of that sum within one loaded period. A foot
//!   rolling about an edge, whose centre of pressure sits on the edge that
//!   stays put, does not slip; a foot sliding does. Beside it, the **sole travel**:
//!   per loaded period, the largest horizontal displacement of the sole
//!   origin from where the period began (slip plus rolling);
//! * **knee μ** (\[P\] eq. 16) of the *measured* knees (encoders) against
//!   the human reference;
//! * **drift**: largest horizontal displacement of the pelvis from its
//!   start (for standing runs);
//! * **servos at their effort limit**: per joint, the share of the walking
//!   ticks whose servo torque is clamped at the joint's URDF effort limit
//!   (the MJCF's `forcerange`), and the share with any leg joint there: a
//!   command the robot's drives cannot follow as fast as it asks;
//! * the physics step's own cost per control tick.
//!
//! After a fall the metrics stop: they describe the run up to the fall
//! (the time series goes on to the end).
use super::model::{self, ModelError, PhysicsParams};
use super::robot::{ContactState, Fall, MujocoRobot, Push};
use crate::recording::Recording;
use crate::sim::{SimError, SimOptions, SimResult, TickRecord, nearest_rank, simulate_on};
use std::time::Instant;
use walkmimic_core::control::balance::{GRAVITY, SupportPolygon};
use walkmimic_core::control::controller::Controller;
use walkmimic_core::metrics::Metrics;
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

/// A servo whose torque reaches this share of its joint's effort limit is
/// at the limit (MuJoCo clamps it to exactly the limit).
pub const EFFORT_SATURATION: f64 = 0.999;

/// A sole carrying more than this fraction of the robot's weight counts as
/// loaded (for the loaded-support polygon, slip and friction use).
pub const LOADED: f64 = 0.05;

/// How a MuJoCo run is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsOptions {
    /// The physics.
    pub physics: PhysicsParams,
    /// Whether the controller gets the measured ZMP (balance feedback).
    pub zmp_feedback: bool,
    /// Whether the controller's foot stabiliser acts on the simulated
    /// foot sensors (default true; see
    /// `walkmimic_core::control::stabilizer`).
    pub stabilizer: bool,
    /// A push on the pelvis.
    pub push: Option<Push>,
    /// A snapshot frame every this many control ticks (0: none).
    pub frame_interval: usize,
    /// Window around a support change of the pattern left out of the ZMP
    /// check (s).
    pub support_change_window: f64,
    /// How long the robot stands on after the run's tail (s, default 2):
    /// the tail ends when the delayed pattern has reached the end of the
    /// recording, which leaves a robot toppling off its last step still
    /// on its feet when the run stops; this shows whether it stands.
    pub rest: f64,
}

impl PhysicsOptions {
    /// `Ok` when the run's times and the push are in range: `rest` and
    /// `support_change_window` finite and non-negative, a push's start and
    /// duration too and its force finite ([`SimError::BadOption`] names
    /// the first that is not). The physics parameters are checked where
    /// the model is built.
    pub fn check(&self) -> Result<(), SimError> {
        crate::sim::check_nonnegative(&[
            ("rest", self.rest),
            ("support_change_window", self.support_change_window),
        ])?;
        if let Some(p) = &self.push {
            crate::sim::check_nonnegative(&[
                ("push.start", p.start),
                ("push.duration", p.duration),
                ("push.ramp", p.ramp),
            ])?;
            if p.ramp > p.duration / 2.0 {
                return Err(SimError::BadOption {
                    name: "push.ramp (more than half the duration)",
                    value: p.ramp,
                });
            }
            let names = ["push.force.x", "push.force.y", "push.force.z"];
            if let Some(k) = (0..3).find(|&k| !p.force[k].is_finite()) {
                return Err(SimError::BadOption {
                    name: names[k],
                    value: p.force[k],
                });
            }
        }
        Ok(())
    }
}

impl Default for PhysicsOptions {
    fn default() -> Self {
        PhysicsOptions {
            physics: PhysicsParams::default(),
            zmp_feedback: true,
            stabilizer: true,
            push: None,
            frame_interval: 20,
            support_change_window: 0.05,
            rest: 2.0,
        }
    }
}

/// One tick of the physics record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsTick {
    /// Time (s).
    pub t: f64,
    /// Whether the controller was walking.
    pub walking: bool,
    /// Sensor ZMP (world), NaN in the air.
    pub zmp_sensor: [f64; 2],
    /// Centre of pressure of the contact forces, NaN in the air.
    pub cop: [f64; 2],
    /// Reference ZMP (NaN while waiting).
    pub zmp_ref: [f64; 2],
    /// Margin of the sensor ZMP to the planned support polygon (m).
    pub margin_planned: f64,
    /// Margin to the polygon of the loaded soles (m).
    pub margin_loaded: f64,
    /// Normal force per sole (N).
    pub normal_force: [f64; 2],
    /// Sole origins (world).
    pub sole: [[f64; 3]; 2],
    /// Pelvis (world).
    pub pelvis: [f64; 3],
    /// Pelvis roll and pitch against gravity (rad, from the IMU).
    pub pelvis_tilt: [f64; 2],
    /// COM (world).
    pub com: [f64; 3],
    /// Measured knee angles (rad).
    pub knee: [f64; 2],
    /// How many leg joints' servos are at their effort limit
    /// ([`EFFORT_SATURATION`]).
    pub effort_saturated: u8,
    /// Wall time of the physics (ns) for this tick.
    pub step_ns: u64,
}

/// The physics metrics of a run (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsMetrics {
    /// The first fall.
    pub fall: Option<Fall>,
    /// Smallest margin of the sensor ZMP to the planned support polygon,
    /// outside the support-change windows (m; negative: outside).
    pub zmp_margin_min_steady: f64,
    /// The same over every tick.
    pub zmp_margin_min: f64,
    /// Time of the smallest steady margin (s).
    pub zmp_margin_min_steady_t: f64,
    /// Ticks (outside the windows) with the sensor ZMP outside the planned
    /// polygon.
    pub zmp_outside_ticks: u64,
    /// Ticks (outside the windows) with the true centre of pressure of the
    /// contact forces outside the planned polygon (or no contact at all).
    pub cop_outside_ticks: u64,
    /// Smallest margin to the loaded soles' polygon (m).
    pub zmp_margin_loaded_min: f64,
    /// RMS of |sensor ZMP − reference ZMP| while walking (m).
    pub zmp_error_rms: f64,
    /// Largest |sensor ZMP − reference ZMP| while walking (m).
    pub zmp_error_max: f64,
    /// Largest normal force per sole (N).
    pub normal_force_max: [f64; 2],
    /// Largest |f_t| / f_n per loaded sole.
    pub friction_use_max: [f64; 2],
    /// Largest slip of a loaded sole at its contacts (m) per foot.
    pub slip_max: [f64; 2],
    /// Largest horizontal travel of a loaded sole's origin within one
    /// loaded period (m) per foot: slip plus rolling on an edge.
    pub sole_travel_max: [f64; 2],
    /// Knee tracking of the measured knees.
    pub knee: Metrics,
    /// Largest horizontal displacement of the pelvis from its start (m).
    pub pelvis_drift_max: f64,
    /// Largest pelvis roll and pitch magnitude against gravity (rad, IMU).
    pub pelvis_tilt_max: [f64; 2],
    /// Largest horizontal displacement of a sole from its start (m).
    pub sole_drift_max: f64,
    /// Largest horizontal displacement of the whole-body COM from its
    /// start (m).
    pub com_drift_max: f64,
    /// Walking ticks counted (up to the fall).
    pub walking_ticks: u64,
    /// Walking ticks with each joint's servo at its effort limit
    /// (controller order).
    pub effort_saturated_ticks: [u64; NQ],
    /// Walking ticks with any leg joint's servo at its effort limit.
    pub effort_saturated_any_ticks: u64,
    /// Physics cost per control tick (ns): median, p99, max.
    pub step_ns: [u64; 3],
    /// Physics steps per control tick.
    pub substeps: usize,
}

impl PhysicsMetrics {
    /// Share of the walking ticks with any servo at its effort limit
    /// (NaN without walking ticks).
    pub fn effort_saturated_share(&self) -> f64 {
        share(self.effort_saturated_any_ticks, self.walking_ticks)
    }

    /// Share of the walking ticks with joint `j`'s servo at its effort
    /// limit (NaN without walking ticks or for no such joint).
    pub fn effort_saturated_share_of(&self, j: usize) -> f64 {
        self.effort_saturated_ticks
            .get(j)
            .map_or(f64::NAN, |&n| share(n, self.walking_ticks))
    }

    /// The largest slip of either foot (m).
    pub fn slip(&self) -> f64 {
        self.slip_max[0].max(self.slip_max[1])
    }
}

/// A MuJoCo run: the runner's result and the physics.
pub struct PhysicsRun {
    /// What [`simulate_on`] returned.
    pub result: SimResult,
    /// The physics metrics.
    pub metrics: PhysicsMetrics,
    /// One record per tick.
    pub ticks: Vec<PhysicsTick>,
    /// The robot at the end (model, frames for snapshots).
    pub robot: MujocoRobot,
    /// The push that was applied.
    pub push: Option<Push>,
    /// Whether the balance feedback was on.
    pub zmp_feedback: bool,
}

/// The robot for `controller` (its initial pose) on the built robot's
/// generated model.
pub fn robot_for(
    controller: &Controller,
    options: &PhysicsOptions,
) -> Result<MujocoRobot, ModelError> {
    let mjcf = model::generate(&model::built_sidecar(), &options.physics)?;
    let (base, q0) = *controller.initial_pose();
    let dt = controller.params().tracker.qp.dt;
    let mut robot = MujocoRobot::new(mjcf, options.physics, &base, &q0, dt)?;
    robot.set_zmp_feedback(options.zmp_feedback);
    robot.set_push(options.push);
    robot.set_frame_interval(options.frame_interval);
    Ok(robot)
}

/// Accumulates the physics metrics tick by tick.
struct Tracker {
    weight: f64,
    m: PhysicsMetrics,
    ticks: Vec<PhysicsTick>,
    start_pelvis: [f64; 2],
    start_com: [f64; 2],
    start_sole: [[f64; 2]; 2],
    loaded_since: [Option<[f64; 2]>; 2],
    // per sole while loaded (see `Slide`)
    cop_slide: [Option<Slide>; 2],
    err2: f64,
    err_n: u64,
    step_times: Vec<u64>,
    // planned margins (t, sensor ZMP's, true centre of pressure's) for the
    // windowed check afterwards
    planned: Vec<(f64, f64, f64)>,
    support: Vec<u8>,
}

/// A loaded sole's slide: last tick's centre of pressure in the sole's
/// axes (from the sole origin) and in the world, and the horizontal slide
/// summed over the loaded period.
#[derive(Clone, Copy)]
struct Slide {
    local: [f64; 3],
    world: [f64; 2],
    total: [f64; 2],
}

fn horizontal(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// |sensor ZMP − reference ZMP| of a walking tick with both known.
fn zmp_error(t: &PhysicsTick) -> Option<f64> {
    (t.walking && t.zmp_sensor[0].is_finite() && t.zmp_ref[0].is_finite())
        .then(|| horizontal(t.zmp_sensor, t.zmp_ref))
}

/// [`PhysicsMetrics::zmp_error_rms`] of a run's `ticks` over the walking
/// ticks before `t_end` only (and, as always, up to the `fall`; NaN
/// without any). Two runs of the same input compare on the span both of
/// them stood through: a run that falls early stops accumulating error
/// where the other goes on walking.
pub fn zmp_error_rms_until(ticks: &[PhysicsTick], fall: Option<&Fall>, t_end: f64) -> f64 {
    let fall = fall.map_or(f64::INFINITY, |f| f.time);
    let (sum, n) = ticks
        .iter()
        .take_while(|t| t.t < t_end && t.t <= fall)
        .filter_map(zmp_error)
        .fold((0.0, 0u64), |(s, n), e| (s + e * e, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

impl PhysicsRun {
    /// [`zmp_error_rms_until`] of this run.
    pub fn zmp_error_rms_until(&self, t_end: f64) -> f64 {
        zmp_error_rms_until(&self.ticks, self.metrics.fall.as_ref(), t_end)
    }
}

impl Tracker {
    fn new(robot: &MujocoRobot, capacity: usize) -> Self {
        let c = robot.contact();
        Tracker {
            weight: robot.model().body_subtreemass()[0] * GRAVITY,
            m: PhysicsMetrics {
                fall: None,
                zmp_margin_min_steady: f64::INFINITY,
                zmp_margin_min: f64::INFINITY,
                zmp_margin_min_steady_t: f64::NAN,
                zmp_outside_ticks: 0,
                cop_outside_ticks: 0,
                zmp_margin_loaded_min: f64::INFINITY,
                zmp_error_rms: f64::NAN,
                zmp_error_max: 0.0,
                normal_force_max: [0.0; 2],
                friction_use_max: [0.0; 2],
                slip_max: [0.0; 2],
                sole_travel_max: [0.0; 2],
                knee: Metrics::new(),
                pelvis_drift_max: 0.0,
                pelvis_tilt_max: [0.0; 2],
                sole_drift_max: 0.0,
                com_drift_max: 0.0,
                walking_ticks: 0,
                effort_saturated_ticks: [0; NQ],
                effort_saturated_any_ticks: 0,
                step_ns: [0; 3],
                substeps: robot.substeps(),
            },
            ticks: Vec::with_capacity(capacity),
            start_pelvis: [c.pelvis[0], c.pelvis[1]],
            start_com: [c.com[0], c.com[1]],
            start_sole: [[c.sole[0][0], c.sole[0][1]], [c.sole[1][0], c.sole[1][1]]],
            loaded_since: [None; 2],
            cop_slide: [None; 2],
            err2: 0.0,
            err_n: 0,
            step_times: Vec::with_capacity(capacity),
            planned: Vec::with_capacity(capacity),
            support: Vec::with_capacity(capacity),
        }
    }

    fn tick(&mut self, rec: &TickRecord, robot: &MujocoRobot, step_ns: u64, dt: f64) {
        self.step_times.push(step_ns);
        let c: &ContactState = robot.contact();
        let nan2 = [f64::NAN; 2];
        let zmp = c.zmp_sensor.unwrap_or(nan2);
        // planned support at the actual sole placements
        let planned = [rec.support != 2, rec.support != 1];
        let soles = |which: [bool; 2]| {
            let v: Vec<_> = (0..2)
                .filter(|&i| which[i])
                .map(|i| {
                    (
                        ROBOT.legs[i].sole,
                        [c.sole[i][0], c.sole[i][1]],
                        c.sole_yaw[i],
                    )
                })
                .collect();
            SupportPolygon::from_soles(&v)
        };
        let planned_polygon = soles(planned);
        let margin_planned = planned_polygon.margin(zmp);
        let margin_cop = c
            .cop
            .map_or(f64::NEG_INFINITY, |p| planned_polygon.margin(p));
        let fz = [c.wrench[0].force[2], c.wrench[1].force[2]];
        let loaded = [fz[0] > LOADED * self.weight, fz[1] > LOADED * self.weight];
        let margin_loaded = if loaded[0] || loaded[1] {
            soles(loaded).margin(zmp)
        } else {
            f64::NAN
        };
        let (q, _) = robot.joints();
        let tilt = robot.pelvis_tilt();
        let knees = [q[ROBOT.legs[0].knee], q[ROBOT.legs[1].knee]];
        let saturated = effort_saturated(&robot.servo_torques());
        self.ticks.push(PhysicsTick {
            t: rec.t,
            walking: rec.walking,
            zmp_sensor: zmp,
            cop: c.cop.unwrap_or(nan2),
            zmp_ref: rec.zmp_ref,
            margin_planned,
            margin_loaded,
            normal_force: fz,
            sole: c.sole,
            pelvis: c.pelvis,
            pelvis_tilt: tilt,
            com: c.com,
            knee: knees,
            effort_saturated: saturated.iter().filter(|&&s| s).count() as u8,
            step_ns,
        });
        if self.m.fall.is_some() {
            // the metrics describe the run up to the fall
            return;
        }
        let m = &mut self.m;
        if margin_planned.is_finite() || zmp[0].is_nan() {
            // NaN ZMP (in the air) counts as outside
            let mp = if zmp[0].is_nan() {
                f64::NEG_INFINITY
            } else {
                margin_planned
            };
            m.zmp_margin_min = m.zmp_margin_min.min(mp);
            self.planned.push((rec.t, mp, margin_cop));
            self.support.push(rec.support);
        }
        if margin_loaded.is_finite() {
            m.zmp_margin_loaded_min = m.zmp_margin_loaded_min.min(margin_loaded);
        }
        if let Some(e) = self.ticks.last().and_then(zmp_error) {
            self.err2 += e * e;
            self.err_n += 1;
            m.zmp_error_max = m.zmp_error_max.max(e);
        }
        for i in 0..2 {
            m.normal_force_max[i] = m.normal_force_max[i].max(fz[i]);
            let sole = [c.sole[i][0], c.sole[i][1]];
            if loaded[i] {
                let f = c.wrench[i].force;
                let ft = (f[0] * f[0] + f[1] * f[1]).sqrt();
                m.friction_use_max[i] = m.friction_use_max[i].max(ft / fz[i]);
                let start = *self.loaded_since[i].get_or_insert(sole);
                m.sole_travel_max[i] = m.sole_travel_max[i].max(horizontal(sole, start));
            } else {
                self.loaded_since[i] = None;
            }
            match (loaded[i], c.foot_cop[i]) {
                (true, Some(cop)) => {
                    let r = nalgebra::Matrix3::from_fn(|a, b| c.sole_axes[i][a][b]);
                    let o = nalgebra::Vector3::from(c.sole[i]);
                    let mut total = [0.0; 2];
                    if let Some(s) = self.cop_slide[i] {
                        // where last tick's contact point of the sole is now
                        let now = o + r * nalgebra::Vector3::from(s.local);
                        total = [
                            s.total[0] + now.x - s.world[0],
                            s.total[1] + now.y - s.world[1],
                        ];
                        m.slip_max[i] = m.slip_max[i].max(horizontal(total, [0.0; 2]));
                    }
                    let local = r.transpose() * (nalgebra::Vector3::new(cop[0], cop[1], 0.0) - o);
                    self.cop_slide[i] = Some(Slide {
                        local: local.into(),
                        world: cop,
                        total,
                    });
                }
                _ => self.cop_slide[i] = None,
            }
            m.sole_drift_max = m.sole_drift_max.max(horizontal(sole, self.start_sole[i]));
        }
        m.com_drift_max = m
            .com_drift_max
            .max(horizontal([c.com[0], c.com[1]], self.start_com));
        m.pelvis_drift_max = m
            .pelvis_drift_max
            .max(horizontal([c.pelvis[0], c.pelvis[1]], self.start_pelvis));
        for (max, t) in m.pelvis_tilt_max.iter_mut().zip(tilt) {
            *max = max.max(t.abs());
        }
        if rec.walking {
            m.walking_ticks += 1;
            for (n, &s) in m.effort_saturated_ticks.iter_mut().zip(&saturated) {
                *n += u64::from(s);
            }
            m.effort_saturated_any_ticks += u64::from(saturated.contains(&true));
            if rec.knee_ref.iter().all(|k| k.is_finite()) {
                m.knee.record_knee_errors(
                    [knees[0] - rec.knee_ref[0], knees[1] - rec.knee_ref[1]],
                    dt,
                );
            }
        }
        if m.fall.is_none() {
            m.fall = robot.fall().cloned();
        }
    }

    fn finish(mut self, window: f64) -> (PhysicsMetrics, Vec<PhysicsTick>) {
        // support changes of the pattern
        let mut changes = Vec::new();
        for k in 1..self.support.len() {
            if self.support[k] != self.support[k - 1] {
                changes.push(self.planned[k].0);
            }
        }
        let mut ci = 0;
        for &(t, margin, margin_cop) in &self.planned {
            while ci < changes.len() && changes[ci] < t - window {
                ci += 1;
            }
            let near = changes.get(ci).is_some_and(|&c| (c - t).abs() <= window);
            if !near {
                if margin < self.m.zmp_margin_min_steady {
                    self.m.zmp_margin_min_steady = margin;
                    self.m.zmp_margin_min_steady_t = t;
                }
                if margin < 0.0 {
                    self.m.zmp_outside_ticks += 1;
                }
                if margin_cop.is_nan() || margin_cop < 0.0 {
                    self.m.cop_outside_ticks += 1;
                }
            }
        }
        if self.err_n > 0 {
            self.m.zmp_error_rms = (self.err2 / self.err_n as f64).sqrt();
        }
        self.step_times.sort_unstable();
        if let (Some(p50), Some(p99), Some(&max)) = (
            nearest_rank(&self.step_times, 0.5),
            nearest_rank(&self.step_times, 0.99),
            self.step_times.last(),
        ) {
            self.m.step_ns = [p50, p99, max];
        }
        (self.m, self.ticks)
    }
}

/// Runs `recording` through a fresh controller on MuJoCo. Needs a large
/// stack: call on a [`crate::sim::run_in_thread`] thread. `observe` sees
/// every tick (with the robot). The controller takes `options.controller`
/// with a physical robot's settings over it
/// ([`ControllerParams::on_physical_robot`](walkmimic_core::control::controller::ControllerParams::on_physical_robot):
/// the stabiliser settings, COM advance, balance gains and swing ramp
/// measured there), the foot stabiliser on or off as `physics.stabilizer`
/// says.
pub fn simulate_mujoco(
    recording: &Recording,
    options: &SimOptions,
    physics: &PhysicsOptions,
    mut observe: impl FnMut(&TickRecord, &MujocoRobot),
) -> Result<PhysicsRun, SimError> {
    physics.check()?;
    let options = &SimOptions {
        tail: options.tail + physics.rest,
        ..*options
    };
    let mut params = options.controller;
    params.on_physical_robot();
    params.tracker.stabilizer.enabled = physics.stabilizer;
    let mut controller = Box::new(Controller::EMPTY);
    controller.init(&params)?;
    let mut robot = robot_for(&controller, physics)
        .map_err(|e| SimError::Joint(crate::joint::JointError::Backend(e.to_string())))?;
    let dt = options.controller.tracker.qp.dt;
    let span = match (recording.samples.first(), recording.samples.last()) {
        (Some(a), Some(b)) => b.time - a.time,
        _ => 0.0,
    };
    let mut tracker = Tracker::new(&robot, ((span + options.tail) / dt) as usize + 2);
    let mut timed = Timed {
        robot: &mut robot,
        last_ns: 0,
    };
    let result = simulate_on(recording, options, &mut controller, &mut timed, |rec, t| {
        tracker.tick(rec, t.robot, t.last_ns, dt);
        observe(rec, t.robot);
    })?;
    let (metrics, ticks) = tracker.finish(physics.support_change_window);
    Ok(PhysicsRun {
        result,
        metrics,
        ticks,
        robot,
        push: physics.push,
        zmp_feedback: physics.zmp_feedback,
    })
}

/// Which joints' servo torques (N m, controller order) are at their
/// joint's effort limit ([`EFFORT_SATURATION`]; a joint without a finite
/// positive limit never is).
pub fn effort_saturated(torque: &[f64; NQ]) -> [bool; NQ] {
    core::array::from_fn(|j| {
        let effort = MODEL.joints[j].limits.effort;
        effort.is_finite() && effort > 0.0 && torque[j].abs() >= EFFORT_SATURATION * effort
    })
}

fn share(n: u64, of: u64) -> f64 {
    if of == 0 {
        f64::NAN
    } else {
        n as f64 / of as f64
    }
}

/// The robot with the wall time of its last `write` (the physics).
struct Timed<'a> {
    robot: &'a mut MujocoRobot,
    last_ns: u64,
}

impl crate::joint::JointInterface for Timed<'_> {
    fn read(&mut self) -> Result<crate::joint::JointState, crate::joint::JointError> {
        self.robot.read()
    }
    fn write(
        &mut self,
        q: &[f64; walkmimic_core::robot::NQ],
    ) -> Result<(), crate::joint::JointError> {
        let start = Instant::now();
        let r = self.robot.write(q);
        self.last_ns = start.elapsed().as_nanos() as u64;
        r
    }
    fn name(&self) -> &str {
        self.robot.name()
    }
}
