//! The EtherCAT joint interface (cargo feature `ethercat`), on the
//! [ethercrab](https://docs.rs/ethercrab) MainDevice.
//!
//! One CiA 402 drive per leg joint, each in cyclic synchronous position
//! mode (CSP, 0x6060 = 8). Which drive is which joint, its identity, its
//! encoder counts per radian, offset and direction come from the robot
//! sidecar's `[ethercat]` section (see `robots/README.md`). Start-up
//! ([`EthercatRobot::connect`]):
//!
//! 1. INIT → PRE-OP; every SubDevice the sidecar names must be at its ring
//!    position with its vendor id and product code;
//! 2. PDO mapping by CoE in PRE-OP: RxPDO 0x1600 = controlword 0x6040,
//!    target position 0x607A, velocity offset 0x60B1, mode 0x6060; TxPDO
//!    0x1A00 = statusword 0x6041, position actual 0x6064, velocity actual
//!    0x606C, mode display 0x6061 (11 bytes each way), assigned to SM2/SM3
//!    (0x1C12/0x1C13); mode 0x6060 = CSP;
//! 3. with distributed clocks ([`EthercatConfig::dc`]): SYNC0 on the
//!    control period, process data half a period after it;
//! 4. SAFE-OP → OP, then the CiA 402 state machine of every drive
//!    ([`walkmimic_core::cia402::Drive`]) up to *operation enabled*, the
//!    target held at the measured position all along (no jump on enable).
//!
//! Each cycle ([`JointInterface::write`]): targets in counts
//! ([`JointScaling::to_counts`]) and, as velocity offset, the fraction
//! [`EthercatConfig::velocity_feedforward`] of the commanded velocity (this
//! target less the last, over the period; zero while the drives hold) in
//! counts per second, one process-data exchange, the working
//! counter checked against its expected value (3 per drive: read and
//! write), every statusword through its drive's state machine. A drive
//! fault, a drive leaving *operation enabled*, or a wrong working counter is
//! reported once as [`JointError::Backend`] (the lifecycle then stops the
//! robot through the other drives); a faulted drive is reset only as the
//! sidecar's `fault_resets` allows. [`EthercatRobot::shutdown`] is the
//! orderly way out: every drive disabled (CiA 402 transitions 5, 6, 7), then
//! the ring to INIT.
//!
//! The frames go out through ethercrab's raw-socket task on an interface,
//! or through a [`replay`] of a recorded capture (the tests in CI).
pub mod replay;

use crate::joint::{JointError, JointInterface, JointState};
use ethercrab::subdevice_group::{DcConfiguration, HasDc, Op};
use ethercrab::{
    DcSync, MainDevice, MainDeviceConfig, PduStorage, RegisterAddress, SubDeviceGroup, Timeouts,
};
use std::time::Duration;
use walkmimic_core::cia402::{self, Drive, FaultPolicy, Goal, JointScaling};
use walkmimic_core::robot::{MODEL, NQ};

/// Most SubDevices on the ring.
pub const MAX_SUBDEVICES: usize = 32;
/// Process image bytes.
pub const PDI_LEN: usize = MAX_SUBDEVICES * 16;
const MAX_FRAMES: usize = 16;
const MAX_PDU_DATA: usize = PduStorage::element_size(1100);

/// Output bytes per drive: controlword (u16), target position (i32),
/// velocity offset (i32), mode (i8), little-endian in this order.
pub const OUT_LEN: usize = 11;
/// Input bytes per drive: statusword (u16), position actual (i32), velocity
/// actual (i32), mode display (i8).
pub const IN_LEN: usize = 11;

/// One joint's drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveConfig {
    /// Ring position (0 = first SubDevice).
    pub position: u16,
    /// Expected vendor id.
    pub vendor_id: u32,
    /// Expected product code.
    pub product_code: u32,
    /// Encoder scaling.
    pub scaling: JointScaling,
}

