//! The named builder of real-time threads.
//!
//! [`RtBuilder`] spawns a thread with a name and stack size, then, on that
//! thread and before the caller's code runs: `mlockall(MCL_CURRENT |
//! MCL_FUTURE)` (no page faults later), pre-faults [`RtConfig::prefault_stack`]
//! bytes of its stack, pins it to a CPU (`sched_setaffinity`), sets
//! `SCHED_FIFO` at the configured priority (`sched_setscheduler`) and a timer
//! slack of 1 ns (`prctl(PR_SET_TIMERSLACK)`). Each step's outcome is kept in
//! an [`RtSetup`]: without the privileges the thread says so (the caller
//! prints [`RtSetup::warnings`]) and runs anyway, unless
//! [`RtConfig::require_rt`] is set, in which case the spawn fails with
//! [`RtError::NotRealTime`] before the caller's code runs.
use std::fmt;
use std::thread::{JoinHandle, Scope, ScopedJoinHandle};

/// How a real-time thread is set up.
#[derive(Clone, Debug, PartialEq)]
pub struct RtConfig {
    /// Thread name (at most 15 bytes are shown by the kernel).
    pub name: String,
    /// `SCHED_FIFO` priority 1..=99; `None` keeps the normal scheduler.
    pub priority: Option<i32>,
    /// CPU to pin the thread to; `None` leaves the affinity alone.
    pub cpu: Option<usize>,
    /// Lock all current and future memory (`mlockall`).
    pub lock_memory: bool,
    /// Stack size (bytes).
    pub stack_size: usize,
    /// Bytes of stack touched before the caller's code runs.
    pub prefault_stack: usize,
    /// Timer slack (ns; the kernel's default is 50 µs).
    pub timer_slack_ns: u64,
    /// Fail instead of running without real-time settings.
    pub require_rt: bool,
}

/// Default `SCHED_FIFO` priority of the control thread.
pub const DEFAULT_PRIORITY: i32 = 80;

impl RtConfig {
    /// Defaults: `SCHED_FIFO` 80, last CPU, memory locked, 1 ns slack,
    /// 8 MiB stack of which 512 KiB pre-faulted, not required.
    pub fn new(name: &str) -> Self {
        let cpus = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        RtConfig {
            name: name.to_string(),
            priority: Some(DEFAULT_PRIORITY),
            cpu: Some(cpus.saturating_sub(1)),
            lock_memory: true,
            stack_size: 8 << 20,
            prefault_stack: 512 << 10,
            timer_slack_ns: 1,
            require_rt: false,
        }
    }
}

/// The outcome of one set-up step: `Ok`, or the OS error.
pub type StepResult = Result<(), std::io::Error>;

/// What the set-up achieved (see the [module docs](self)).
#[derive(Debug)]
pub struct RtSetup {
    /// `mlockall` (`None`: not asked for).
    pub mlockall: Option<StepResult>,
    /// CPU affinity (`None`: not asked for).
    pub affinity: Option<StepResult>,
    /// `SCHED_FIFO` (`None`: not asked for).
    pub scheduler: Option<StepResult>,
    /// Timer slack.
    pub timer_slack: StepResult,
    /// The settings asked for.
    pub config: RtConfig,
}

impl RtSetup {
    /// Whether everything asked for was set.
    pub fn is_real_time(&self) -> bool {
        let ok = |s: &Option<StepResult>| s.as_ref().is_none_or(|r| r.is_ok());
        ok(&self.mlockall) && ok(&self.affinity) && ok(&self.scheduler) && self.timer_slack.is_ok()
    }

    /// One line per step that failed, naming what could not be set and
    /// what it takes (empty when all is well).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let hint = "(needs root, CAP_SYS_NICE/CAP_IPC_LOCK or an rtprio/memlock limit in /etc/security/limits.conf)";
        if let Some(Err(e)) = &self.mlockall {
            w.push(format!(
                "mlockall failed: {e} {hint}; pages may fault on the real-time thread"
            ));
        }
        if let Some(Err(e)) = &self.affinity {
            w.push(format!(
                "pinning thread {} to CPU {} failed: {e}",
                self.config.name,
                self.config.cpu.unwrap_or(0)
            ));
        }
        if let Some(Err(e)) = &self.scheduler {
            w.push(format!(
                "SCHED_FIFO priority {} for thread {} failed: {e} {hint}; running with the normal scheduler",
                self.config.priority.unwrap_or(0),
                self.config.name
            ));
        }
        if let Err(e) = &self.timer_slack {
            w.push(format!(
                "timer slack {} ns failed: {e}",
                self.config.timer_slack_ns
            ));
        }
        w
    }

    /// A JSON summary.
    pub fn to_json(&self) -> serde_json::Value {
        let s = |r: Option<&StepResult>| match r {
            None => serde_json::Value::String("not requested".into()),
            Some(Ok(())) => serde_json::Value::String("ok".into()),
            Some(Err(e)) => serde_json::Value::String(format!("failed: {e}")),
        };
        serde_json::json!({
            "thread": self.config.name,
            "real_time": self.is_real_time(),
            "priority": self.config.priority,
            "cpu": self.config.cpu,
            "mlockall": s(self.mlockall.as_ref()),
            "affinity": s(self.affinity.as_ref()),
            "sched_fifo": s(self.scheduler.as_ref()),
            "timer_slack_ns": self.config.timer_slack_ns,
            "timer_slack": s(Some(&self.timer_slack)),
        })
    }
}

