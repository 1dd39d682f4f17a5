//! The live Xsens MVN receiver: a named thread on a UDP socket.
//!
//! It parses every datagram with [`walkmimic_core::mvn::parse`], groups
//! them by (message type, sample counter) for the configured character,
//! and when a sample is complete converts it with
//! [`walkmimic_core::human::mvn::from_mvn`] and publishes it in a
//! [`handoff`](mod@super::handoff) that the real-time thread reads without blocking.
//!
//! *Complete* means: every datagram of each message type the stream carries
//! has arrived for that sample counter. Which types the stream carries
//! (02 always; 20, 21, 24 if sent) is learned from the first sample: nothing
//! is published until a datagram of a second sample arrives. Only samples
//! newer than the published one are published; datagrams of a sample at or
//! before the published one can no longer be used and are counted `stale`.
//!
//! Statistics (per datagram, over the message types used for samples):
//! `received`; `lost` = sample counters skipped in a type's sequence, minus
//! those that arrived late; `duplicated` = a (type, sample, datagram index)
//! seen before; `reordered` = a datagram older than the newest of its type;
//! `malformed` by [`MvnErrorKind`]; `foreign` = datagrams from another sender
//! than the configured one (ignored); `other_character`; `incomplete` =
//! samples evicted before completing; `stale`; `conversion_errors`.
use super::handoff::{HandoffReader, HandoffWriter, handoff};
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use walkmimic_core::human::HumanSample;
use walkmimic_core::human::mvn::{MvnParts, from_mvn};
use walkmimic_core::mvn::{
    self, CenterOfMass, JointAngleItem, LinearItem, MAX_JOINTS, MAX_SEGMENT_ITEMS, MessageType,
    MvnErrorKind, Payload, PoseItem,
};

/// Receiver settings.
#[derive(Clone, Debug)]
pub struct ReceiverConfig {
    /// Address to bind (default `0.0.0.0:9763`; port 0 picks a free one).
    pub bind: SocketAddr,
    /// Accept only datagrams from this sender (port 0: any port of that
    /// address); `None` accepts every sender.
    pub sender: Option<SocketAddr>,
    /// Character (suit) to follow.
    pub character_id: u8,
    /// Name of the receiver thread.
    pub thread_name: String,
    /// Also send every published sample here (never blocking: when the
    /// channel is full the sample is counted in `sink_dropped`). For tools
    /// such as `walkmimic mvn listen` that want every sample; the real-time
    /// thread reads the handoff instead.
    pub sink: Option<std::sync::mpsc::SyncSender<LiveSample>>,
    /// Run the receiver thread under `SCHED_FIFO` at this priority (it
    /// feeds the control thread, so it should be real-time too, below it).
    /// The thread sets it on itself before it reads its first datagram;
    /// [`Receiver::priority`] tells how that went.
    pub priority: Option<i32>,
}

impl Default for ReceiverConfig {
    fn default() -> Self {
        ReceiverConfig {
            bind: SocketAddr::from(([0, 0, 0, 0], mvn::DEFAULT_PORT)),
            sender: None,
            character_id: 0,
            thread_name: "mvn-rx".into(),
            sink: None,
            priority: None,
        }
    }
}

/// A complete sample as the receiver publishes it.
#[derive(Clone, Copy, Debug)]
pub struct LiveSample {
    /// Publication number: 0 = nothing received yet, then 1, 2, ...
    pub seq: u64,
    /// MVN sample counter.
    pub sample_counter: u32,
    /// MVN time code (ms).
    pub time_code_ms: u32,
    /// When the sample was completed.
    pub received_at: Instant,
    /// The motion.
    pub human: HumanSample,
}

/// A snapshot of the receiver's statistics.
#[derive(Clone, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub struct ReceiverStats {
    /// Datagrams received from the accepted sender.
    pub received: u64,
    /// Samples published.
    pub published: u64,
    /// Sequence gaps not filled by late datagrams.
    pub lost: u64,
    /// Datagrams seen twice.
    pub duplicated: u64,
    /// Datagrams older than the newest of their type.
    pub reordered: u64,
    /// Datagrams for a sample at or before the published one (too late).
    pub stale: u64,
    /// Samples evicted before they completed.
    pub incomplete: u64,
    /// Datagrams from other senders (ignored).
    pub foreign: u64,
    /// Datagrams of other characters (ignored).
    pub other_character: u64,
    /// Complete samples that could not be converted.
    pub conversion_errors: u64,
    /// Samples the sink channel had no room for.
    pub sink_dropped: u64,
    /// Malformed datagrams by error kind (only kinds that occurred).
    pub malformed: Vec<(String, u64)>,
    /// The `SCHED_FIFO` priority the receiver thread runs at (`None`: not
    /// asked for, or it could not be set).
    pub priority: Option<i32>,
}