/// How the backend runs.
#[derive(Clone, Debug, PartialEq)]
pub struct EthercatConfig {
    /// Per joint (controller order).
    pub drives: [DriveConfig; NQ],
    /// Control period.
    pub period: Duration,
    /// Distributed clocks with SYNC0 on the period.
    pub dc: bool,
    /// Fault handling of the drives.
    pub faults: FaultPolicy,
    /// The velocity offset sent with each target, as a fraction in [0, 1]
    /// of the commanded joint velocity (sidecar
    /// `[ethercat] velocity_feedforward`; default
    /// [`crate::joint::DEFAULT_VELOCITY_FEEDFORWARD`], as the MuJoCo servos).
    pub velocity_feedforward: f64,
    /// Cycles allowed for the drives to reach *operation enabled*.
    pub enable_cycles: u32,
    /// How long one frame may take to come back (default 100 ms; an
    /// emulated ring on a virtual machine needs more).
    pub pdu_timeout: Duration,
    /// How long a state change (e.g. SAFE-OP to OP) may take.
    pub state_timeout: Duration,
    /// Run the frame I/O thread under `SCHED_FIFO` at this priority (it
    /// serves the control thread, so it should be real-time, below it).
    /// The thread sets it on itself before its first frame;
    /// [`EthercatRobot::io_priority`] tells how that went.
    pub io_priority: Option<i32>,
}

impl EthercatConfig {
    /// From a sidecar's `[ethercat]` section.
    pub fn from_sidecar(
        spec: &walkmimic_codegen::sidecar::EthercatSpec,
        period: Duration,
    ) -> Result<Self, String> {
        let mut drives = Vec::with_capacity(NQ);
        for j in MODEL.joints.iter() {
            let d = spec
                .joints
                .get(j.name)
                .ok_or_else(|| format!("[ethercat]: joint {} has no drive", j.name))?;
            let scaling = JointScaling::new(d.counts_per_rad, d.offset, d.direction)
                .map_err(|e| format!("[ethercat.joints.{}]: {e}", j.name))?;
            drives.push(DriveConfig {
                position: d.position,
                vendor_id: d.vendor_id,
                product_code: d.product_code,
                scaling,
            });
        }
        let drives: [DriveConfig; NQ] = drives
            .try_into()
            .map_err(|_| "[ethercat]: wrong number of drives".to_string())?;
        Ok(EthercatConfig {
            drives,
            period,
            dc: true,
            faults: FaultPolicy {
                max_resets: spec.fault_resets,
                ..FaultPolicy::DEFAULT
            },
            velocity_feedforward: spec
                .velocity_feedforward
                .unwrap_or(crate::joint::DEFAULT_VELOCITY_FEEDFORWARD),
            enable_cycles: 3000,
            pdu_timeout: Duration::from_millis(100),
            state_timeout: Duration::from_secs(5),
            io_priority: None,
        })
    }
}

/// Where the frames go.
pub enum Transport {
    /// A network interface (raw socket; needs CAP_NET_RAW).
    Interface(String),
    /// A recorded capture replayed (see [`replay`]).
    Replay(replay::Capture),
}

fn backend(m: impl std::fmt::Display) -> JointError {
    JointError::Backend(m.to_string())
}

/// Counters of the cyclic exchange.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct EthercatStats {
    /// Process-data cycles.
    pub cycles: u64,
    /// Cycles with a wrong working counter.
    pub wkc_errors: u64,
    /// The expected working counter.
    pub expected_wkc: u16,
    /// The last working counter.
    pub last_wkc: u16,
}

type Group<DC> = SubDeviceGroup<MAX_SUBDEVICES, PDI_LEN, ethercrab::DefaultLock, Op, DC>;

/// The ring in OP, with or without distributed clocks.
enum Ring {
    Plain(Group<ethercrab::subdevice_group::NoDc>),
    Dc(Group<HasDc>),
}

/// Largest SubDevice clock deviation (ns) before SYNC0 is started.
pub const DC_ALIGNED_NS: u32 = 1_000;

/// The running EtherCAT robot (see the [module docs](self)).
pub struct EthercatRobot {
    maindevice: &'static MainDevice<'static>,
    group: Option<Ring>,
    cfg: EthercatConfig,
    /// Group index of each joint's SubDevice.
    slot: [usize; NQ],
    drives: [Drive; NQ],
    controlword: [u16; NQ],
    target: [i32; NQ],
    velocity_offset: [i32; NQ],
    /// The last command (rad): the measured position while holding.
    command: [f64; NQ],
    q: [f64; NQ],
    qd: [f64; NQ],
    stats: EthercatStats,
    fault_reported: bool,
    replay_done: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    io: Option<std::thread::JoinHandle<()>>,
    io_priority: Option<crate::rt::thread::PriorityOutcome>,
}

