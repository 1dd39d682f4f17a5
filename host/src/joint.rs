//! The joint interface: how the host drives a robot (simulated or real).
//!
//! Every backend — the kinematic plant, MuJoCo, EtherCAT — implements
//! [`JointInterface`]: position commands out, encoders and foot sensors in.
//! A simulated backend advances its physics by one control period in
//! [`JointInterface::write`].
use walkmimic_core::control::balance::FootWrench;
use walkmimic_core::robot::NQ;

/// The velocity feed-forward of a joint's position servo, as a fraction of
/// the commanded joint velocity (the difference of consecutive commands over
/// the control period): MuJoCo's servos
/// (`mujoco::PhysicsParams::velocity_feedforward`, where the reasons for
/// 0.85 are) and the EtherCAT drives' velocity offset (0x60B1) by default,
/// so the robot is driven as it was simulated.
pub const DEFAULT_VELOCITY_FEEDFORWARD: f64 = 0.85;

/// What a robot reports each tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Joint positions (rad), controller order.
    pub q: [f64; NQ],
    /// Joint velocities (rad/s).
    pub qd: [f64; NQ],
    /// Foot force/torque sensors, reduced to the sole origins, each in its
    /// sole's own axes, as a sensor in the foot measures (`None` when the
    /// robot has none).
    pub wrenches: Option<[FootWrench; 2]>,
    /// A ZMP the backend computes itself (the kinematic plant's multibody
    /// ZMP), when it has one.
    pub zmp: Option<[f64; 2]>,
}

/// A fault reported by a joint interface.
#[derive(Clone, Debug, PartialEq)]
pub enum JointError {
    /// A command outside the joint's position limits.
    CommandOutOfLimits {
        /// Joint index.
        joint: usize,
        /// The command.
        value: f64,
    },
    /// A non-finite command.
    NotFinite {
        /// Joint index.
        joint: usize,
    },
    /// The backend failed (drive fault, lost link, simulation error).
    Backend(String),
}

impl std::fmt::Display for JointError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JointError::CommandOutOfLimits { joint, value } => {
                write!(f, "command {value} for joint {joint} is outside its limits")
            }
            JointError::NotFinite { joint } => write!(f, "command for joint {joint} is not finite"),
            JointError::Backend(m) => write!(f, "joint interface: {m}"),
        }
    }
}

impl std::error::Error for JointError {}

/// How time passes for a backend: what the live loop does with the
/// periods a stalled machine missed (`lifecycle::runner`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotClock {
    /// Real hardware: time passes whether the loop runs or not, and the
    /// drives hold the last command through a stall. The loop skips the
    /// missed periods: the drives see one command per period they lived,
    /// each within what one period allows (a burst would put several
    /// periods of motion into one drive cycle).
    Wall,
    /// A simulation: its time advances one period per
    /// [`JointInterface::write`] and waits while the loop stalls. The loop
    /// runs the missed periods once it is back (up to a bound), so that the
    /// simulated robot and the controller live every period, in step with
    /// the person's stream, which kept its wall time.
    Steps,
}

/// A robot driven by joint position commands at the control period.
pub trait JointInterface {
    /// The current state.
    fn read(&mut self) -> Result<JointState, JointError>;
    /// Commands joint positions for the next period (a simulation advances
    /// by one period).
    fn write(&mut self, q_cmd: &[f64; NQ]) -> Result<(), JointError>;
    /// A short name for reports.
    fn name(&self) -> &str;
    /// How time passes for this robot; real hardware unless a simulation
    /// says otherwise.
    fn clock(&self) -> RobotClock {
        RobotClock::Wall
    }
}

/// Checks a command against the model's limits (every backend does).
pub fn check_command(q_cmd: &[f64; NQ]) -> Result<(), JointError> {
    for (joint, (&value, j)) in q_cmd
        .iter()
        .zip(walkmimic_core::robot::MODEL.joints.iter())
        .enumerate()
    {
        if !value.is_finite() {
            return Err(JointError::NotFinite { joint });
        }
        if value < j.limits.lower - 1e-12 || value > j.limits.upper + 1e-12 {
            return Err(JointError::CommandOutOfLimits { joint, value });
        }
    }
    Ok(())
}
