//! The EtherCAT master (`walkmimic::ethercat`, feature `ethercat`) against
//! recorded traffic: `tests/fixtures/ethercat/kickcat-12-drives.pcap` was
//! captured on the master's side of a veth pair whose other end, in a
//! network namespace, ran the network simulator of the KickCAT project
//! (twelve emulated CiA 402 drives, its `ecat402-drive` ESI). The replay
//! test runs the same scenario against the capture, without a network: every
//! frame the master sends must be byte for byte the recorded one, and the
//! master must see what it saw then — the ring up, twelve drives mapped and
//! enabled in CSP, a trajectory followed, the orderly shutdown.
//!
//! `live_scenario_on_an_interface` runs the scenario on a real interface
//! (`WALKMIMIC_ETHERCAT_IFACE`, needs CAP_NET_RAW and a ring or an emulator
//! on it): that is how the capture was made.
#![cfg(feature = "ethercat")]
use std::time::Duration;
use walkmimic::ethercat::replay::{Capture, LAST_REPORT};
use walkmimic::ethercat::{DriveConfig, EthercatConfig, EthercatRobot, Transport};
use walkmimic::joint::JointInterface;
use walkmimic_core::cia402::{FaultPolicy, JointScaling, State};
use walkmimic_core::robot::{MODEL, NQ};

const FIXTURE: &str = "fixtures/ethercat/kickcat-12-drives.pcap";
/// KickCAT's emulated drive (ESI `ecat402-drive.xml`): Ingenia EVS-NET-01.
const VENDOR: u32 = 0x0000_029c;
const PRODUCT: u32 = 61_935_618;
const COUNTS_PER_RAD: f64 = 10_000.0;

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
        period: Duration::from_millis(1),
        dc: true,
        faults: FaultPolicy::DEFAULT,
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
    q_end: [f64; NQ],
    wkc_errors: u64,
    cycles: u64,
    states_after_shutdown: [Option<State>; NQ],
}

/// Connect, follow a 200-cycle ramp of 0.05 rad on every joint (within the
/// limits), shut down.
fn scenario(transport: Transport) -> Outcome {
    let mut robot = EthercatRobot::connect(config(), transport).expect("connect");
    let states_after_enable = robot.drive_states();
    let q_start = robot.read().unwrap().q;
    let mut target = q_start;
    let mut err: f64 = 0.0;
    for k in 0..200 {
        for j in 0..NQ {
            let l = &MODEL.joints[j].limits;
            let mid = 0.5 * (l.lower + l.upper);
            let dir = if q_start[j] < mid { 1.0 } else { -1.0 };
            target[j] = (q_start[j] + dir * 0.05 * (k as f64 / 199.0)).clamp(l.lower, l.upper);
        }
        robot.write(&target).expect("cycle");
        std::thread::sleep(Duration::from_millis(1));
    }
    // let the drives settle on the last target
    for _ in 0..100 {
        robot.write(&target).expect("cycle");
        std::thread::sleep(Duration::from_millis(1));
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

#[test]
fn the_capture_has_distributed_clocks_with_sync0_on_the_period() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let capture = Capture::from_pcap(&std::fs::read(path).unwrap())
        .unwrap()
        .ethercat_only();
    let master: Vec<_> = capture
        .frames
        .iter()
        .filter(|f| f.get(6..12) == Some(&[0x10u8; 6][..]))
        .collect();
    // FPWR (5) of the SYNC0 cycle time register 0x09A0 = 1 ms, to every drive
    let sync0: Vec<_> = master
        .iter()
        .flat_map(|f| pdus(f))
        .filter(|(cmd, ado, _)| *cmd == 5 && *ado == 0x09A0)
        .collect();
    assert_eq!(sync0.len(), NQ, "SYNC0 cycle time written to every drive");
    for (_, _, d) in &sync0 {
        assert_eq!(u32::from_le_bytes([d[0], d[1], d[2], d[3]]), 1_000_000);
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