fn block_on<F: std::future::Future>(f: F) -> F::Output {
    futures_lite::future::block_on(f)
}

impl EthercatRobot {
    /// Brings the ring up and every drive to *operation enabled* holding
    /// its measured position (see the [module docs](self)).
    pub fn connect(cfg: EthercatConfig, transport: Transport) -> Result<Self, JointError> {
        if !(0.0..=1.0).contains(&cfg.velocity_feedforward) {
            return Err(backend(format!(
                "velocity_feedforward {} is not a fraction in [0, 1]",
                cfg.velocity_feedforward
            )));
        }
        // one PDU storage per connection, kept for the process's life
        let storage: &'static PduStorage<MAX_FRAMES, MAX_PDU_DATA> =
            Box::leak(Box::new(PduStorage::new()));
        let (tx, rx, pdu_loop) = storage
            .try_split()
            .map_err(|_| backend("PDU storage already in use"))?;
        let maindevice: &'static MainDevice<'static> = Box::leak(Box::new(MainDevice::new(
            pdu_loop,
            Timeouts {
                wait_loop_delay: Duration::from_millis(2),
                mailbox_response: Duration::from_millis(1000).max(cfg.pdu_timeout * 4),
                pdu: cfg.pdu_timeout,
                state_transition: cfg.state_timeout,
                eeprom: cfg.pdu_timeout.max(Duration::from_millis(10)),
                ..Timeouts::default()
            },
            MainDeviceConfig::default(),
        )));
        let mut replay_done = None;
        let mut io_priority = None;
        let io = match transport {
            Transport::Interface(iface) => {
                let task = ethercrab::std::tx_rx_task(&iface, tx, rx)
                    .map_err(|e| backend(format!("EtherCAT on {iface}: {e}")))?;
                let (h, set) = crate::rt::thread::spawn_with_priority(
                    "ethercat-io",
                    cfg.io_priority,
                    move || {
                        let _ = block_on(task);
                    },
                )
                .map_err(backend)?;
                io_priority = set;
                h
            }
            Transport::Replay(capture) => {
                let (h, done) = replay::spawn(capture, tx, rx).map_err(backend)?;
                replay_done = Some(done);
                h
            }
        };
        // deterministic EtherCAT time for the start-up (replayable)
        let group = block_on(maindevice.init_single_group::<MAX_SUBDEVICES, PDI_LEN>(|| 0))
            .map_err(|e| backend(format!("EtherCAT init: {e}")))?;
        // identities and the PDO mapping
        let mut slot = [0usize; NQ];
        for (j, d) in cfg.drives.iter().enumerate() {
            let sd = group
                .subdevice(maindevice, d.position as usize)
                .map_err(|e| {
                    backend(format!(
                        "joint {}: no SubDevice at ring position {}: {e}",
                        MODEL.joints[j].name, d.position
                    ))
                })?;
            let id = sd.identity();
            if id.vendor_id != d.vendor_id || id.product_id != d.product_code {
                return Err(backend(format!(
                    "joint {}: SubDevice {} at ring position {} is vendor {:#x} product {:#x}, the sidecar says vendor {:#x} product {:#x}",
                    MODEL.joints[j].name,
                    sd.name(),
                    d.position,
                    id.vendor_id,
                    id.product_id,
                    d.vendor_id,
                    d.product_code
                )));
            }
            slot[j] = d.position as usize;
        }
        for (j, d) in cfg.drives.iter().enumerate() {
            let sd = group
                .subdevice(maindevice, d.position as usize)
                .map_err(backend)?;
            let name = MODEL.joints[j].name;
            let sdo =
                |e: ethercrab::error::Error| backend(format!("joint {name}: PDO mapping: {e}"));
            block_on(async {
                sd.sdo_write(0x1C12, 0, 0u8).await?;
                sd.sdo_write(0x1C13, 0, 0u8).await?;
                sd.sdo_write(0x1600, 0, 0u8).await?;
                sd.sdo_write(0x1600, 1, 0x6040_0010u32).await?;
                sd.sdo_write(0x1600, 2, 0x607A_0020u32).await?;
                sd.sdo_write(0x1600, 3, 0x60B1_0020u32).await?;
                sd.sdo_write(0x1600, 4, 0x6060_0008u32).await?;
                sd.sdo_write(0x1600, 0, 4u8).await?;
                sd.sdo_write(0x1A00, 0, 0u8).await?;
                sd.sdo_write(0x1A00, 1, 0x6041_0010u32).await?;
                sd.sdo_write(0x1A00, 2, 0x6064_0020u32).await?;
                sd.sdo_write(0x1A00, 3, 0x606C_0020u32).await?;
                sd.sdo_write(0x1A00, 4, 0x6061_0008u32).await?;
                sd.sdo_write(0x1A00, 0, 4u8).await?;
                sd.sdo_write(0x1C12, 1, 0x1600u16).await?;
                sd.sdo_write(0x1C12, 0, 1u8).await?;
                sd.sdo_write(0x1C13, 1, 0x1A00u16).await?;
                sd.sdo_write(0x1C13, 0, 1u8).await?;
                sd.sdo_write(0x6060, 0, cia402::mode::CSP).await
            })
            .map_err(sdo)?;
        }
        let mut group = group;
        let ring = if cfg.dc {
            for mut sd in group.iter_mut(maindevice) {
                sd.set_dc_sync(DcSync::Sync0);
            }
            let group = block_on(group.into_pre_op_pdi(maindevice))
                .map_err(|e| backend(format!("EtherCAT PRE-OP process data: {e}")))?;
            // align the SubDevice clocks (static drift compensation frames)
            let mut aligned = false;
            for _ in 0..2000 {
                block_on(group.tx_rx_sync_system_time(maindevice))
                    .map_err(|e| backend(format!("EtherCAT DC alignment: {e}")))?;
                let mut worst = 0u32;
                for sd in group.iter(maindevice) {
                    let v: u32 =
                        block_on(sd.register_read::<u32>(RegisterAddress::DcSystemTimeDifference))
                            .map_err(|e| backend(format!("EtherCAT DC deviation: {e}")))?;
                    // sign-magnitude: the top bit is the sign
                    worst = worst.max(v & 0x7FFF_FFFF);
                }
                if worst < DC_ALIGNED_NS {
                    aligned = true;
                    break;
                }
            }
            if !aligned {
                return Err(backend("EtherCAT DC: the SubDevice clocks did not align"));
            }
            let group = block_on(group.configure_dc_sync(
                maindevice,
                DcConfiguration {
                    start_delay: Duration::from_millis(100),
                    sync0_period: cfg.period,
                    sync0_shift: cfg.period / 2,
                },
            ))
            .map_err(|e| backend(format!("EtherCAT DC SYNC0: {e}")))?;
            let group = block_on(group.into_safe_op(maindevice))
                .map_err(|e| backend(format!("EtherCAT PRE-OP -> SAFE-OP: {e}")))?;
            let group = block_on(group.request_into_op(maindevice))
                .map_err(|e| backend(format!("EtherCAT SAFE-OP -> OP: {e}")))?;
            let mut op = false;
            for _ in 0..10_000 {
                let r = block_on(group.tx_rx_dc(maindevice))
                    .map_err(|e| backend(format!("EtherCAT cycle: {e}")))?;
                if r.all_op() {
                    op = true;
                    break;
                }
                std::thread::sleep(cfg.period);
            }
            if !op {
                return Err(backend("EtherCAT: the SubDevices did not all reach OP"));
            }
            Ring::Dc(group)
        } else {
            Ring::Plain(
                block_on(group.into_op(maindevice))
                    .map_err(|e| backend(format!("EtherCAT PRE-OP -> OP: {e}")))?,
            )
        };
        for (j, &s) in slot.iter().enumerate() {
            let sd = ring.subdevice(maindevice, s).map_err(backend)?;
            let io = sd.io_raw();
            let (i, o) = (io.inputs(), io.outputs());
            if i.len() < IN_LEN || o.len() < OUT_LEN {
                return Err(backend(format!(
                    "joint {}: process image of {} in / {} out bytes, expected {IN_LEN} / {OUT_LEN}",
                    MODEL.joints[j].name,
                    i.len(),
                    o.len()
                )));
            }
        }
        let expected_wkc = 3 * ring.len() as u16;
        let mut robot = EthercatRobot {
            maindevice,
            group: Some(ring),
            drives: [Drive::new(Goal::Enabled, cfg.faults); NQ],
            cfg,
            slot,
            controlword: [cia402::controlword::DISABLE_VOLTAGE; NQ],
            target: [0; NQ],
            velocity_offset: [0; NQ],
            command: [0.0; NQ],
            q: [0.0; NQ],
            qd: [0.0; NQ],
            stats: EthercatStats {
                expected_wkc,
                ..EthercatStats::default()
            },
            fault_reported: false,
            replay_done,
            io: Some(io),
            io_priority,
        };
        // enable every drive, holding the measured position
        for _ in 0..robot.cfg.enable_cycles {
            if robot.cycle(true)? {
                return Ok(robot);
            }
            std::thread::sleep(robot.cfg.period);
        }
        Err(backend(format!(
            "the drives did not reach operation enabled in {} cycles (states {:?})",
            robot.cfg.enable_cycles,
            robot.drives.map(|d| d.state())
        )))
    }

