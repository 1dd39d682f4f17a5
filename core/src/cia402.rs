//! # CiA 402 drives: the master's side of the device state machine, and
//! the joint ↔ encoder unit conversions
//!
//! A CiA 402 (IEC 61800-7-201) drive reports its state in the *statusword*
//! (object 0x6041) and is driven through the *controlword* (0x6040). The
//! state is the statusword masked:
//!
//! | state                  | mask   | value  |
//! |------------------------|--------|--------|
//! | Not ready to switch on | 0x004F | 0x0000 |
//! | Switch on disabled     | 0x004F | 0x0040 |
//! | Ready to switch on     | 0x006F | 0x0021 |
//! | Switched on            | 0x006F | 0x0023 |
//! | Operation enabled      | 0x006F | 0x0027 |
//! | Quick stop active      | 0x006F | 0x0007 |
//! | Fault reaction active  | 0x004F | 0x000F |
//! | Fault                  | 0x004F | 0x0008 |
//!
//! and the commands are controlword patterns: *shutdown* `0x06`
//! (transitions 2, 6, 8), *switch on* `0x07` (3), *enable operation*
//! `0x0F` (4, 16), *disable operation* `0x07` (5), *disable voltage*
//! `0x00` (7, 9, 10, 12), *quick stop* `0x02` (11), *fault reset* a rising
//! edge of bit 7 (15).
//!
//! [`Drive`] is the master's state machine for one drive, stepped once per
//! cycle with the statusword just received ([`Drive::update`]); it returns
//! the controlword to send. Its [`Goal`] says where to take the drive:
//! `Enabled` walks 2 → 3 → 4 to *operation enabled*; `Disabled` is the
//! orderly shutdown 5 → 6 → 7 (the caller has brought the joint to rest
//! first); `QuickStop` uses 11 and lets the drive decelerate by itself.
//! Faults follow a [`FaultPolicy`]: a bounded number of fault resets (a
//! pulse of bit 7 held for some cycles), after which the drive is
//! reported faulted; a drive that leaves *operation enabled* on its own,
//! a statusword that matches no state, and a transition that takes longer
//! than the policy's timeout are reported as typed [`Cia402Error`]s.
//!
//! [`JointScaling`] converts joint angles to encoder counts and back:
//! `counts = offset + direction · round(q · counts_per_rad)`, with typed
//! errors for NaN and for counts outside `i32`.

/// A drive state (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// Not ready to switch on (initialising).
    NotReadyToSwitchOn,
    /// Switch on disabled.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on (power stage on, no torque).
    SwitchedOn,
    /// Operation enabled (following the targets).
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Fault reaction active.
    FaultReactionActive,
    /// Fault.
    Fault,
}

impl State {
    /// The state a statusword reports, or `None` for a bit pattern that
    /// is no state.
    pub const fn from_statusword(sw: u16) -> Option<State> {
        if sw & 0x004F == 0x0000 {
            Some(State::NotReadyToSwitchOn)
        } else if sw & 0x004F == 0x0040 {
            Some(State::SwitchOnDisabled)
        } else if sw & 0x006F == 0x0021 {
            Some(State::ReadyToSwitchOn)
        } else if sw & 0x006F == 0x0023 {
            Some(State::SwitchedOn)
        } else if sw & 0x006F == 0x0027 {
            Some(State::OperationEnabled)
        } else if sw & 0x006F == 0x0007 {
            Some(State::QuickStopActive)
        } else if sw & 0x004F == 0x000F {
            Some(State::FaultReactionActive)
        } else if sw & 0x004F == 0x0008 {
            Some(State::Fault)
        } else {
            None
        }
    }

