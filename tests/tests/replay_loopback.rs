//! `walkmimic replay` to the live receiver over real UDP sockets on
//! 127.0.0.1 (ephemeral ports, so tests run in parallel):
//! - every recording in `$WALKMIMIC_DATA`, replayed in parallel threads:
//!   every sample delivered (counted), in real time (speed 1.0): the
//!   receiver's first-to-last arrival span and the sender's wall clock each
//!   within 2 % of the recording's duration;
//! - through a lossy relay (seeded RNG: drops 20 %, duplicates 5 %, reorders
//!   5 % of datagrams) the statistics report exactly what was injected, the
//!   handoff always holds the newest complete sample, and reads never block;
//! - datagrams from a foreign sender are ignored and counted.
//!
//! BVH data: Bandai Namco research motion dataset (CC BY-NC 4.0; Kobayashi
//! et al. 2023, arXiv:2306.08861).
use std::collections::{HashMap, HashSet};
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use walkmimic::mvn_net::{LiveSample, Receiver, ReceiverConfig, ReplayOptions, replay};
use walkmimic::recording::{self, Recording};
use walkmimic_core::model::{HumanDof, Side};
use walkmimic_core::mvn;

fn loopback_receiver(
    sender: Option<SocketAddr>,
) -> (Receiver, walkmimic::mvn_net::HandoffReader<LiveSample>) {
    Receiver::spawn(ReceiverConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        sender,
        ..Default::default()
    })
    .unwrap()
}