    /// The outcome of [`EthercatConfig::io_priority`]: `None` when none was
    /// asked for (or the transport is a replay), else the priority the I/O
    /// thread runs at or why it could not.
    pub fn io_priority(&self) -> Option<&crate::rt::thread::PriorityOutcome> {
        self.io_priority.as_ref()
    }

    /// The exchange counters.
    pub fn stats(&self) -> EthercatStats {
        self.stats
    }

    /// The drives' states.
    pub fn drive_states(&self) -> [Option<cia402::State>; NQ] {
        self.drives.map(|d| d.state())
    }

    /// One process-data cycle: outputs, exchange, working counter, inputs,
    /// state machines. `hold` sets every target to the measured position.
    /// Returns whether every drive reached its goal.
    fn cycle(&mut self, hold: bool) -> Result<bool, JointError> {
        let group = self
            .group
            .as_ref()
            .ok_or_else(|| backend("the ring is shut down"))?;
        for (j, &s) in self.slot.iter().enumerate() {
            let sd = group.subdevice(self.maindevice, s).map_err(backend)?;
            let mut o = sd.outputs_raw_mut();
            let cw = self.controlword[j].to_le_bytes();
            let tp = self.target[j].to_le_bytes();
            let vo = if hold { 0 } else { self.velocity_offset[j] }.to_le_bytes();
            if let Some(b) = o.get_mut(0..OUT_LEN) {
                b[0..2].copy_from_slice(&cw);
                b[2..6].copy_from_slice(&tp);
                b[6..10].copy_from_slice(&vo);
                b[10] = cia402::mode::CSP as u8;
            }
        }
        let wkc = group.tx_rx(self.maindevice)?;
        self.stats.cycles += 1;
        self.stats.last_wkc = wkc;
        let mut err: Option<String> = None;
        if wkc != self.stats.expected_wkc {
            self.stats.wkc_errors += 1;
            err = Some(format!(
                "working counter {} instead of {}",
                wkc, self.stats.expected_wkc
            ));
        }
        let mut all_done = true;
        for (j, &s) in self.slot.iter().enumerate() {
            let sd = group.subdevice(self.maindevice, s).map_err(backend)?;
            let i = sd.inputs_raw();
            let (sw, pos, vel) = match i.get(0..10) {
                Some(b) => (
                    u16::from_le_bytes([b[0], b[1]]),
                    i32::from_le_bytes([b[2], b[3], b[4], b[5]]),
                    i32::from_le_bytes([b[6], b[7], b[8], b[9]]),
                ),
                None => (0, 0, 0),
            };
            let scaling = &self.cfg.drives[j].scaling;
            self.q[j] = scaling.to_rad(pos);
            self.qd[j] = scaling.velocity_to_rad(vel);
            if hold {
                self.target[j] = pos;
                self.command[j] = self.q[j];
            }
            match self.drives[j].update(sw) {
                Ok(step) => {
                    self.controlword[j] = step.controlword;
                    all_done &= step.done;
                }
                Err(e) => {
                    all_done = false;
                    self.controlword[j] = cia402::controlword::DISABLE_VOLTAGE;
                    if err.is_none() {
                        err = Some(format!("joint {}: {e}", MODEL.joints[j].name));
                    }
                }
            }
        }
        match err {
            Some(m) if !self.fault_reported => {
                self.fault_reported = true;
                Err(backend(m))
            }
            _ => Ok(all_done),
        }
    }