    /// A statusword reporting this state (the state bits only, bit 4
    /// "voltage enabled" set where power is on).
    pub const fn statusword(self) -> u16 {
        match self {
            State::NotReadyToSwitchOn => 0x0000,
            State::SwitchOnDisabled => 0x0040,
            State::ReadyToSwitchOn => 0x0031,
            State::SwitchedOn => 0x0033,
            State::OperationEnabled => 0x0037,
            State::QuickStopActive => 0x0017,
            State::FaultReactionActive => 0x001F,
            State::Fault => 0x0008,
        }
    }
}

/// Controlword commands.
pub mod controlword {
    /// Shutdown (transitions 2, 6, 8).
    pub const SHUTDOWN: u16 = 0x0006;
    /// Switch on (3) and disable operation (5).
    pub const SWITCH_ON: u16 = 0x0007;
    /// Disable operation (5).
    pub const DISABLE_OPERATION: u16 = 0x0007;
    /// Enable operation (4, 16).
    pub const ENABLE_OPERATION: u16 = 0x000F;
    /// Disable voltage (7, 9, 10, 12).
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    /// Quick stop (11).
    pub const QUICK_STOP: u16 = 0x0002;
    /// Fault reset bit (15, on its rising edge).
    pub const FAULT_RESET: u16 = 0x0080;
}

/// Statusword bits besides the state.
pub mod statusword {
    /// Warning.
    pub const WARNING: u16 = 1 << 7;
    /// Remote (the drive accepts the controlword).
    pub const REMOTE: u16 = 1 << 9;
    /// Target reached.
    pub const TARGET_REACHED: u16 = 1 << 10;
    /// Internal limit active.
    pub const INTERNAL_LIMIT: u16 = 1 << 11;
    /// Cyclic synchronous modes: the drive follows the target.
    pub const FOLLOWS_TARGET: u16 = 1 << 12;
    /// Following error.
    pub const FOLLOWING_ERROR: u16 = 1 << 13;
}

/// Modes of operation (object 0x6060).
pub mod mode {
    /// Cyclic synchronous position.
    pub const CSP: i8 = 8;
    /// Cyclic synchronous velocity.
    pub const CSV: i8 = 9;
    /// Cyclic synchronous torque.
    pub const CST: i8 = 10;
}

/// Where the master takes a drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    /// To *operation enabled*.
    Enabled,
    /// The orderly shutdown to *switch on disabled*.
    Disabled,
    /// Quick stop (the drive decelerates by itself).
    QuickStop,
}

/// How faults are handled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultPolicy {
    /// Fault resets tried before the drive is reported faulted (0: none).
    pub max_resets: u8,
    /// Cycles the fault-reset bit is held high (the edge is on the first).
    pub reset_pulse_cycles: u16,
    /// Cycles a transition may take before it is a timeout.
    pub transition_timeout_cycles: u32,
}

impl FaultPolicy {
    /// No automatic fault reset; 10 cycles of pulse if asked; transitions
    /// within 1000 cycles (1 s at 1 kHz).
    pub const DEFAULT: FaultPolicy = FaultPolicy {
        max_resets: 0,
        reset_pulse_cycles: 10,
        transition_timeout_cycles: 1000,
    };
}

impl Default for FaultPolicy {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What went wrong with a drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cia402Error {
    /// The statusword matches no state.
    UnknownStatusword {
        /// The statusword.
        statusword: u16,
    },
    /// The drive is in *fault* and no (further) reset is allowed.
    Faulted {
        /// Fault resets tried.
        resets: u8,
    },
    /// The drive left *operation enabled* without being told to.
    LeftOperation {
        /// The state it went to.
        to: State,
    },
    /// A transition took longer than the policy allows.
    Timeout {
        /// The state the drive stayed in.
        state: State,
        /// Cycles waited.
        cycles: u32,
    },
}

impl core::fmt::Display for Cia402Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Cia402Error::UnknownStatusword { statusword } => {
                write!(f, "statusword {statusword:#06x} is no CiA 402 state")
            }
            Cia402Error::Faulted { resets } => {
                write!(f, "drive in fault ({resets} fault resets tried)")
            }
            Cia402Error::LeftOperation { to } => {
                write!(f, "drive left operation enabled by itself (now {to:?})")
            }
            Cia402Error::Timeout { state, cycles } => {
                write!(f, "drive stayed in {state:?} for {cycles} cycles")
            }
        }
    }
}

