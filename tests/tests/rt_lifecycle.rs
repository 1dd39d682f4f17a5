//! The lifecycle supervisor (`walkmimic::lifecycle::Supervisor`) without
//! real time: a fake controller puts arbitrary commands (NaN, jumps,
//! targets beyond the limits) through it, and the human input is made
//! stale, ended or stopped by a signal. Whatever happens, every command sent
//! stays within the position, velocity and acceleration limits; each stop
//! names its reason and ends at rest.
#![allow(clippy::needless_range_loop)] // joint loops over several arrays
use proptest::prelude::*;
use walkmimic::lifecycle::{HumanInput, LifecycleParams, Phase, Stepper, StopReason, Supervisor};
use walkmimic::safety::{DEFAULT_ACCELERATION, SafetyLimits};
use walkmimic_core::control::controller::{ControllerError, ControllerState, Output};
use walkmimic_core::control::{ControlError, Measurement, ZmpSource};
use walkmimic_core::human::HumanSample;
use walkmimic_core::robot::NQ;

const DT: f64 = 1e-3;

/// Replays a scripted list of commands (the last one repeated), or fails.
struct Scripted {
    commands: Vec<[f64; NQ]>,
    k: usize,
    fail_at: Option<usize>,
    /// The step count when `finish` was first called.
    finished_at: Option<usize>,
}

impl Scripted {
    /// Commands `q` on every tick.
    fn holding(q: [f64; NQ]) -> Self {
        Scripted {
            commands: vec![q],
            k: 0,
            fail_at: None,
            finished_at: None,
        }
    }
}

impl Stepper for Scripted {
    fn step(&mut self, _h: &HumanSample, _m: &Measurement) -> Result<Output, ControllerError> {
        let k = self.k;
        self.k += 1;
        if self.fail_at == Some(k) {
            return Err(ControllerError::Control(ControlError::Parameter {
                name: "scripted failure",
                value: k as f64,
            }));
        }
        let q = *self.commands.get(k).or(self.commands.last()).unwrap();
        Ok(Output {
            q_cmd: q,
            qd_cmd: [0.0; NQ],
            state: ControllerState::Walking,
            report: None,
            pattern: None,
            frame: None,
        })
    }
    fn finish(&mut self) -> Result<(), ControllerError> {
        self.finished_at.get_or_insert(self.k);
        Ok(())
    }
}

fn limits() -> SafetyLimits {
    SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap()
}

fn mid() -> [f64; NQ] {
    let l = limits();
    let mut q = [0.0; NQ];
    for j in 0..NQ {
        q[j] = 0.5 * (l.joints[j].lower + l.joints[j].upper);
    }
    q
}

/// Checks each command against the limits; returns (velocity, command).
struct Checker {
    prev: [f64; NQ],
    prev_v: [f64; NQ],
    l: SafetyLimits,
}

impl Checker {
    fn check(&mut self, q: &[f64; NQ], what: &str) {
        for j in 0..NQ {
            let lj = &self.l.joints[j];
            assert!(
                q[j].is_finite() && q[j] >= lj.lower && q[j] <= lj.upper,
                "{what}: joint {j} at {}",
                q[j]
            );
            let v = (q[j] - self.prev[j]) / DT;
            assert!(
                v.abs() <= lj.velocity * (1.0 + 1e-9) + 1e-9,
                "{what}: joint {j} velocity {v}"
            );
            let a = (v - self.prev_v[j]) / DT;
            assert!(
                a.abs() <= lj.acceleration * (1.0 + 1e-6) + 1e-6,
                "{what}: joint {j} acceleration {a}"
            );
            self.prev_v[j] = v;
        }
        self.prev = *q;
    }
}

