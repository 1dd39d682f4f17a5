//! The monotonic clock and absolute sleeps of the real-time loop.
//!
//! Times are nanoseconds of `CLOCK_MONOTONIC` as `i64`. [`Periodic`] keeps
//! absolute deadlines `t_k = t_0 + k T` and sleeps with
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, t_k)`, so errors never
//! accumulate. A tick that wakes after its *next* deadline has passed is an
//! *overrun*: the schedule skips the missed deadlines (counted in
//! [`Wake::missed`]) and continues on the period grid; whether their work is
//! run late is the caller's choice (`lifecycle::runner` runs it for a
//! simulated robot, never for hardware).

/// Now, on `CLOCK_MONOTONIC` (ns).
#[inline]
pub fn monotonic_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// CPU time of the calling thread (ns, `CLOCK_THREAD_CPUTIME_ID`): the
/// thread's own compute, without the time it was preempted (a stalled
/// virtual CPU may still count, where the guest has no steal-time
/// accounting).
#[inline]
pub fn thread_cpu_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// Sleeps until `deadline_ns` on `CLOCK_MONOTONIC` (absolute; resumes
/// after signals). Returns at once when the deadline has passed.
#[inline]
pub fn sleep_until_ns(deadline_ns: i64) {
    let ts = libc::timespec {
        tv_sec: deadline_ns.div_euclid(1_000_000_000),
        tv_nsec: deadline_ns.rem_euclid(1_000_000_000),
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be
        // null with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// What one wake-up of [`Periodic::wait`] measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wake {
    /// The deadline this wake-up was for (ns, monotonic).
    pub deadline_ns: i64,
    /// When the thread ran again (ns, monotonic).
    pub woke_ns: i64,
    /// `woke - deadline` (ns, ≥ 0 unless the clock misbehaves).
    pub latency_ns: i64,
    /// Deadlines skipped because the previous tick (or this wake-up)
    /// ran past them: 0 normally.
    pub missed: u64,
}

/// Absolute periodic deadlines (see the [module docs](self)).
#[derive(Clone, Copy, Debug)]
pub struct Periodic {
    period_ns: i64,
    next_ns: i64,
    ticks: u64,
}

impl Periodic {
    /// Deadlines every `period_ns` starting one period from now.
    /// `period_ns` must be positive (it is clamped to at least 1 µs).
    pub fn start(period_ns: i64) -> Self {
        let period_ns = period_ns.max(1_000);
        Periodic {
            period_ns,
            next_ns: monotonic_ns() + period_ns,
            ticks: 0,
        }
    }

    /// The period (ns).
    pub fn period_ns(&self) -> i64 {
        self.period_ns
    }

    /// The next deadline (ns, monotonic).
    pub fn next_deadline_ns(&self) -> i64 {
        self.next_ns
    }

    /// Wake-ups so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Sleeps until the next deadline and advances the schedule. If the
    /// following deadline has already passed when the thread runs again,
    /// the missed ones are skipped and counted in [`Wake::missed`].
    pub fn wait(&mut self) -> Wake {
        let deadline = self.next_ns;
        sleep_until_ns(deadline);
        let woke = monotonic_ns();
        self.ticks += 1;
        let mut next = deadline + self.period_ns;
        let mut missed = 0;
        if woke >= next {
            let behind = (woke - deadline) / self.period_ns;
            missed = behind as u64;
            next = deadline + (behind + 1) * self.period_ns;
        }
        self.next_ns = next;
        Wake {
            deadline_ns: deadline,
            woke_ns: woke,
            latency_ns: woke - deadline,
            missed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_stay_on_the_grid_and_overruns_skip() {
        let mut p = Periodic::start(1_000_000);
        let t0 = p.next_deadline_ns();
        let w = p.wait();
        assert_eq!(w.deadline_ns, t0);
        assert!(w.woke_ns >= t0);
        // Stall for 3.5 periods: the next wake-up reports missed deadlines
        // and the schedule stays on the grid.
        sleep_until_ns(monotonic_ns() + 3_500_000);
        let w = p.wait();
        assert!(w.missed >= 2, "{w:?}");
        assert_eq!((p.next_deadline_ns() - t0) % 1_000_000, 0);
        assert!(p.next_deadline_ns() > monotonic_ns() - 1_000_000);
    }

    #[test]
    fn sleep_until_the_past_returns() {
        let t = monotonic_ns();
        sleep_until_ns(t - 1_000_000_000);
        assert!(monotonic_ns() - t < 1_000_000_000);
    }
}