/// The result of one cycle of [`Drive::update`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// The controlword to send.
    pub controlword: u16,
    /// The drive's state.
    pub state: State,
    /// Whether the goal is reached (for `Enabled`: the drive follows its
    /// targets from this cycle on).
    pub done: bool,
}

/// The master's state machine for one drive (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Drive {
    goal: Goal,
    policy: FaultPolicy,
    state: Option<State>,
    since: u32,
    resets: u8,
    pulse: u16,
    need_low: bool,
    enabled_once: bool,
}

impl Drive {
    /// A drive to take to `goal`.
    pub const fn new(goal: Goal, policy: FaultPolicy) -> Self {
        Drive {
            goal,
            policy,
            state: None,
            since: 0,
            resets: 0,
            pulse: 0,
            need_low: false,
            enabled_once: false,
        }
    }

    /// The goal.
    pub fn goal(&self) -> Goal {
        self.goal
    }

    /// Changes the goal (e.g. `Disabled` for the shutdown).
    pub fn set_goal(&mut self, goal: Goal) {
        if goal != self.goal {
            self.goal = goal;
            self.since = 0;
            self.enabled_once = false;
        }
    }

    /// The last state seen.
    pub fn state(&self) -> Option<State> {
        self.state
    }

    /// Fault resets done so far.
    pub fn resets(&self) -> u8 {
        self.resets
    }

    /// One cycle: the statusword received, the controlword to send.
    pub fn update(&mut self, statusword: u16) -> Result<Step, Cia402Error> {
        let Some(state) = State::from_statusword(statusword) else {
            return Err(Cia402Error::UnknownStatusword { statusword });
        };
        if self.state == Some(state) {
            self.since = self.since.saturating_add(1);
        } else {
            self.since = 0;
        }
        self.state = Some(state);
        use controlword as cw;
        let step = |controlword, done| {
            Ok(Step {
                controlword,
                state,
                done,
            })
        };
        // a fault is handled the same way whatever the goal
        match state {
            State::FaultReactionActive => {
                return self
                    .within_timeout(state)
                    .and(step(cw::DISABLE_VOLTAGE, false));
            }
            State::Fault => {
                if self.pulse > 0 {
                    // holding the reset bit
                    self.pulse -= 1;
                    return step(cw::FAULT_RESET, false);
                }
                if self.need_low {
                    // the next edge needs a low cycle after the held pulse
                    self.need_low = false;
                    return step(cw::DISABLE_VOLTAGE, false);
                }
                if self.goal == Goal::Enabled && self.resets < self.policy.max_resets {
                    self.resets += 1;
                    self.pulse = self.policy.reset_pulse_cycles.saturating_sub(1);
                    self.need_low = true;
                    return step(cw::FAULT_RESET, false);
                }
                if self.goal == Goal::Enabled {
                    return Err(Cia402Error::Faulted {
                        resets: self.resets,
                    });
                }
                // disabled or quick stop: a drive in fault has no torque
                return step(cw::DISABLE_VOLTAGE, true);
            }
            _ => {
                self.pulse = 0;
                self.need_low = false;
            }
        }
        match self.goal {
            Goal::Enabled => {
                if self.enabled_once && state != State::OperationEnabled {
                    return Err(Cia402Error::LeftOperation { to: state });
                }
                match state {
                    State::NotReadyToSwitchOn => {
                        self.within_timeout(state)?;
                        step(cw::DISABLE_VOLTAGE, false)
                    }
                    State::SwitchOnDisabled => {
                        self.within_timeout(state)?;
                        step(cw::SHUTDOWN, false)
                    }
                    State::ReadyToSwitchOn => {
                        self.within_timeout(state)?;
                        step(cw::SWITCH_ON, false)
                    }
                    State::SwitchedOn => {
                        self.within_timeout(state)?;
                        step(cw::ENABLE_OPERATION, false)
                    }
                    State::OperationEnabled => {
                        self.enabled_once = true;
                        step(cw::ENABLE_OPERATION, true)
                    }
                    State::QuickStopActive => {
                        // out through disable voltage (12), then up again
                        self.within_timeout(state)?;
                        step(cw::DISABLE_VOLTAGE, false)
                    }
                    State::FaultReactionActive | State::Fault => step(cw::DISABLE_VOLTAGE, false),
                }
            }
            Goal::Disabled => match state {
                State::OperationEnabled => {
                    self.within_timeout(state)?;
                    step(cw::DISABLE_OPERATION, false)
                }
                State::SwitchedOn => {
                    self.within_timeout(state)?;
                    step(cw::SHUTDOWN, false)
                }
                State::ReadyToSwitchOn | State::QuickStopActive => {
                    self.within_timeout(state)?;
                    step(cw::DISABLE_VOLTAGE, false)
                }
                State::SwitchOnDisabled | State::NotReadyToSwitchOn => {
                    step(cw::DISABLE_VOLTAGE, true)
                }
                State::FaultReactionActive | State::Fault => step(cw::DISABLE_VOLTAGE, true),
            },
            Goal::QuickStop => match state {
                State::OperationEnabled => step(cw::QUICK_STOP, false),
                State::QuickStopActive => {
                    self.within_timeout(state)?;
                    step(cw::QUICK_STOP, false)
                }
                State::SwitchOnDisabled | State::NotReadyToSwitchOn => {
                    step(cw::DISABLE_VOLTAGE, true)
                }
                _ => step(cw::DISABLE_VOLTAGE, false),
            },
        }
    }

