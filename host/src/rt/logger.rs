//! The logger thread: per-tick records leave the real-time thread through
//! a lock-free single-producer single-consumer queue
//! ([`heapless::spsc::Queue`]) and are written as CSV by a thread of
//! their own.
//!
//! The real-time side only calls [`LogProducer::push`]: one wait-free
//! enqueue; when the queue is full the record is dropped and counted, so the
//! loop never waits for the disk. The logger drains the queue, writes through
//! a buffered writer, naps [`LOGGER_NAP`] when the queue is empty, and on
//! stop drains what is left and flushes.
use heapless::spsc::{Consumer, Producer, Queue};
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::{Scope, ScopedJoinHandle};
use std::time::Duration;

/// How long the logger sleeps when the queue is empty.
pub const LOGGER_NAP: Duration = Duration::from_millis(2);

/// A record that can be written as one CSV row.
pub trait CsvRecord {
    /// The header line (without newline).
    fn header() -> &'static str;
    /// Writes the row (without newline).
    fn write_row(&self, w: &mut dyn Write) -> io::Result<()>;
}

/// The real-time end of the log queue.
pub struct LogProducer<'q, R> {
    producer: Producer<'q, R>,
    dropped: &'q AtomicU64,
    pushed: u64,
}

impl<R> LogProducer<'_, R> {
    /// Enqueues `record` (wait-free); when the queue is full it is dropped
    /// and counted. Returns whether it was queued.
    #[inline]
    pub fn push(&mut self, record: R) -> bool {
        match self.producer.enqueue(record) {
            Ok(()) => {
                self.pushed += 1;
                true
            }
            Err(_) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Records queued so far.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }
}

/// What the logger did.
#[derive(Clone, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub struct LogReport {
    /// Rows written.
    pub written: u64,
    /// Records dropped because the queue was full.
    pub dropped: u64,
}

/// The queue and its counters; lives as long as the threads using it
/// (put it in a `Box` before a [`std::thread::scope`]).
pub struct LogQueue<R, const N: usize> {
    queue: Queue<R, N>,
    dropped: AtomicU64,
    stop: AtomicBool,
}

impl<R, const N: usize> Default for LogQueue<R, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<R, const N: usize> LogQueue<R, N> {
    /// An empty queue (holds `N - 1` records).
    pub const fn new() -> Self {
        LogQueue {
            queue: Queue::new(),
            dropped: AtomicU64::new(0),
            stop: AtomicBool::new(false),
        }
    }

    /// Splits into the real-time end and the logger's end, plus the stop
    /// flag the logger watches.
    pub fn split(&mut self) -> (LogProducer<'_, R>, LogConsumer<'_, R>) {
        let (p, c) = self.queue.split();
        (
            LogProducer {
                producer: p,
                dropped: &self.dropped,
                pushed: 0,
            },
            LogConsumer {
                consumer: c,
                dropped: &self.dropped,
                stop: &self.stop,
            },
        )
    }
}

/// The logger's end of the queue.
pub struct LogConsumer<'q, R> {
    consumer: Consumer<'q, R>,
    dropped: &'q AtomicU64,
    stop: &'q AtomicBool,
}

impl<'q, R: CsvRecord + Send> LogConsumer<'q, R> {
    /// Tells the logger to drain what is queued, flush and end.
    pub fn stop_flag(&self) -> &'q AtomicBool {
        self.stop
    }

    /// Writes the header and then rows until stopped (see the
    /// [module docs](self)); returns what was written.
    pub fn run(mut self, out: impl Write) -> io::Result<LogReport> {
        let mut w = io::BufWriter::with_capacity(1 << 16, out);
        writeln!(w, "{}", R::header())?;
        let mut written = 0;
        loop {
            let stopping = self.stop.load(Ordering::Acquire);
            let mut any = false;
            while let Some(r) = self.consumer.dequeue() {
                r.write_row(&mut w)?;
                w.write_all(b"\n")?;
                written += 1;
                any = true;
            }
            if stopping {
                break;
            }
            if !any {
                std::thread::sleep(LOGGER_NAP);
            }
        }
        w.flush()?;
        Ok(LogReport {
            written,
            dropped: self.dropped.load(Ordering::Relaxed),
        })
    }

    /// Runs [`LogConsumer::run`] on a thread named `name` in `scope`.
    pub fn spawn_scoped<'scope, 'env, W: Write + Send + 'scope>(
        self,
        scope: &'scope Scope<'scope, 'env>,
        name: &str,
        out: W,
    ) -> io::Result<ScopedJoinHandle<'scope, io::Result<LogReport>>>
    where
        'q: 'scope,
    {
        std::thread::Builder::new()
            .name(name.to_string())
            .spawn_scoped(scope, move || self.run(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Row(u64);
    impl CsvRecord for Row {
        fn header() -> &'static str {
            "k"
        }
        fn write_row(&self, w: &mut dyn Write) -> io::Result<()> {
            write!(w, "{}", self.0)
        }
    }

    #[test]
    fn rows_arrive_in_order_and_overflow_is_counted() {
        let mut q: Box<LogQueue<Row, 64>> = Box::default();
        let mut out = Vec::new();
        let (mut p, c) = q.split();
        // fill beyond capacity before the logger runs: 63 fit
        let queued = (0..100).filter(|&k| p.push(Row(k))).count();
        assert_eq!(queued, 63);
        let stop = c.stop_flag();
        let report = std::thread::scope(|s| {
            let h = c.spawn_scoped(s, "log-test", &mut out).unwrap();
            std::thread::sleep(Duration::from_millis(20));
            for k in 100..150 {
                while !p.push(Row(k)) {}
            }
            stop.store(true, Ordering::Release);
            h.join().unwrap().unwrap()
        });
        let text = String::from_utf8(out).unwrap();
        let rows: Vec<u64> = text.lines().skip(1).map(|l| l.parse().unwrap()).collect();
        let want: Vec<u64> = (0..63).chain(100..150).collect();
        assert_eq!(rows, want);
        assert_eq!(report.written, 113);
        assert!(report.dropped >= 37);
    }
}
