//! The EtherCAT master (`walkmimic::ethercat`, feature `ethercat`) against
//! recorded traffic: `tests/fixtures/ethercat/kickcat-12-drives.pcap` was
//! captured on the master's side of a veth pair whose other end, in a
//! network namespace, ran the network simulator of the KickCAT project
//! (twelve emulated CiA 402 drives, its `ecat402-drive` ESI). The replay
//! test runs the same scenario against the capture, without a network: every
//! frame the master sends must be byte for byte the recorded one, and the
//! master must see what it saw then — the ring up, twelve drives mapped and
//! enabled in CSP, a trajectory followed (the drives' velocity read back),
//! the orderly shutdown. The capture also shows what went to the drives:
//! distributed clocks, and with every target a velocity offset (0x60B1) of
//! the feed-forward fraction of the commanded velocity. (KickCAT's drive
//! model, whose position loop follows 0x607A alone, ignores that offset; a
//! real drive adds it to its velocity loop.)
//!
//! `live_scenario_on_an_interface` runs the scenario on a real interface
//! (`WALKMIMIC_ETHERCAT_IFACE`, needs CAP_NET_RAW and a ring or an emulator
//! on it): that is how the capture was made.
#![cfg(feature = "ethercat")]
use std::time::Duration;
use walkmimic::ethercat::replay::{Capture, LAST_REPORT};
use walkmimic::ethercat::{DriveConfig, EthercatConfig, EthercatRobot, Transport};
use walkmimic::ethercat::{IN_LEN, OUT_LEN};
use walkmimic::joint::JointInterface;
use walkmimic_core::cia402::{FaultPolicy, JointScaling, State};
use walkmimic_core::robot::{MODEL, NQ};

const FIXTURE: &str = "fixtures/ethercat/kickcat-12-drives.pcap";
/// KickCAT's emulated drive (ESI `ecat402-drive.xml`): Ingenia EVS-NET-01.
const VENDOR: u32 = 0x0000_029c;
const PRODUCT: u32 = 61_935_618;
const COUNTS_PER_RAD: f64 = 10_000.0;
/// The velocity feed-forward fraction the capture was recorded with (the
/// default then, `DEFAULT_VELOCITY_FEEDFORWARD` was 0.75; the frames carry
/// its velocity offsets).
const CAPTURE_FEEDFORWARD: f64 = 0.75;

fn config() -> EthercatConfig {
    let mut drives = [DriveConfig {
        position: 0,
        vendor_id: VENDOR,
        product_code: PRODUCT,
        scaling: JointScaling::new(COUNTS_PER_RAD, 0, 1).unwrap(),
    }; NQ];
    for (j, d) in drives.iter_mut().enumerate() {
        d.position = j as u16;
        // alternate directions and offsets, as a real robot's sidecar would
        let dir = if j % 2 == 0 { 1 } else { -1 };
        d.scaling = JointScaling::new(COUNTS_PER_RAD, 100 * j as i32, dir).unwrap();
    }
    EthercatConfig {
        drives,
        period: PERIOD,
        dc: true,
        faults: FaultPolicy::DEFAULT,
        velocity_feedforward: CAPTURE_FEEDFORWARD,
        enable_cycles: 3000,
        // the emulator on a virtual machine answers within ~100 ms at worst
        pdu_timeout: Duration::from_secs(1),
        state_timeout: Duration::from_secs(20),
        io_priority: None,
    }
}

/// What the scenario saw.
#[derive(Debug)]
struct Outcome {
    states_after_enable: [Option<State>; NQ],
    q_start: [f64; NQ],
    tracking_error_max: f64,
    /// The commanded and the measured (drive) joint velocity at the ramp's
    /// end.
    qd_ramp: [f64; NQ],
    qd_ramp_end: [f64; NQ],
    q_end: [f64; NQ],
    wkc_errors: u64,
    cycles: u64,
    states_after_shutdown: [Option<State>; NQ],
}

/// The control period of the scenario.
const PERIOD: Duration = Duration::from_millis(1);
/// The ramp of the scenario: `RAMP_CYCLES` cycles, `RAMP` rad in all.
const RAMP: f64 = 0.05;
const RAMP_CYCLES: usize = 200;

/// The ramp's joint speed (rad/s).
fn ramp_speed() -> f64 {
    RAMP / ((RAMP_CYCLES - 1) as f64 * PERIOD.as_secs_f64())
}