/// Why a real-time thread could not run.
#[derive(Debug)]
pub enum RtError {
    /// The thread could not be created.
    Spawn(std::io::Error),
    /// A setting is out of range.
    BadConfig(String),
    /// [`RtConfig::require_rt`] was set and a real-time setting failed
    /// (each failure listed).
    NotRealTime(Vec<String>),
}

impl fmt::Display for RtError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RtError::Spawn(e) => write!(f, "cannot spawn the real-time thread: {e}"),
            RtError::BadConfig(m) => write!(f, "real-time thread settings: {m}"),
            RtError::NotRealTime(w) => {
                write!(
                    f,
                    "real-time set-up required (--require-rt) but: {}",
                    w.join("; ")
                )
            }
        }
    }
}

impl std::error::Error for RtError {}

fn os_result(rc: libc::c_int) -> StepResult {
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[inline(never)]
fn prefault(bytes: usize) {
    // Touch the stack below this frame one page at a time.
    const CHUNK: usize = 4096;
    fn touch(left: usize) {
        let mut page = [0u8; CHUNK];
        // SAFETY: a volatile write to a local array.
        unsafe { std::ptr::write_volatile(page.as_mut_ptr(), 1) };
        std::hint::black_box(&mut page);
        if left > CHUNK {
            touch(left - CHUNK);
        }
        std::hint::black_box(&page);
    }
    touch(bytes);
}

/// Applies `cfg` to the calling thread.
pub fn apply(cfg: &RtConfig) -> RtSetup {
    let mlockall = cfg.lock_memory.then(|| {
        // SAFETY: plain syscall with constant flags.
        os_result(unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) })
    });
    if cfg.prefault_stack > 0 {
        prefault(cfg.prefault_stack.min(cfg.stack_size / 2));
    }
    let affinity = cfg.cpu.map(|cpu| {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET bounds
        // are checked below against CPU_SETSIZE.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if cpu >= libc::CPU_SETSIZE as usize {
                return Err(std::io::Error::from_raw_os_error(libc::EINVAL));
            }
            libc::CPU_SET(cpu, &mut set);
            os_result(libc::sched_setaffinity(
                0,
                std::mem::size_of::<libc::cpu_set_t>(),
                &set,
            ))
        }
    });
    let scheduler = cfg.priority.map(|prio| {
        let param = libc::sched_param {
            sched_priority: prio,
        };
        // SAFETY: `param` is valid; pid 0 is the calling thread.
        os_result(unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) })
    });
    // SAFETY: PR_SET_TIMERSLACK takes an unsigned long.
    let timer_slack = os_result(unsafe {
        libc::prctl(
            libc::PR_SET_TIMERSLACK,
            cfg.timer_slack_ns.max(1) as libc::c_ulong,
            0 as libc::c_ulong,
            0 as libc::c_ulong,
            0 as libc::c_ulong,
        )
    });
    RtSetup {
        mlockall,
        affinity,
        scheduler,
        timer_slack,
        config: cfg.clone(),
    }
}

/// Puts the calling thread under `SCHED_FIFO` at `priority`.
pub fn set_current_priority(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is valid; pid 0 is the calling thread.
    os_result(unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) })
}

/// What a thread's own attempt at `SCHED_FIFO` gave: the priority it runs
/// at, or why it could not.
pub type PriorityOutcome = Result<i32, String>;