    fn within_timeout(&self, state: State) -> Result<(), Cia402Error> {
        if self.since > self.policy.transition_timeout_cycles {
            Err(Cia402Error::Timeout {
                state,
                cycles: self.since,
            })
        } else {
            Ok(())
        }
    }
}

/// A joint's encoder: counts per radian, offset, direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointScaling {
    counts_per_rad: f64,
    offset: i64,
    direction: f64,
}

/// Why a conversion failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScalingError {
    /// Counts per radian not finite and positive.
    BadCountsPerRad(f64),
    /// Direction not +1 or -1.
    BadDirection(i8),
    /// The angle is not finite.
    NotFinite(f64),
    /// The angle maps outside the drive's 32-bit range.
    OutOfRange {
        /// The angle (rad).
        q: f64,
    },
}

impl core::fmt::Display for ScalingError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScalingError::BadCountsPerRad(c) => {
                write!(f, "counts per radian {c} is not positive and finite")
            }
            ScalingError::BadDirection(d) => write!(f, "direction {d} is not +1 or -1"),
            ScalingError::NotFinite(q) => write!(f, "angle {q} is not finite"),
            ScalingError::OutOfRange { q } => {
                write!(
                    f,
                    "angle {q} rad is beyond the drive's 32-bit position range"
                )
            }
        }
    }
}

impl JointScaling {
    /// `counts_per_rad > 0`, the count at `q = 0`, `direction` ±1.
    pub fn new(counts_per_rad: f64, offset: i32, direction: i8) -> Result<Self, ScalingError> {
        if !(counts_per_rad.is_finite() && counts_per_rad > 0.0) {
            return Err(ScalingError::BadCountsPerRad(counts_per_rad));
        }
        let direction = match direction {
            1 => 1.0,
            -1 => -1.0,
            d => return Err(ScalingError::BadDirection(d)),
        };
        Ok(JointScaling {
            counts_per_rad,
            offset: i64::from(offset),
            direction,
        })
    }