impl ReceiverStats {
    /// All malformed datagrams.
    pub fn malformed_total(&self) -> u64 {
        self.malformed.iter().map(|(_, n)| n).sum()
    }
}

#[derive(Default)]
struct Counters {
    received: AtomicU64,
    published: AtomicU64,
    lost: AtomicU64,
    duplicated: AtomicU64,
    reordered: AtomicU64,
    stale: AtomicU64,
    incomplete: AtomicU64,
    foreign: AtomicU64,
    other_character: AtomicU64,
    conversion_errors: AtomicU64,
    sink_dropped: AtomicU64,
    malformed: [AtomicU64; MvnErrorKind::COUNT],
}

impl Counters {
    fn snapshot(&self) -> ReceiverStats {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        ReceiverStats {
            received: g(&self.received),
            published: g(&self.published),
            lost: g(&self.lost),
            duplicated: g(&self.duplicated),
            reordered: g(&self.reordered),
            stale: g(&self.stale),
            incomplete: g(&self.incomplete),
            foreign: g(&self.foreign),
            other_character: g(&self.other_character),
            conversion_errors: g(&self.conversion_errors),
            sink_dropped: g(&self.sink_dropped),
            malformed: MvnErrorKind::ALL
                .iter()
                .filter_map(|k| {
                    let n = g(&self.malformed[k.index()]);
                    (n > 0).then(|| (k.name().to_string(), n))
                })
                .collect(),
            priority: None,
        }
    }
}

/// The running receiver. Dropping it stops the thread.
pub struct Receiver {
    local_addr: SocketAddr,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    thread: Option<JoinHandle<()>>,
    priority: Option<Result<i32, String>>,
}