/// Runs the supervisor: a person standing still (both feet down: double
/// support) sends samples at 100 Hz until `human_until` (s), then nothing;
/// a signal arrives at `signal_at`. Returns the supervisor after it stopped
/// (or after `max_t`).
fn drive(
    sup: &mut Supervisor,
    stepper: &mut impl Stepper,
    start: &[f64; NQ],
    human_until: f64,
    signal_at: Option<f64>,
    max_t: f64,
) -> (f64, Checker) {
    let mut c = Checker {
        prev: *start,
        prev_v: [0.0; NQ],
        l: limits(),
    };
    let mut sample = HumanSample::zero(0.0);
    let mut last_new = f64::NEG_INFINITY;
    let mut have = false;
    let mut k = 0u64;
    loop {
        let t = k as f64 * DT;
        k += 1;
        let mut new = false;
        if t <= human_until && k % 10 == 1 {
            sample = HumanSample::zero(t);
            last_new = t;
            new = true;
            have = true;
        }
        if let Some(ts) = signal_at
            && t >= ts
        {
            sup.request_stop(t, StopReason::Signal(15));
        }
        let m = Measurement {
            q: *sup.shaper().q(),
            zmp: ZmpSource::None,
        };
        let out = sup.tick(
            t,
            HumanInput {
                sample: have.then_some(&sample),
                new,
                age: t - last_new,
                last: false,
            },
            &m,
            stepper,
        );
        c.check(&out.q_cmd, &format!("t {t:.3} {:?}", out.phase));
        if sup.phase() == Phase::Stopped || t > max_t {
            return (t, c);
        }
    }
}

#[test]
fn moves_to_start_waits_for_double_support_imitates_and_stops_when_the_stream_goes_stale() {
    let l = limits();
    let mut start_meas = mid();
    start_meas[3] = l.joints[3].lower; // a knee at its stop
    let target = {
        let mut q = mid();
        q[0] += 0.2;
        q
    };
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start_meas, &target).unwrap();
    let plan_t = sup.plan().duration;
    assert!(plan_t >= 1.0);
    let mut s = Scripted::holding(target);
    let (t_end, _) = drive(&mut sup, &mut s, &start_meas, 3.0, None, 10.0);
    let times = sup.times;
    let finish = LifecycleParams::default().stale_finish;
    let at_start = times.at_start.expect("reached the start pose");
    assert!((at_start - plan_t).abs() < 0.01, "{at_start} vs {plan_t}");
    let imitating = times.imitating.expect("imitation began");
    // double support of a person standing still is known after t_on (80 ms)
    assert!(imitating - at_start < 0.2, "{imitating} - {at_start}");
    match sup.reason() {
        Some(StopReason::HumanStale { age }) => assert!(age > 0.1 && age < 0.102, "{age}"),
        r => panic!("stop reason {r:?}"),
    }
    // stale at 3.1 s: the walk is finished on the last sample, then it stops
    let finishing = times.finishing.expect("the walk was finished");
    assert!((finishing - 3.1).abs() < 0.003, "finishing at {finishing}");
    let ticks_before = ((finishing - imitating) / DT).round() as usize;
    let at = s
        .finished_at
        .expect("the controller was told the walk ended");
    assert!(at.abs_diff(ticks_before) <= 2, "finish after {at} steps");
    let stopping = times.stopping.unwrap();
    assert!(
        (stopping - 3.1 - finish).abs() < 0.003,
        "stopping at {stopping}"
    );
    assert!(t_end < 3.2 + finish, "stopped at {t_end}");
    assert!(sup.shaper().at_rest());
    assert!(s.k > 1000 + 2900, "the controller ran {} ticks", s.k);
    // with no finish the robot brakes as the stream goes stale
    let params = LifecycleParams {
        stale_finish: 0.0,
        ..LifecycleParams::default()
    };
    let mut sup = Supervisor::new(params, l, DT, &start_meas, &target).unwrap();
    let mut s = Scripted::holding(target);
    let (t_end, _) = drive(&mut sup, &mut s, &start_meas, 3.0, None, 10.0);
    assert!(matches!(sup.reason(), Some(StopReason::HumanStale { .. })));
    let stopping = sup.times.stopping.unwrap();
    assert!((stopping - 3.1).abs() < 0.003, "stopping at {stopping}");
    assert!(t_end < 3.2, "stopped at {t_end}");
    assert!(sup.times.finishing.is_none() && s.finished_at.is_none());
}