    /// Counts per radian.
    pub fn counts_per_rad(&self) -> f64 {
        self.counts_per_rad
    }

    /// The drive position for joint angle `q` (rad).
    pub fn to_counts(&self, q: f64) -> Result<i32, ScalingError> {
        if !q.is_finite() {
            return Err(ScalingError::NotFinite(q));
        }
        let c = libm::round(self.direction * q * self.counts_per_rad);
        // |c| ≤ 2^53 keeps the cast exact; the range check is on i64
        if c.is_nan() || c.abs() >= 9.0e15 {
            return Err(ScalingError::OutOfRange { q });
        }
        i32::try_from(self.offset + c as i64).map_err(|_| ScalingError::OutOfRange { q })
    }

    /// The joint angle (rad) of drive position `counts`.
    pub fn to_rad(&self, counts: i32) -> f64 {
        self.direction * (i64::from(counts) - self.offset) as f64 / self.counts_per_rad
    }

    /// The drive velocity (counts/s) for a joint velocity (rad/s).
    pub fn velocity_to_counts(&self, qd: f64) -> Result<i32, ScalingError> {
        if !qd.is_finite() {
            return Err(ScalingError::NotFinite(qd));
        }
        let c = libm::round(self.direction * qd * self.counts_per_rad);
        if c.is_nan() || c.abs() > i32::MAX as f64 {
            return Err(ScalingError::OutOfRange { q: qd });
        }
        Ok(c as i32)
    }

    /// The joint velocity (rad/s) of a drive velocity (counts/s).
    pub fn velocity_to_rad(&self, counts_per_s: i32) -> f64 {
        self.direction * f64::from(counts_per_s) / self.counts_per_rad
    }
}

#[cfg(test)]
mod tests {
    use super::controlword as cw;
    use super::*;

    const ALL: [State; 8] = [
        State::NotReadyToSwitchOn,
        State::SwitchOnDisabled,
        State::ReadyToSwitchOn,
        State::SwitchedOn,
        State::OperationEnabled,
        State::QuickStopActive,
        State::FaultReactionActive,
        State::Fault,
    ];

    #[test]
    fn statusword_decoding_and_extra_bits() {
        for s in ALL {
            assert_eq!(State::from_statusword(s.statusword()), Some(s));
            // warning, remote, target reached, following bits change nothing
            let extra = statusword::WARNING
                | statusword::REMOTE
                | statusword::TARGET_REACHED
                | statusword::FOLLOWS_TARGET;
            assert_eq!(State::from_statusword(s.statusword() | extra), Some(s));
        }
        // switch on disabled with bit 0 set is no state
        assert_eq!(State::from_statusword(0x0041), None);
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        assert_eq!(
            d.update(0x0041),
            Err(Cia402Error::UnknownStatusword { statusword: 0x0041 })
        );
    }

    /// A drive that obeys controlwords like a CiA 402 device.
    fn respond(state: State, c: u16) -> State {
        use State::*;
        match (state, c) {
            (Fault, c) if c & cw::FAULT_RESET != 0 => SwitchOnDisabled,
            (Fault | FaultReactionActive, _) => state,
            (NotReadyToSwitchOn, _) => SwitchOnDisabled,
            (_, cw::DISABLE_VOLTAGE) => SwitchOnDisabled,
            (SwitchOnDisabled, cw::SHUTDOWN) => ReadyToSwitchOn,
            (ReadyToSwitchOn, cw::SWITCH_ON) => SwitchedOn,
            (SwitchedOn, cw::ENABLE_OPERATION) => OperationEnabled,
            (OperationEnabled, cw::DISABLE_OPERATION) => SwitchedOn,
            (SwitchedOn | OperationEnabled, cw::SHUTDOWN) => ReadyToSwitchOn,
            (OperationEnabled, cw::QUICK_STOP) => QuickStopActive,
            (s, _) => s,
        }
    }

