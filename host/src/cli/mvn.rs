//! `walkmimic mvn listen|decode`: the Xsens MVN network stream.
use crate::mvn_net::json::{datagram_json, live_json};
use crate::mvn_net::{Receiver, ReceiverConfig};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(clap::Subcommand, Debug)]
enum Sub {
    /// Receive the live stream; print decoded samples, and the statistics on exit.
    Listen {
        /// UDP port.
        #[arg(long, default_value_t = walkmimic_core::mvn::DEFAULT_PORT)]
        port: u16,
        /// Address to bind.
        #[arg(long, default_value = "0.0.0.0")]
        bind: std::net::IpAddr,
        /// Accept only this sender (IP or IP:PORT).
        #[arg(long)]
        sender: Option<String>,
        /// Character id to follow.
        #[arg(long, default_value_t = 0)]
        character_id: u8,
        /// JSON lines instead of text.
        #[arg(long)]
        json: bool,
        /// Exit after this many samples.
        #[arg(long)]
        count: Option<u64>,
        /// Exit after this many seconds.
        #[arg(long)]
        seconds: Option<f64>,
    },
    /// Decode one datagram saved to a file.
    Decode {
        /// The datagram's bytes.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs it.
pub fn run(a: Args) -> super::CliResult {
    match a.command {
        Sub::Decode { file, json } => {
            let bytes = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            let d = walkmimic_core::mvn::parse(&bytes)
                .map_err(|e| format!("{}: {e}", file.display()))?;
            let v = datagram_json(&d);
            if json {
                println!("{}", serde_json::to_string(&v)?);
            } else {
                println!("{}", serde_json::to_string_pretty(&v)?);
            }
            Ok(())
        }
        Sub::Listen {
            port,
            bind,
            sender,
            character_id,
            json,
            count,
            seconds,
        } => {
            let sender = match sender {
                None => None,
                Some(s) => Some(match s.parse::<SocketAddr>() {
                    Ok(a) => a,
                    Err(_) => SocketAddr::new(
                        s.parse()
                            .map_err(|_| format!("--sender {s}: not an address"))?,
                        0,
                    ),
                }),
            };
            let (tx, samples) = std::sync::mpsc::sync_channel(16_384);
            let cfg = ReceiverConfig {
                bind: SocketAddr::new(bind, port),
                sender,
                character_id,
                sink: Some(tx),
                ..Default::default()
            };
            let (rx, _reader) = Receiver::spawn(cfg)?;
            eprintln!("listening on {}", rx.local_addr());
            let stop = Arc::new(AtomicBool::new(false));
            let s2 = stop.clone();
            ctrlc::set_handler(move || s2.store(true, Ordering::Relaxed))?;
            let start = Instant::now();
            let mut printed = 0u64;
            let out = std::io::stdout();
            let mut out = std::io::BufWriter::new(out.lock());
            use std::io::Write;
            while !stop.load(Ordering::Relaxed) {
                if let Ok(s) = samples.recv_timeout(Duration::from_millis(20)) {
                    printed += 1;
                    if json {
                        writeln!(out, "{}", live_json(&s))?;
                    } else {
                        let k = |side| {
                            s.human
                                .angle(side, walkmimic_core::model::HumanDof::KneeFlexion)
                                .to_degrees()
                        };
                        writeln!(
                            out,
                            "sample {:>8}  t {:>9.3} s  knee R {:6.1}  L {:6.1} deg",
                            s.sample_counter,
                            s.time_code_ms as f64 / 1000.0,
                            k(walkmimic_core::model::Side::Right),
                            k(walkmimic_core::model::Side::Left)
                        )?;
                    }
                    out.flush()?;
                }
                if count.is_some_and(|c| printed >= c)
                    || seconds.is_some_and(|t| start.elapsed().as_secs_f64() >= t)
                {
                    break;
                }
            }
            drop(out);
            let stats = rx.stop();
            if json {
                println!("{}", serde_json::json!({ "stats": stats }));
            } else {
                eprintln!("{stats:#?}");
            }
            Ok(())
        }
    }
}