/// Spawns a helper thread named `name` (one that feeds a real-time
/// thread: a network receiver, a frame I/O loop) that first puts itself
/// under `SCHED_FIFO` at `priority` when one is given, then runs `f`.
/// Returns once the priority is set, with its outcome: `None` when none
/// was asked for, else the priority or why it could not be set.
pub fn spawn_with_priority<F>(
    name: &str,
    priority: Option<i32>,
    f: F,
) -> std::io::Result<(JoinHandle<()>, Option<PriorityOutcome>)>
where
    F: FnOnce() + Send + 'static,
{
    let (told, outcome) = std::sync::mpsc::sync_channel(1);
    let handle = std::thread::Builder::new()
        .name(name.to_string())
        .spawn(move || {
            if let Some(p) = priority {
                let r = set_current_priority(p)
                    .map(|()| p)
                    .map_err(|e| format!("SCHED_FIFO {p}: {e}"));
                let _ = told.send(r);
            }
            f();
        })?;
    let set = priority.map(|_| {
        outcome
            .recv()
            .unwrap_or_else(|_| Err("the thread ended before setting it".into()))
    });
    Ok((handle, set))
}

/// Spawns real-time threads (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct RtBuilder {
    cfg: RtConfig,
}

impl RtBuilder {
    /// A builder with `cfg`.
    pub fn new(cfg: RtConfig) -> Self {
        RtBuilder { cfg }
    }

    fn check(&self) -> Result<(), RtError> {
        if let Some(p) = self.cfg.priority
            && !(1..=99).contains(&p)
        {
            return Err(RtError::BadConfig(format!(
                "SCHED_FIFO priority {p} is outside 1..=99"
            )));
        }
        if let Some(cpu) = self.cfg.cpu {
            let n = std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1);
            if cpu >= n {
                return Err(RtError::BadConfig(format!(
                    "CPU {cpu} does not exist (this machine has {n})"
                )));
            }
        }
        if self.cfg.stack_size < 64 << 10 {
            return Err(RtError::BadConfig(format!(
                "stack size {} bytes is below 64 KiB",
                self.cfg.stack_size
            )));
        }
        Ok(())
    }

    fn wrap<F, T>(cfg: RtConfig, f: F) -> impl FnOnce() -> Result<T, RtError>
    where
        F: FnOnce(&RtSetup) -> T,
    {
        move || {
            let setup = apply(&cfg);
            if cfg.require_rt && !setup.is_real_time() {
                return Err(RtError::NotRealTime(setup.warnings()));
            }
            Ok(f(&setup))
        }
    }

    /// Spawns `f` on a new real-time thread; `f` gets the set-up report.
    pub fn spawn<F, T>(self, f: F) -> Result<JoinHandle<Result<T, RtError>>, RtError>
    where
        F: FnOnce(&RtSetup) -> T + Send + 'static,
        T: Send + 'static,
    {
        self.check()?;
        std::thread::Builder::new()
            .name(self.cfg.name.clone())
            .stack_size(self.cfg.stack_size)
            .spawn(Self::wrap(self.cfg, f))
            .map_err(RtError::Spawn)
    }

    /// Spawns `f` on a new real-time thread in `scope` (it may borrow).
    pub fn spawn_scoped<'scope, 'env, F, T>(
        self,
        scope: &'scope Scope<'scope, 'env>,
        f: F,
    ) -> Result<ScopedJoinHandle<'scope, Result<T, RtError>>, RtError>
    where
        F: FnOnce(&RtSetup) -> T + Send + 'scope,
        T: Send + 'scope,
    {
        self.check()?;
        std::thread::Builder::new()
            .name(self.cfg.name.clone())
            .stack_size(self.cfg.stack_size)
            .spawn_scoped(scope, Self::wrap(self.cfg, f))
            .map_err(RtError::Spawn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_are_refused() {
        let mut c = RtConfig::new("t");
        c.priority = Some(100);
        assert!(matches!(
            RtBuilder::new(c).spawn(|_| ()),
            Err(RtError::BadConfig(_))
        ));
        let mut c = RtConfig::new("t");
        c.cpu = Some(100_000);
        assert!(matches!(
            RtBuilder::new(c).spawn(|_| ()),
            Err(RtError::BadConfig(_))
        ));
    }

    #[test]
    fn thread_runs_with_its_name_and_a_report() {
        let mut c = RtConfig::new("wm-rt-test");
        c.lock_memory = false; // keep the test process unlocked
        c.priority = None;
        let h = RtBuilder::new(c)
            .spawn(|s| {
                (
                    std::thread::current().name().map(String::from),
                    s.timer_slack.is_ok(),
                    s.scheduler.is_none(),
                )
            })
            .unwrap();
        let (name, slack, sched) = h.join().unwrap().unwrap();
        assert_eq!(name.as_deref(), Some("wm-rt-test"));
        assert!(slack && sched);
    }
}