/// Polls the handoff like the RT thread would, recording arrival times of
/// new samples, until `done` is set and nothing new arrived for 200 ms.
fn poll(
    mut reader: walkmimic::mvn_net::HandoffReader<LiveSample>,
    done: Arc<AtomicBool>,
) -> Vec<(Instant, LiveSample)> {
    let mut seen = Vec::new();
    let mut last_seq = 0;
    let mut quiet_since = Instant::now();
    loop {
        let s = reader.read();
        if s.seq != last_seq {
            assert!(s.seq > last_seq, "publication numbers go forward");
            last_seq = s.seq;
            seen.push((Instant::now(), s));
            quiet_since = Instant::now();
        }
        if done.load(Ordering::Relaxed) && quiet_since.elapsed() > Duration::from_millis(200) {
            return seen;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

struct Run {
    name: String,
    speed: f64,
    frames: usize,
    seen: Vec<(Instant, LiveSample)>,
    stats: walkmimic::mvn_net::ReceiverStats,
    report: walkmimic::mvn_net::ReplayReport,
    rec: Recording,
}

fn run_one(name: String, speed: f64) -> Run {
    let rec = recording::load(walkmimic_tests::mocap_dir().join(&name)).unwrap();
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let (rx, reader) = loopback_receiver(Some(socket.local_addr().unwrap()));
    let done = Arc::new(AtomicBool::new(false));
    let d2 = done.clone();
    let poller = std::thread::spawn(move || poll(reader, d2));
    let report = replay(
        &rec,
        &socket,
        rx.local_addr(),
        &ReplayOptions {
            speed,
            ..Default::default()
        },
    )
    .unwrap();
    // Let a receiver that lags (two cores, many threads) drain its socket.
    let deadline = Instant::now() + Duration::from_secs(10);
    while rx.stats().received < report.datagrams && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    done.store(true, Ordering::Relaxed);
    let seen = poller.join().unwrap();
    let stats = rx.stop();
    Run {
        name,
        speed,
        frames: rec.samples.len(),
        seen,
        stats,
        report,
        rec,
    }
}

#[test]
fn replay_of_every_recording_delivers_every_sample_in_real_time() {
    let dir = walkmimic_tests::mocap_dir();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".bvh") || n.ends_with(".c3d") || n.ends_with(".mvnx"))
        .collect();
    names.sort();
    assert!(
        names.len() >= 6,
        "recordings in {}: {names:?}",
        dir.display()
    );
    let handles: Vec<_> = names
        .into_iter()
        .map(|n| std::thread::spawn(move || run_one(n, 1.0)))
        .collect();
    let runs: Vec<Run> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for r in &runs {
        let n = r.frames as u64;
        let st = &r.stats;
        let has_com = r.rec.samples.iter().all(|s| s.com.is_some());
        let per_sample = if has_com { 3 } else { 2 };
        assert_eq!(r.report.samples, n, "{}", r.name);
        assert_eq!(r.report.datagrams, per_sample * n, "{}", r.name);
        assert_eq!(st.received, per_sample * n, "{}: {st:?}", r.name);
        assert_eq!(
            st.published, n,
            "{}: every sample delivered: {st:?}",
            r.name
        );
        // The polling reader (200 us naps, many threads on two cores) may
        // miss a sample between two reads — the handoff keeps only the
        // newest, by design, and `published` above counts every delivery;
        // what the reader saw is checked value by value.
        assert!(
            r.seen.len() as u64 >= n / 2,
            "{}: the reader saw {} of {n}",
            r.name,
            r.seen.len()
        );
        assert_eq!(r.seen.last().unwrap().1.sample_counter, n as u32 - 1);
        for (_, s) in &r.seen {
            let i = s.sample_counter as usize;
            let want = (r.rec.samples[i].time * 1000.0).round() as u32;
            assert_eq!(s.time_code_ms, want, "{}", r.name);
            // The motion arrives as recorded (f32 on the wire).
            for side in Side::BOTH {
                let a = s.human.angle(side, HumanDof::KneeFlexion);
                let b = r.rec.samples[i].angle(side, HumanDof::KneeFlexion);
                assert!(
                    (a - b).abs() < 1e-5,
                    "{} sample {i}: knee {a} vs {b}",
                    r.name
                );
                for k in 0..3 {
                    assert!(
                        (s.human.foot(side).position[k] - r.rec.samples[i].foot(side).position[k])
                            .abs()
                            < 1e-5
                    );
                }
            }
        }
        // Timing on the receiving side: first to last arrival vs the recording.
        // (publication times stamped by the receiver thread).
        let (first, last) = (&r.seen[0].1, &r.seen.last().unwrap().1);
        let wall = (last.received_at - first.received_at).as_secs_f64();
        let want = (r.rec.samples[last.sample_counter as usize].time
            - r.rec.samples[first.sample_counter as usize].time)
            / r.speed;
        let err = (wall - want).abs() / want;
        // And on the sending side: the replay lasts frames / rate / speed.
        let send_err =
            (r.report.wall_s - r.rec.duration() / r.speed).abs() / (r.rec.duration() / r.speed);
        println!(
            "{}: {} samples at speed {}: arrivals span {:.4} s for {:.4} s ({:+.3} %), replay {:.4} s for {:.4} s ({:+.3} %)",
            r.name,
            n,
            r.speed,
            wall,
            want,
            100.0 * (wall - want) / want,
            r.report.wall_s,
            r.rec.duration() / r.speed,
            100.0 * send_err
        );
        // 2 %: the shortest clip lasts 3.3 s, so a stall of the loaded
        // two-core VM (51 ms seen in CI) stays inside it; absolute deadlines
        // keep a delay from accumulating.
        assert!(
            err < 0.02,
            "{}: receiver wall clock off by {:.2} % ({:.1} ms)",
            r.name,
            100.0 * err,
            1e3 * (wall - want).abs()
        );
        let send_want = r.rec.duration() / r.speed;
        assert!(
            send_err < 0.02,
            "{}: replay wall clock off by {:.2} % ({:.1} ms)",
            r.name,
            100.0 * send_err,
            1e3 * (r.report.wall_s - send_want).abs()
        );
    }
}

/// A small deterministic RNG (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[derive(Default, Debug)]
struct Injected {
    forwarded: u64,
    dropped: u64,
    duplicated: u64,
    reordered: u64,
    /// (type, sample) of every datagram that reached the receiver.
    delivered: Vec<(u8, u32)>,
}

/// A UDP relay: drops 20 %, duplicates 5 %, reorders 5 % (holds a datagram
/// until the next datagram of the same message type has been forwarded).
/// The first 6 and last 6 datagrams pass untouched so that the receiver can
/// learn the stream and detect every injected gap.
fn lossy_relay(inbound: UdpSocket, to: SocketAddr, total: u64, seed: u64) -> Injected {
    let out = UdpSocket::bind("127.0.0.1:0").unwrap();
    inbound
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut rng = Rng(seed);
    let mut inj = Injected::default();
    let mut held: Option<(Vec<u8>, u8)> = None;
    let mut buf = vec![0u8; 65_536];
    let key = |b: &[u8]| {
        let h = mvn::parse_header(b).unwrap();
        (h.message_type.number(), h.sample_counter)
    };
    let send = |b: &[u8], inj: &mut Injected| {
        out.send_to(b, to).unwrap();
        inj.delivered.push(key(b));
    };
    for i in 0..total {
        let (n, _) = inbound.recv_from(&mut buf).expect("relay input");
        let d = buf[..n].to_vec();
        let ty = key(&d).0;
        let edge = i < 6 || i + 6 >= total;
        let r = if edge { 1.0 } else { rng.next() };
        if r < 0.20 {
            inj.dropped += 1;
        } else if r < 0.25 {
            send(&d, &mut inj);
            send(&d, &mut inj);
            inj.forwarded += 1;
            inj.duplicated += 1;
        } else if r < 0.30 && held.is_none() {
            held = Some((d, ty));
            inj.reordered += 1;
        } else {
            send(&d, &mut inj);
            inj.forwarded += 1;
        }
        if let Some((h, t)) = held.take() {
            if t == ty && r >= 0.20 && !(0.25..0.30).contains(&r) {
                send(&h, &mut inj);
                inj.forwarded += 1;
            } else {
                held = Some((h, t));
            }
        }
    }
    if let Some((h, _)) = held.take() {
        send(&h, &mut inj);
        inj.forwarded += 1;
    }
    inj
}

#[test]
fn lossy_relay_statistics_report_what_was_injected() {
    let rec = recording::load(walkmimic_tests::mocap_dir().join("dataset-2_walk_normal_002.bvh"))
        .unwrap();
    let n = rec.samples.len() as u64;
    // 02 + 20 + 24 (the BVH clip's centre of mass is estimated).
    assert!(rec.samples.iter().all(|s| s.com.is_some()));
    let per_sample = 3;
    let relay_in = UdpSocket::bind("127.0.0.1:0").unwrap();
    let relay_addr = relay_in.local_addr().unwrap();
    let (rx, reader) = loopback_receiver(None);
    let rx_addr = rx.local_addr();
    let relay = std::thread::spawn(move || lossy_relay(relay_in, rx_addr, per_sample * n, 0x5eed));
    // The reading side: polls as fast as it can; checks that the newest
    // sample never goes back and counts reads (each returns at once).
    let done = Arc::new(AtomicBool::new(false));
    let d2 = done.clone();
    let poller = std::thread::spawn(move || {
        let mut reader = reader;
        let (mut reads, mut newest, mut changes) = (0u64, 0u32, Vec::new());
        while !d2.load(Ordering::Relaxed) {
            let s = reader.read();
            reads += 1;
            if s.seq > 0 {
                assert!(
                    s.sample_counter >= newest,
                    "went back from {newest} to {}",
                    s.sample_counter
                );
                if s.sample_counter != newest || changes.is_empty() {
                    changes.push(s.sample_counter);
                }
                newest = s.sample_counter;
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        (reads, changes, reader.read())
    });
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let report = replay(
        &rec,
        &socket,
        relay_addr,
        &ReplayOptions {
            speed: 4.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(report.datagrams, per_sample * n);
    let inj = relay.join().unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while rx.stats().received < inj.forwarded + inj.duplicated && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    done.store(true, Ordering::Relaxed);
    let (reads, changes, last) = poller.join().unwrap();
    let st = rx.stop();
    println!(
        "injected: dropped {} duplicated {} reordered {} of {}",
        inj.dropped,
        inj.duplicated,
        inj.reordered,
        per_sample * n
    );
    println!("receiver: {st:?}");
    println!(
        "reader: {reads} reads, {} distinct newest samples",
        changes.len()
    );
    assert!(inj.dropped > 0 && inj.duplicated > 0 && inj.reordered > 0);
    let frac = |k: u64| k as f64 / (per_sample * n) as f64;
    assert!((0.15..0.25).contains(&frac(inj.dropped)), "{inj:?}");
    assert!((0.02..0.08).contains(&frac(inj.duplicated)));
    assert!((0.02..0.08).contains(&frac(inj.reordered)));
    assert_eq!(st.received, inj.forwarded + inj.duplicated);
    assert_eq!(st.lost, inj.dropped, "lost = dropped");
    assert_eq!(st.duplicated, inj.duplicated, "duplicates");
    assert_eq!(st.reordered, inj.reordered, "reordered");
    assert_eq!(st.malformed_total(), 0);
    // The newest complete sample: the highest sample counter for which both
    // types reached the receiver.
    let mut types: HashMap<u32, HashSet<u8>> = HashMap::new();
    for (t, s) in &inj.delivered {
        types.entry(*s).or_default().insert(*t);
    }
    let newest_complete = types
        .iter()
        .filter(|(_, t)| t.len() == per_sample as usize)
        .map(|(s, _)| *s)
        .max()
        .unwrap();
    assert_eq!(last.sample_counter, newest_complete);
    assert_eq!(
        newest_complete,
        n as u32 - 1,
        "the relay never drops the tail"
    );
    // What was published is complete samples only, in increasing order.
    for w in changes.windows(2) {
        assert!(w[1] > w[0]);
    }
    for s in &changes {
        assert_eq!(
            types[s].len(),
            per_sample as usize,
            "sample {s} published without all its types"
        );
    }
    assert!(changes.len() as u64 <= st.published);
    // All three types of a sample arrive with probability 0.8^3 = 0.51.
    assert!(
        st.published > n / 3,
        "{} of {n} samples published",
        st.published
    );
    // The reading side never waited: it read many times per published sample.
    assert!(
        reads > 10 * st.published,
        "{reads} reads for {} samples",
        st.published
    );
}

#[test]
fn foreign_senders_are_ignored_and_counted() {
    let rec = recording::load(
        walkmimic_tests::mocap_dir().join("dataset-2_walk-turn-right_normal_001.bvh"),
    )
    .unwrap();
    let good = UdpSocket::bind("127.0.0.1:0").unwrap();
    let (rx, mut reader) = loopback_receiver(Some(good.local_addr().unwrap()));
    let evil = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = vec![0u8; 4096];
    let dgs = walkmimic::mvn_net::sample_datagrams(&rec.samples[0], 999, 0, 0);
    for d in &dgs {
        let k = mvn::encode(d, &mut buf).unwrap();
        evil.send_to(&buf[..k], rx.local_addr()).unwrap();
    }
    // Garbage from the accepted sender is counted as malformed by kind.
    good.send_to(b"MXTQ02 garbage garbage garbage", rx.local_addr())
        .unwrap();
    good.send_to(b"MXTP", rx.local_addr()).unwrap();
    replay(
        &rec,
        &good,
        rx.local_addr(),
        &ReplayOptions {
            speed: 8.0,
            ..Default::default()
        },
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let last = reader.read();
    let st = rx.stop();
    assert_eq!(st.foreign, dgs.len() as u64);
    assert_eq!(st.published, rec.samples.len() as u64);
    assert_eq!(last.sample_counter, rec.samples.len() as u32 - 1);
    assert_eq!(
        st.malformed,
        vec![
            ("truncated_header".to_string(), 1),
            ("bad_magic".to_string(), 1)
        ]
    );
}