/// Connect, follow a 200-cycle ramp of 0.05 rad on every joint (within the
/// limits), shut down.
fn scenario(transport: Transport) -> Outcome {
    let mut robot = EthercatRobot::connect(config(), transport).expect("connect");
    let states_after_enable = robot.drive_states();
    let q_start = robot.read().unwrap().q;
    let mut target = q_start;
    let mut err: f64 = 0.0;
    // every joint ramps away from its nearer limit
    let dir: [f64; NQ] = std::array::from_fn(|j| {
        let l = &MODEL.joints[j].limits;
        if q_start[j] < 0.5 * (l.lower + l.upper) {
            1.0
        } else {
            -1.0
        }
    });
    for k in 0..RAMP_CYCLES {
        for j in 0..NQ {
            let l = &MODEL.joints[j].limits;
            let s = k as f64 / (RAMP_CYCLES - 1) as f64;
            target[j] = (q_start[j] + dir[j] * RAMP * s).clamp(l.lower, l.upper);
        }
        robot.write(&target).expect("cycle");
        std::thread::sleep(PERIOD);
    }
    let qd_ramp_end = robot.read().unwrap().qd;
    let qd_ramp = dir.map(|d| d * ramp_speed());
    // let the drives settle on the last target
    for _ in 0..100 {
        robot.write(&target).expect("cycle");
        std::thread::sleep(PERIOD);
    }
    let q_end = robot.read().unwrap().q;
    for j in 0..NQ {
        err = err.max((q_end[j] - target[j]).abs());
    }
    let stats = robot.stats();
    robot.shutdown().expect("shutdown");
    Outcome {
        states_after_enable,
        q_start,
        tracking_error_max: err,
        qd_ramp,
        qd_ramp_end,
        q_end,
        wkc_errors: stats.wkc_errors,
        cycles: stats.cycles,
        states_after_shutdown: robot.drive_states(),
    }
}

fn check(o: &Outcome) {
    println!("{o:#?}");
    assert!(
        o.states_after_enable
            .iter()
            .all(|s| *s == Some(State::OperationEnabled)),
        "{:?}",
        o.states_after_enable
    );
    assert_eq!(o.wkc_errors, 0);
    assert!(o.cycles >= 300);
    assert!(
        o.tracking_error_max < 0.01,
        "the drives did not follow: {:?}",
        o.q_end
    );
    for j in 0..NQ {
        assert!(
            (o.q_end[j] - o.q_start[j]).abs() > 0.04,
            "joint {j} did not move"
        );
        // the velocity read back is the drive's (0x606C), at the ramp's
        assert!(
            (o.qd_ramp_end[j] - o.qd_ramp[j]).abs() < 0.05 * o.qd_ramp[j].abs(),
            "joint {j}: measured velocity {} at the ramp's end, commanded {}",
            o.qd_ramp_end[j],
            o.qd_ramp[j]
        );
    }
    assert!(
        o.states_after_shutdown
            .iter()
            .all(|s| *s == Some(State::SwitchOnDisabled)),
        "{:?}",
        o.states_after_shutdown
    );
}

/// The PDUs of an EtherCAT frame: (command, register or logical offset, data).
fn pdus(frame: &[u8]) -> Vec<(u8, u16, Vec<u8>)> {
    let mut out = Vec::new();
    let mut at = 16; // Ethernet header, EtherCAT header
    while let Some(h) = frame.get(at..at + 10) {
        let cmd = h[0];
        let ado = u16::from_le_bytes([h[4], h[5]]);
        let len_flags = u16::from_le_bytes([h[6], h[7]]);
        let len = (len_flags & 0x07FF) as usize;
        let Some(data) = frame.get(at + 10..at + 10 + len) else {
            break;
        };
        out.push((cmd, ado, data.to_vec()));
        at += 10 + len + 2;
        if len_flags & 0x8000 == 0 {
            break;
        }
    }
    out
}

/// The master's frames of the capture.
fn master_frames() -> Vec<Vec<u8>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    Capture::from_pcap(&std::fs::read(path).unwrap())
        .unwrap()
        .ethercat_only()
        .frames
        .into_iter()
        .filter(|f| f.get(6..12) == Some(&[0x10u8; 6][..]))
        .collect()
}

