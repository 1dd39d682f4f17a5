//! The real-time machinery of the host: the named [`thread`] builder
//! (`mlockall`, CPU affinity, `SCHED_FIFO`, 1 ns timer slack), absolute
//! periodic deadlines ([`timing`]), allocation-free tick statistics
//! ([`stats`]) and the lock-free per-tick [`logger`].
//!
//! Nothing here allocates once a loop runs: the statistics are fixed
//! arrays, the log queue is a fixed ring allocated before the loop.
pub mod logger;
pub mod stats;
pub mod thread;
pub mod timing;

pub use logger::{CsvRecord, LogConsumer, LogProducer, LogQueue, LogReport};
pub use stats::{Histogram, TickStats};
pub use thread::{RtBuilder, RtConfig, RtError, RtSetup};
pub use timing::{Periodic, Wake, monotonic_ns, sleep_until_ns, thread_cpu_ns};