    /// The orderly shutdown: every drive disabled (transitions 5, 6, 7)
    /// holding its position, then the ring to INIT.
    pub fn shutdown(&mut self) -> Result<(), JointError> {
        for d in self.drives.iter_mut() {
            d.set_goal(Goal::Disabled);
        }
        self.fault_reported = true; // faults no longer matter
        let mut done = false;
        for _ in 0..self.cfg.enable_cycles {
            if self.cycle(true)? {
                done = true;
                break;
            }
            std::thread::sleep(self.cfg.period);
        }
        if let Some(g) = self.group.take() {
            let md = self.maindevice;
            block_on(async {
                match g {
                    Ring::Plain(g) => {
                        let g = g.into_safe_op(md).await?;
                        let g = g.into_pre_op(md).await?;
                        g.into_init(md).await.map(|_| ())
                    }
                    Ring::Dc(g) => {
                        let g = g.into_safe_op(md).await?;
                        let g = g.into_pre_op(md).await?;
                        g.into_init(md).await.map(|_| ())
                    }
                }
            })
            .map_err(|e| backend(format!("EtherCAT OP -> INIT: {e}")))?;
        }
        if let Some(d) = &self.replay_done {
            d.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        if let Some(h) = self.io.take()
            && self.replay_done.is_some()
        {
            let _ = h.join();
        }
        if done {
            Ok(())
        } else {
            Err(backend("the drives did not all disable"))
        }
    }
}

impl Ring {
    fn subdevice<'a>(
        &'a self,
        md: &'a MainDevice<'a>,
        index: usize,
    ) -> Result<
        ethercrab::SubDeviceRef<'a, ethercrab::SubDevicePdi<'a, PDI_LEN, ethercrab::DefaultLock>>,
        ethercrab::error::Error,
    > {
        match self {
            Ring::Plain(g) => g.subdevice(md, index),
            Ring::Dc(g) => g.subdevice(md, index),
        }
    }

