//! Replaying a recorded EtherCAT capture to the MainDevice: the master's
//! tests without a network.
//!
//! A capture is a classic pcap file (as `tcpdump -w` writes it) of the
//! master's interface: the master's frames (source MAC
//! `10:10:10:10:10:10`, ethercrab's) and the ring's replies. The replay
//! task takes every frame the master sends, checks that it is byte for byte
//! the next frame the master sent in the capture, and hands back the reply
//! recorded for it (the next recorded reply carrying the same EtherCAT
//! frame index). A frame that differs, or one the capture does not have, is
//! recorded in [`ReplayReport`] and ends the replay; the master then times
//! out, and the test reads the report to say where the run went another
//! way.
use ethercrab::{PduRx, PduTx};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// ethercrab's source MAC.
pub const MAINDEVICE_MAC: [u8; 6] = [0x10; 6];

/// A recorded capture: Ethernet frames in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Capture {
    /// The frames.
    pub frames: Vec<Vec<u8>>,
}

impl Capture {
    /// Parses a classic pcap file (micro- or nanosecond timestamps, either
    /// byte order, Ethernet link type).
    pub fn from_pcap(bytes: &[u8]) -> Result<Capture, String> {
        let header = bytes.get(0..24).ok_or("pcap: shorter than its header")?;
        let magic = u32::from_le_bytes([header[0], header[1], header[2], header[3]]);
        let le = match magic {
            0xA1B2_C3D4 | 0xA1B2_3C4D => true,
            0xD4C3_B2A1 | 0x4D3C_B2A1 => false,
            m => return Err(format!("pcap: bad magic {m:#010x}")),
        };
        let u32_at = |b: &[u8], at: usize| -> Option<u32> {
            let s = b.get(at..at + 4)?;
            let a = [s[0], s[1], s[2], s[3]];
            Some(if le {
                u32::from_le_bytes(a)
            } else {
                u32::from_be_bytes(a)
            })
        };
        let link = u32_at(header, 20).ok_or("pcap: header")?;
        if link != 1 {
            return Err(format!("pcap: link type {link}, not Ethernet"));
        }
        let mut frames = Vec::new();
        let mut at = 24;
        while at < bytes.len() {
            let incl = u32_at(bytes, at + 8)
                .ok_or_else(|| format!("pcap: record at {at} cut short"))?
                as usize;
            let data = bytes
                .get(at + 16..at + 16 + incl)
                .ok_or_else(|| format!("pcap: record at {at} cut short"))?;
            frames.push(data.to_vec());
            at += 16 + incl;
        }
        Ok(Capture { frames })
    }

    /// Writes the frames as a classic pcap file (microsecond timestamps,
    /// all zero).
    pub fn to_pcap(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(&0xA1B2_C3D4u32.to_le_bytes());
        out.extend_from_slice(&2u16.to_le_bytes());
        out.extend_from_slice(&4u16.to_le_bytes());
        out.extend_from_slice(&0i32.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&65535u32.to_le_bytes());
        out.extend_from_slice(&1u32.to_le_bytes());
        for f in &self.frames {
            out.extend_from_slice(&[0u8; 8]);
            out.extend_from_slice(&(f.len() as u32).to_le_bytes());
            out.extend_from_slice(&(f.len() as u32).to_le_bytes());
            out.extend_from_slice(f);
        }
        out
    }

    /// Only EtherCAT frames (ethertype 0x88A4).
    pub fn ethercat_only(mut self) -> Capture {
        self.frames
            .retain(|f| f.get(12..14) == Some(&[0x88, 0xA4][..]));
        self
    }

    /// Frames sent by the master.
    pub fn master_frames(&self) -> usize {
        self.frames.iter().filter(|f| is_master(f)).count()
    }
}

fn is_master(f: &[u8]) -> bool {
    f.get(6..12) == Some(&MAINDEVICE_MAC[..])
}

/// The EtherCAT frame index of the first PDU (payload byte 3).
fn pdu_index(f: &[u8]) -> Option<u8> {
    f.get(14 + 3).copied()
}

/// What the replay saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayReport {
    /// Master frames that matched the capture.
    pub matched: usize,
    /// Master frames the capture had.
    pub expected: usize,
    /// The first frame that went another way: (its number among the
    /// master's frames, what was sent, what the capture has).
    pub mismatch: Option<(usize, Vec<u8>, Option<Vec<u8>>)>,
}

/// The report of the last replay spawned in this process (for tests).
pub static LAST_REPORT: Mutex<Option<Arc<Mutex<ReplayReport>>>> = Mutex::new(None);

/// Starts the replay task on its own thread.
pub fn spawn(
    capture: Capture,
    mut tx: PduTx<'static>,
    mut rx: PduRx<'static>,
) -> Result<(JoinHandle<()>, Arc<AtomicBool>), String> {
    let mut requests: VecDeque<Vec<u8>> = VecDeque::new();
    let mut replies: Vec<(usize, Vec<u8>)> = Vec::new(); // (position, frame)
    for (k, f) in capture.frames.iter().enumerate() {
        if is_master(f) {
            requests.push_back(f.clone());
        } else {
            replies.push((k, f.clone()));
        }
    }
    // the position in the capture of each request, to find its reply after it
    let mut positions: VecDeque<usize> = capture
        .frames
        .iter()
        .enumerate()
        .filter(|(_, f)| is_master(f))
        .map(|(k, _)| k)
        .collect();
    let report = Arc::new(Mutex::new(ReplayReport {
        expected: requests.len(),
        ..ReplayReport::default()
    }));
    if let Ok(mut l) = LAST_REPORT.lock() {
        *l = Some(report.clone());
    }
    let done = Arc::new(AtomicBool::new(false));
    let done2 = done.clone();
    let mut used = vec![false; replies.len()];
    let h = std::thread::Builder::new()
        .name("ethercat-replay".into())
        .spawn(move || {
            let mut sent = 0usize;
            let mut failed = false;
            while !done2.load(Ordering::Relaxed) {
                let mut any = false;
                while let Some(frame) = tx.next_sendable_frame() {
                    any = true;
                    let mut reply: Option<Vec<u8>> = None;
                    let r = frame.send_blocking(|got| {
                        let want = requests.pop_front();
                        let pos = positions.pop_front();
                        let ok = !failed && want.as_deref() == Some(got);
                        if ok {
                            let idx = pdu_index(got);
                            let p = pos.unwrap_or(0);
                            if let Some((i, (_, f))) = replies
                                .iter()
                                .enumerate()
                                .find(|(i, (k, f))| !used[*i] && *k > p && pdu_index(f) == idx)
                            {
                                used[i] = true;
                                reply = Some(f.clone());
                            }
                            if let Ok(mut rep) = report.lock() {
                                rep.matched += 1;
                            }
                        } else if !failed {
                            failed = true;
                            if let Ok(mut rep) = report.lock() {
                                rep.mismatch = Some((sent, got.to_vec(), want));
                            }
                        }
                        sent += 1;
                        Ok(got.len())
                    });
                    if r.is_err() {
                        break;
                    }
                    if let Some(f) = reply {
                        let _ = rx.receive_frame(&f);
                    }
                }
                if !any {
                    std::thread::sleep(Duration::from_micros(20));
                }
            }
        })
        .map_err(|e| e.to_string())?;
    Ok((h, done))
}