#[test]
fn the_capture_has_distributed_clocks_with_sync0_on_the_period() {
    let master = master_frames();
    // FPWR (5) of the SYNC0 cycle time register 0x09A0 = 1 ms, to every drive
    let sync0: Vec<_> = master
        .iter()
        .flat_map(|f| pdus(f))
        .filter(|(cmd, ado, _)| *cmd == 5 && *ado == 0x09A0)
        .collect();
    assert_eq!(sync0.len(), NQ, "SYNC0 cycle time written to every drive");
    for (_, _, d) in &sync0 {
        assert_eq!(
            u64::from(u32::from_le_bytes([d[0], d[1], d[2], d[3]])),
            PERIOD.as_nanos() as u64
        );
    }
    // the reference clock's system time distributed (FRMW 0x0910) in
    // the cyclic frames
    let frmw = master
        .iter()
        .filter(|f| {
            pdus(f)
                .iter()
                .any(|(cmd, ado, _)| *cmd == 14 && *ado == 0x0910)
        })
        .count();
    assert!(frmw > 300, "{frmw} DC frames");
    // SYNC0 activated (0x0981) on every drive
    let active = master
        .iter()
        .flat_map(|f| pdus(f))
        .filter(|(cmd, ado, d)| {
            *cmd == 5 && *ado == 0x0981 && d.first().is_some_and(|b| b & 0x03 == 0x03)
        })
        .count();
    assert_eq!(active, NQ, "SYNC0 activated on every drive");
}

#[test]
fn the_drives_get_a_velocity_offset_of_the_commanded_velocity() {
    let master = master_frames();
    // the RxPDO mapping entry 0x60B1:00, 32 bits, in a CoE download to
    // every drive
    let entry = 0x60B1_0020u32.to_le_bytes();
    let mapped = master
        .iter()
        .filter(|f| f.windows(4).any(|w| w == entry))
        .count();
    assert!(mapped >= NQ, "0x60B1 mapped in {mapped} frames");
    // the cyclic process data (LRW, 12): inputs of all drives, then outputs
    let pdi = NQ * (IN_LEN + OUT_LEN);
    let outputs: Vec<Vec<u8>> = master
        .iter()
        .flat_map(|f| pdus(f))
        .filter(|(cmd, _, d)| *cmd == 12 && d.len() == pdi)
        .map(|(_, _, d)| d[NQ * IN_LEN..].to_vec())
        .collect();
    assert!(outputs.len() > 300, "{} process-data frames", outputs.len());
    let field = |o: &[u8], j: usize, at: usize| {
        let b = &o[j * OUT_LEN + at..j * OUT_LEN + at + 4];
        i32::from_le_bytes([b[0], b[1], b[2], b[3]])
    };
    // the ramp's velocity in counts/s, times the feed-forward fraction
    let expected = (CAPTURE_FEEDFORWARD * ramp_speed() * COUNTS_PER_RAD).round() as i32;
    for j in 0..NQ {
        let mut moving = 0;
        for w in outputs.windows(2) {
            let (v, step) = (field(&w[1], j, 6), field(&w[1], j, 2) - field(&w[0], j, 2));
            if v == 0 {
                continue;
            }
            moving += 1;
            // the offset of a ramp cycle, in the direction the target moves
            assert!(
                (v.abs() - expected).abs() <= 1,
                "joint {j}: velocity offset {v}, expected ±{expected}"
            );
            assert_eq!(v.signum(), step.signum(), "joint {j}: target step {step}");
        }
        // every cycle of the ramp but its first (the start, no motion);
        // zero while the drives hold (enable, settle, shutdown)
        assert_eq!(moving, RAMP_CYCLES - 1, "joint {j}");
    }
}

#[test]
fn the_master_replays_the_kickcat_capture() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let bytes = std::fs::read(&path).unwrap();
    let capture = Capture::from_pcap(&bytes).unwrap().ethercat_only();
    let expected = capture.master_frames();
    assert!(expected > 1000, "{expected} master frames");
    let o = scenario(Transport::Replay(capture));
    let report = LAST_REPORT.lock().unwrap().clone().unwrap();
    let r = report.lock().unwrap().clone();
    assert!(
        r.mismatch.is_none(),
        "the master went another way: {:?}",
        r.mismatch
    );
    assert_eq!(r.matched, expected, "every recorded frame was sent");
    check(&o);
}

#[test]
#[ignore = "needs an EtherCAT ring or emulator on WALKMIMIC_ETHERCAT_IFACE (and CAP_NET_RAW)"]
fn live_scenario_on_an_interface() {
    let iface = std::env::var("WALKMIMIC_ETHERCAT_IFACE").expect("WALKMIMIC_ETHERCAT_IFACE");
    check(&scenario(Transport::Interface(iface)));
}

#[test]
fn a_feedforward_fraction_outside_zero_to_one_is_refused_before_any_frame() {
    for f in [1.5, -0.1, f64::NAN] {
        let cfg = EthercatConfig {
            velocity_feedforward: f,
            ..config()
        };
        let e = EthercatRobot::connect(cfg, Transport::Replay(Capture::default()))
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains("velocity_feedforward") && e.contains("[0, 1]"),
            "{f}: {e}"
        );
    }
}