    fn run(d: &mut Drive, mut s: State, cycles: usize) -> (State, Vec<u16>) {
        let mut sent = Vec::new();
        for _ in 0..cycles {
            let step = d.update(s.statusword()).unwrap();
            sent.push(step.controlword);
            if step.done {
                break;
            }
            s = respond(s, step.controlword);
        }
        (s, sent)
    }

    extern crate std;
    use std::vec::Vec;

    #[test]
    fn enable_walks_transitions_2_3_4() {
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        let (s, sent) = run(&mut d, State::NotReadyToSwitchOn, 20);
        assert_eq!(s, State::OperationEnabled);
        assert_eq!(
            sent,
            [
                cw::DISABLE_VOLTAGE,
                cw::SHUTDOWN,
                cw::SWITCH_ON,
                cw::ENABLE_OPERATION,
                cw::ENABLE_OPERATION
            ]
        );
        // stays enabled
        let st = d.update(State::OperationEnabled.statusword()).unwrap();
        assert!(st.done && st.controlword == cw::ENABLE_OPERATION);
    }

    #[test]
    fn orderly_shutdown_walks_transitions_5_6_7() {
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        let (s, _) = run(&mut d, State::SwitchOnDisabled, 20);
        d.set_goal(Goal::Disabled);
        let (s, sent) = run(&mut d, s, 20);
        assert_eq!(s, State::SwitchOnDisabled);
        assert_eq!(
            sent,
            [
                cw::DISABLE_OPERATION,
                cw::SHUTDOWN,
                cw::DISABLE_VOLTAGE,
                cw::DISABLE_VOLTAGE
            ]
        );
    }

    #[test]
    fn quick_stop_uses_transition_11_then_waits_for_the_drive() {
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        let (s, _) = run(&mut d, State::SwitchOnDisabled, 20);
        d.set_goal(Goal::QuickStop);
        let st = d.update(s.statusword()).unwrap();
        assert_eq!(st.controlword, cw::QUICK_STOP);
        let st = d.update(State::QuickStopActive.statusword()).unwrap();
        assert_eq!((st.controlword, st.done), (cw::QUICK_STOP, false));
        // the drive finished its quick stop and disabled itself
        let st = d.update(State::SwitchOnDisabled.statusword()).unwrap();
        assert!(st.done);
        // enabling again from quick stop goes out through disable voltage (12)
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        let st = d.update(State::QuickStopActive.statusword()).unwrap();
        assert_eq!(st.controlword, cw::DISABLE_VOLTAGE);
    }

    #[test]
    fn a_fault_without_reset_policy_is_reported() {
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        let st = d.update(State::FaultReactionActive.statusword()).unwrap();
        assert_eq!((st.controlword, st.done), (cw::DISABLE_VOLTAGE, false));
        assert_eq!(
            d.update(State::Fault.statusword()),
            Err(Cia402Error::Faulted { resets: 0 })
        );
        // when disabling, a fault is a stopped drive
        let mut d = Drive::new(Goal::Disabled, FaultPolicy::DEFAULT);
        assert!(d.update(State::Fault.statusword()).unwrap().done);
    }

    #[test]
    fn fault_reset_pulses_bit_7_and_gives_up_after_the_policy() {
        let policy = FaultPolicy {
            max_resets: 2,
            reset_pulse_cycles: 3,
            transition_timeout_cycles: 100,
        };
        let mut d = Drive::new(Goal::Enabled, policy);
        // the drive stays in fault whatever we do
        let mut sent = Vec::new();
        let mut err = None;
        for _ in 0..20 {
            match d.update(State::Fault.statusword()) {
                Ok(s) => sent.push(s.controlword),
                Err(e) => {
                    err = Some(e);
                    break;
                }
            }
        }
        assert_eq!(err, Some(Cia402Error::Faulted { resets: 2 }));
        // two pulses of 3 cycles, a low cycle between them (a new edge)
        assert_eq!(
            sent,
            [
                cw::FAULT_RESET,
                cw::FAULT_RESET,
                cw::FAULT_RESET,
                cw::DISABLE_VOLTAGE,
                cw::FAULT_RESET,
                cw::FAULT_RESET,
                cw::FAULT_RESET,
                cw::DISABLE_VOLTAGE,
            ]
        );
        // a drive that clears on reset comes back up (transition 15)
        let mut d = Drive::new(Goal::Enabled, policy);
        let (s, sent) = run(&mut d, State::Fault, 30);
        assert_eq!(s, State::OperationEnabled);
        assert_eq!(sent[0], cw::FAULT_RESET);
        assert_eq!(d.resets(), 1);
    }