impl Receiver {
    /// Binds the socket and starts the thread. Returns the receiver and the
    /// reading half of its handoff.
    pub fn spawn(cfg: ReceiverConfig) -> io::Result<(Receiver, HandoffReader<LiveSample>)> {
        let socket = UdpSocket::bind(cfg.bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(50)))?;
        let local_addr = socket.local_addr()?;
        let init = LiveSample {
            seq: 0,
            sample_counter: 0,
            time_code_ms: 0,
            received_at: Instant::now(),
            human: HumanSample::zero(0.0),
        };
        let (writer, reader) = handoff(init);
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let mut state = State::new(cfg.clone(), writer, counters.clone());
        let stop2 = stop.clone();
        let (thread, priority) =
            crate::rt::thread::spawn_with_priority(&cfg.thread_name, cfg.priority, move || {
                // Allocated once, before the loop.
                let mut buf = vec![0u8; 65_536];
                while !stop2.load(Ordering::Relaxed) {
                    match socket.recv_from(&mut buf) {
                        Ok((n, from)) => state.on_datagram(&buf[..n], from),
                        Err(e)
                            if matches!(
                                e.kind(),
                                io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                            ) => {}
                        Err(_) => std::thread::sleep(Duration::from_millis(1)),
                    }
                }
            })?;
        Ok((
            Receiver {
                local_addr,
                stop,
                counters,
                thread: Some(thread),
                priority,
            },
            reader,
        ))
    }

    /// The outcome of [`ReceiverConfig::priority`]: `None` when none was
    /// asked for, else the priority the thread runs at or why it could not.
    pub fn priority(&self) -> Option<&Result<i32, String>> {
        self.priority.as_ref()
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// Current statistics.
    pub fn stats(&self) -> ReceiverStats {
        ReceiverStats {
            priority: self
                .priority
                .as_ref()
                .and_then(|p| p.as_ref().ok().copied()),
            ..self.counters.snapshot()
        }
    }

    /// Stops the thread and returns the final statistics.
    pub fn stop(mut self) -> ReceiverStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Receiver {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// The message types used for samples, with their bit in a type mask.
fn type_bit(t: MessageType) -> Option<usize> {
    match t {
        MessageType::PoseQuaternion => Some(0),
        MessageType::JointAngles => Some(1),
        MessageType::LinearKinematics => Some(2),
        MessageType::CenterOfMass => Some(3),
        _ => None,
    }
}

const SLOTS: usize = 8;

#[derive(Clone)]
struct Pending {
    used: bool,
    sample: u32,
    time_code_ms: u32,
    /// Per type: datagram indices seen (bit i) and the index of the last one.
    seen: [u128; 4],
    last: [Option<u8>; 4],
    poses: heapless::Vec<PoseItem, MAX_SEGMENT_ITEMS>,
    joints: heapless::Vec<JointAngleItem, MAX_JOINTS>,
    linear: heapless::Vec<LinearItem, MAX_SEGMENT_ITEMS>,
    com: Option<CenterOfMass>,
}

impl Pending {
    fn empty() -> Self {
        Pending {
            used: false,
            sample: 0,
            time_code_ms: 0,
            seen: [0; 4],
            last: [None; 4],
            poses: heapless::Vec::new(),
            joints: heapless::Vec::new(),
            linear: heapless::Vec::new(),
            com: None,
        }
    }
    fn done_mask(&self) -> u8 {
        let mut m = 0;
        for b in 0..4 {
            if let Some(l) = self.last[b] {
                let all = if l >= 127 {
                    u128::MAX
                } else {
                    (1u128 << (l + 1)) - 1
                };
                if self.seen[b] & all == all {
                    m |= 1 << b;
                }
            }
        }
        m
    }
}

#[derive(Clone, Copy, Default)]
struct Track {
    newest: Option<u32>,
    /// Bit k: sample `newest - k` seen.
    window: u128,
}

struct State {
    cfg: ReceiverConfig,
    writer: HandoffWriter<LiveSample>,
    counters: Arc<Counters>,
    tracks: [Track; 4],
    pending: Vec<Pending>,
    /// Types the stream carries (learned from the first sample).
    expected: u8,
    learning: Option<u32>,
    learned: bool,
    published: Option<u32>,
    seq: u64,
    previous: Option<HumanSample>,
}

/// Signed distance `a - b` of two wrapping sample counters.
fn dist(a: u32, b: u32) -> i64 {
    i64::from(a.wrapping_sub(b) as i32)
}

impl State {
    fn new(
        cfg: ReceiverConfig,
        writer: HandoffWriter<LiveSample>,
        counters: Arc<Counters>,
    ) -> Self {
        State {
            cfg,
            writer,
            counters,
            tracks: [Track::default(); 4],
            pending: vec![Pending::empty(); SLOTS],
            expected: 0,
            learning: None,
            learned: false,
            published: None,
            seq: 0,
            previous: None,
        }
    }

    fn add(c: &AtomicU64, n: u64) {
        c.fetch_add(n, Ordering::Relaxed);
    }

    fn on_datagram(&mut self, bytes: &[u8], from: SocketAddr) {
        if let Some(want) = self.cfg.sender
            && (want.ip() != from.ip() || (want.port() != 0 && want.port() != from.port()))
        {
            Self::add(&self.counters.foreign, 1);
            return;
        }
        Self::add(&self.counters.received, 1);
        let dg = match mvn::parse(bytes) {
            Ok(d) => d,
            Err(e) => {
                Self::add(&self.counters.malformed[e.kind().index()], 1);
                return;
            }
        };
        let h = dg.header;
        if h.character_id != self.cfg.character_id {
            Self::add(&self.counters.other_character, 1);
            return;
        }
        let Some(bit) = type_bit(h.message_type) else {
            return;
        };
        let n = h.sample_counter;
        let idx = h.datagram_index();
        // Sequence statistics.
        let slot = self.pending.iter().position(|p| p.used && p.sample == n);
        let tr = &mut self.tracks[bit];
        match tr.newest {
            None => {
                tr.newest = Some(n);
                tr.window = 1;
            }
            Some(newest) => {
                let d = dist(n, newest);
                if d > 0 {
                    Self::add(&self.counters.lost, (d - 1) as u64);
                    tr.window = if d >= 128 { 0 } else { tr.window << d };
                    tr.window |= 1;
                    tr.newest = Some(n);
                } else {
                    let k = (-d) as u32;
                    if k >= 128 {
                        Self::add(&self.counters.reordered, 1);
                    } else if tr.window & (1u128 << k) != 0 {
                        // This type of this sample was seen: a duplicate,
                        // unless it is a further datagram of a pending sample.
                        let new_part =
                            slot.is_some_and(|s| self.pending[s].seen[bit] & (1u128 << idx) == 0);
                        if !new_part {
                            Self::add(&self.counters.duplicated, 1);
                            return;
                        }
                        if d < 0 {
                            Self::add(&self.counters.reordered, 1);
                        }
                    } else {
                        Self::add(&self.counters.reordered, 1);
                        tr.window |= 1u128 << k;
                        // It was counted lost when the gap opened.
                        let _ = self.counters.lost.fetch_update(
                            Ordering::Relaxed,
                            Ordering::Relaxed,
                            |v| v.checked_sub(1),
                        );
                    }
                }
            }
        }
        // Which types the stream carries: every type seen so far. Nothing is
        // published before a datagram of a second sample has arrived.
        self.expected |= 1 << bit;
        match self.learning {
            None if self.published.is_none() && self.seq == 0 && !self.learned => {
                self.learning = Some(n)
            }
            Some(first) if dist(n, first) > 0 => {
                self.learning = None;
                self.learned = true;
                // The first sample, if complete, goes out before this one.
                self.try_publish();
            }
            _ => {}
        }
        // Too late to be used: a sample at or before the published one.
        if let Some(p) = self.published
            && dist(n, p) <= 0
        {
            Self::add(&self.counters.stale, 1);
            return;
        }
        let s = match slot {
            Some(s) => s,
            None => {
                let s = match self.pending.iter().position(|p| !p.used) {
                    Some(s) => s,
                    None => {
                        // Evict the oldest pending sample.
                        let (s, _) = self
                            .pending
                            .iter()
                            .enumerate()
                            .min_by_key(|(_, p)| dist(p.sample, n))
                            .unwrap_or((0, &self.pending[0]));
                        Self::add(&self.counters.incomplete, 1);
                        s
                    }
                };
                let p = &mut self.pending[s];
                *p = Pending::empty();
                p.used = true;
                p.sample = n;
                p.time_code_ms = h.time_code_ms;
                s
            }
        };
        let p = &mut self.pending[s];
        if idx < 128 {
            p.seen[bit] |= 1u128 << idx;
        }
        if h.is_last() {
            p.last[bit] = Some(idx);
        }
        match dg.payload {
            Payload::PoseQuaternion(v) => {
                for it in v {
                    let _ = p.poses.push(it);
                }
            }
            Payload::JointAngles(v) => {
                for it in v {
                    let _ = p.joints.push(it);
                }
            }
            Payload::LinearKinematics(v) => {
                for it in v {
                    let _ = p.linear.push(it);
                }
            }
            Payload::CenterOfMass(c) => p.com = Some(c),
            _ => {}
        }
        if self.learning.is_some() {
            return;
        }
        self.try_publish();
    }

    fn try_publish(&mut self) {
        // Newest complete pending sample.
        let expected = self.expected | 1;
        let reference = self.tracks[0].newest.unwrap_or(0);
        let best = self
            .pending
            .iter()
            .enumerate()
            .filter(|(_, p)| p.used && p.done_mask() & expected == expected)
            .max_by_key(|(_, p)| dist(p.sample, reference))
            .map(|(i, _)| i);
        let Some(i) = best else { return };
        let n = self.pending[i].sample;
        if let Some(p) = self.published
            && dist(n, p) <= 0
        {
            Self::add(&self.counters.stale, 1);
            self.pending[i].used = false;
            return;
        }
        // Older pending samples can no longer be published.
        for (j, q) in self.pending.iter_mut().enumerate() {
            if j != i && q.used && dist(q.sample, n) < 0 {
                q.used = false;
                if q.done_mask() & expected == expected {
                    Self::add(&self.counters.stale, 1);
                } else {
                    Self::add(&self.counters.incomplete, 1);
                }
            }
        }
        let p = &self.pending[i];
        let parts = MvnParts {
            time: f64::from(p.time_code_ms) / 1000.0,
            poses: &p.poses,
            joints: (expected & 2 != 0).then_some(&p.joints[..]),
            linear: (expected & 4 != 0).then_some(&p.linear[..]),
            com: p.com.as_ref(),
        };
        let result = from_mvn(&parts, self.previous.as_ref());
        let time_code_ms = p.time_code_ms;
        self.pending[i].used = false;
        self.published = Some(n);
        match result {
            Ok(human) => {
                self.seq += 1;
                self.previous = Some(human);
                let live = LiveSample {
                    seq: self.seq,
                    sample_counter: n,
                    time_code_ms,
                    received_at: Instant::now(),
                    human,
                };
                self.writer.write(live);
                if let Some(tx) = &self.cfg.sink
                    && tx.try_send(live).is_err()
                {
                    Self::add(&self.counters.sink_dropped, 1);
                }
                Self::add(&self.counters.published, 1);
            }
            Err(_) => Self::add(&self.counters.conversion_errors, 1),
        }
    }
}