#[test]
fn a_signal_a_controller_error_and_commands_beyond_the_limits_stop_it_each_with_its_reason() {
    let l = limits();
    let start = mid();
    // signal while waiting (no human at all)
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start, &start).unwrap();
    let mut s = Scripted::holding(start);
    drive(&mut sup, &mut s, &start, -1.0, Some(1.5), 10.0);
    assert_eq!(sup.reason(), Some(StopReason::Signal(15)));
    assert_eq!(s.k, 0, "never imitated");
    // controller error
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start, &start).unwrap();
    let mut s = Scripted {
        commands: vec![start],
        k: 0,
        fail_at: Some(300),
        finished_at: None,
    };
    drive(&mut sup, &mut s, &start, 100.0, None, 10.0);
    assert!(
        matches!(sup.reason(), Some(StopReason::Controller(_))),
        "{:?}",
        sup.reason()
    );
    // a command beyond the upper limit of joint 4
    let mut far = start;
    far[4] = l.joints[4].upper + 0.01;
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start, &start).unwrap();
    let mut s = Scripted {
        commands: vec![start, start, far],
        k: 0,
        fail_at: None,
        finished_at: None,
    };
    drive(&mut sup, &mut s, &start, 100.0, None, 10.0);
    assert_eq!(
        sup.reason(),
        Some(StopReason::LimitWouldBeCrossed {
            joint: 4,
            value: far[4]
        })
    );
    // NaN
    let mut nan = start;
    nan[7] = f64::NAN;
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start, &start).unwrap();
    let mut s = Scripted {
        commands: vec![start, nan],
        k: 0,
        fail_at: None,
        finished_at: None,
    };
    drive(&mut sup, &mut s, &start, 100.0, None, 10.0);
    assert_eq!(
        sup.reason(),
        Some(StopReason::CommandNotFinite { joint: 7 })
    );
    // a jump within the limits the shaper cannot follow
    let mut jump = start;
    jump[1] = l.joints[1].upper;
    let mut sup = Supervisor::new(LifecycleParams::default(), l, DT, &start, &start).unwrap();
    let mut s = Scripted {
        commands: vec![start, jump],
        k: 0,
        fail_at: None,
        finished_at: None,
    };
    drive(&mut sup, &mut s, &start, 100.0, None, 10.0);
    match sup.reason() {
        Some(StopReason::CommandNotFollowable {
            joint: 1,
            deviation,
        }) => {
            assert!(deviation > LifecycleParams::default().max_deviation)
        }
        r => panic!("{r:?}"),
    }
}

fn command() -> impl Strategy<Value = [f64; NQ]> {
    let l = limits();
    proptest::collection::vec((0u8..40, -0.2f64..1.2), NQ).prop_map(move |v| {
        let mut q = [0.0; NQ];
        for j in 0..NQ {
            let (lo, hi) = (l.joints[j].lower, l.joints[j].upper);
            q[j] = match v[j].0 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                _ => lo + v[j].1 * (hi - lo),
            };
        }
        q
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Arbitrary measured start poses and command sequences: the commands
    /// sent never cross a limit, and a run that stops ends at rest.
    #[test]
    fn whatever_the_controller_says_the_commands_stay_within_the_limits(
        start in proptest::collection::vec(0.0f64..=1.0, NQ),
        commands in proptest::collection::vec(command(), 1..200),
        repeat in 1usize..20,
        deviation in 0.01f64..10.0,
    ) {
        let l = limits();
        let mut q0 = [0.0; NQ];
        for j in 0..NQ {
            q0[j] = l.joints[j].lower + start[j] * (l.joints[j].upper - l.joints[j].lower);
        }
        let params = LifecycleParams {
            max_deviation: deviation,
            min_move_time: 0.0,
            ..LifecycleParams::default()
        };
        let mut sup = Supervisor::new(params, l, DT, &q0, &mid()).unwrap();
        let cmds: Vec<[f64; NQ]> = commands.iter().flat_map(|c| std::iter::repeat_n(*c, repeat)).collect();
        let mut s = Scripted { commands: cmds, k: 0, fail_at: None, finished_at: None };
        let (_, _) = drive(&mut sup, &mut s, &q0, 30.0, None, 40.0);
        prop_assert_eq!(sup.phase(), Phase::Stopped);
        prop_assert!(sup.shaper().at_rest());
    }
}