    fn len(&self) -> usize {
        match self {
            Ring::Plain(g) => g.len(),
            Ring::Dc(g) => g.len(),
        }
    }

    /// One exchange; the working counter.
    fn tx_rx(&self, md: &'static MainDevice<'static>) -> Result<u16, JointError> {
        let r = match self {
            Ring::Plain(g) => block_on(g.tx_rx(md)).map(|r| r.working_counter),
            Ring::Dc(g) => block_on(g.tx_rx_dc(md)).map(|r| r.working_counter),
        };
        r.map_err(|e| backend(format!("EtherCAT cycle: {e}")))
    }
}

impl JointInterface for EthercatRobot {
    fn read(&mut self) -> Result<JointState, JointError> {
        Ok(JointState {
            q: self.q,
            qd: self.qd,
            wrenches: None,
            zmp: None,
        })
    }

    fn write(&mut self, q_cmd: &[f64; NQ]) -> Result<(), JointError> {
        // Within the limits, or (a robot found outside them) no further out
        // than it is: the shaper brings it back in.
        for (joint, (&value, j)) in q_cmd.iter().zip(MODEL.joints.iter()).enumerate() {
            if !value.is_finite() {
                return Err(JointError::NotFinite { joint });
            }
            let q = self.q[joint];
            let (lo, hi) = (j.limits.lower.min(q), j.limits.upper.max(q));
            if value < lo - 1e-9 || value > hi + 1e-9 {
                return Err(JointError::CommandOutOfLimits { joint, value });
            }
        }
        let (f, dt) = (self.cfg.velocity_feedforward, self.cfg.period.as_secs_f64());
        let (mut target, mut offset) = ([0i32; NQ], [0i32; NQ]);
        for (j, &q) in q_cmd.iter().enumerate() {
            let scaling = &self.cfg.drives[j].scaling;
            let name = MODEL.joints[j].name;
            // the commanded velocity: from the last command (the held
            // position right after enabling)
            let qd_cmd = (q - self.command[j]) / dt;
            offset[j] = scaling
                .velocity_to_counts(f * qd_cmd)
                .map_err(|e| backend(format!("joint {name}: velocity offset: {e}")))?;
            target[j] = scaling
                .to_counts(q)
                .map_err(|e| backend(format!("joint {name}: {e}")))?;
        }
        // all or nothing: a command refused changes no drive's target
        self.target = target;
        self.velocity_offset = offset;
        self.command = *q_cmd;
        self.cycle(false).map(|_| ())
    }

    fn name(&self) -> &str {
        "ethercat"
    }
}
