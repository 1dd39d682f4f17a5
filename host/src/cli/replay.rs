//! `walkmimic replay FILE --to HOST:PORT [--speed X] [--loop]`: a recording
//! streamed as Xsens MVN datagrams (MXTP02, MXTP20, MXTP24), like a live suit.
use super::inspect::BvhArgs;
use crate::mvn_net::{ReplayOptions, replay};
use std::net::{ToSocketAddrs, UdpSocket};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Recording (.mvnx, .bvh or .c3d).
    pub file: PathBuf,
    /// Destination, e.g. 127.0.0.1:9763.
    #[arg(long)]
    pub to: String,
    /// Speed factor (1 = real time).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Start again at the end, until interrupted.
    #[arg(long = "loop")]
    pub looped: bool,
    /// Character id in the headers.
    #[arg(long, default_value_t = 0)]
    pub character_id: u8,
    /// Local address to send from.
    #[arg(long, default_value = "0.0.0.0:0")]
    pub from: String,
    /// Print the replay report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub bvh: BvhArgs,
}

/// Runs it.
pub fn run(a: Args) -> super::CliResult {
    let rec = a.bvh.load(&a.file)?;
    let target =
        a.to.to_socket_addrs()?
            .next()
            .ok_or_else(|| format!("--to {}: no address", a.to))?;
    let socket = UdpSocket::bind(&a.from)?;
    let opts = ReplayOptions {
        speed: a.speed,
        looped: a.looped,
        character_id: a.character_id,
        stop: Some(Arc::new(AtomicBool::new(false))),
    };
    let r = replay(&rec, &socket, target, &opts)?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "samples": r.samples, "datagrams": r.datagrams, "wall_s": r.wall_s,
                "first_to_last_s": r.first_to_last_s, "recording_duration_s": rec.duration(),
                "rate_hz": rec.rate_hz, "from": socket.local_addr()?.to_string(), "to": target.to_string(),
            })
        );
    } else {
        println!(
            "sent {} samples ({} datagrams) to {target} in {:.3} s (recording {:.3} s at {} Hz, speed {})",
            r.samples,
            r.datagrams,
            r.wall_s,
            rec.duration(),
            rec.rate_hz,
            a.speed
        );
    }
    Ok(())
}