    #[test]
    fn leaving_operation_by_itself_is_an_error() {
        let mut d = Drive::new(Goal::Enabled, FaultPolicy::DEFAULT);
        run(&mut d, State::SwitchOnDisabled, 20);
        assert_eq!(
            d.update(State::SwitchOnDisabled.statusword()),
            Err(Cia402Error::LeftOperation {
                to: State::SwitchOnDisabled
            })
        );
    }

    #[test]
    fn a_transition_that_never_happens_times_out() {
        let policy = FaultPolicy {
            transition_timeout_cycles: 5,
            ..FaultPolicy::DEFAULT
        };
        for stuck in [
            State::NotReadyToSwitchOn,
            State::SwitchOnDisabled,
            State::ReadyToSwitchOn,
            State::SwitchedOn,
            State::QuickStopActive,
            State::FaultReactionActive,
        ] {
            let mut d = Drive::new(Goal::Enabled, policy);
            let mut r = Ok(());
            for _ in 0..10 {
                if let Err(e) = d.update(stuck.statusword()) {
                    r = Err(e);
                    break;
                }
            }
            assert_eq!(
                r,
                Err(Cia402Error::Timeout {
                    state: stuck,
                    cycles: 6
                }),
                "{stuck:?}"
            );
        }
        let mut d = Drive::new(Goal::Disabled, policy);
        let mut last = Ok(());
        for _ in 0..10 {
            if let Err(e) = d.update(State::OperationEnabled.statusword()) {
                last = Err(e);
                break;
            }
        }
        assert!(matches!(last, Err(Cia402Error::Timeout { .. })));
    }

    #[test]
    fn scaling_round_trips_with_offset_and_direction() {
        let s = JointScaling::new(524_288.0 / (2.0 * core::f64::consts::PI), 1000, -1).unwrap();
        for k in -100..=100 {
            let q = k as f64 * 0.0314;
            let c = s.to_counts(q).unwrap();
            assert!((s.to_rad(c) - q).abs() <= 0.5 / s.counts_per_rad() + 1e-15);
        }
        assert_eq!(s.to_counts(0.0), Ok(1000));
        assert!(s.to_counts(0.1).unwrap() < 1000, "direction -1");
        assert_eq!(
            s.velocity_to_rad(s.velocity_to_counts(1.0).unwrap())
                .signum(),
            1.0
        );
        assert!(matches!(
            s.to_counts(f64::NAN),
            Err(ScalingError::NotFinite(_))
        ));
        assert_eq!(s.to_counts(1e6), Err(ScalingError::OutOfRange { q: 1e6 }));
        assert_eq!(
            s.to_counts(1e300),
            Err(ScalingError::OutOfRange { q: 1e300 })
        );
        assert!(matches!(
            s.velocity_to_counts(f64::INFINITY),
            Err(ScalingError::NotFinite(_))
        ));
        assert_eq!(
            JointScaling::new(0.0, 0, 1),
            Err(ScalingError::BadCountsPerRad(0.0))
        );
        assert_eq!(
            JointScaling::new(1.0, 0, 0),
            Err(ScalingError::BadDirection(0))
        );
        assert!(JointScaling::new(f64::NAN, 0, 1).is_err());
    }
}
