//! Metrics on hand-made traces with answers derived by hand.

use snn_runtime::{MetricsConfig, summarize};
use snn_runtime::{ProbeWindow, Trace, TraceRow};

/// A 200 Hz trace over `secs` with gyro, goal and command given as functions of time in seconds.
fn trace(
    secs: f64,
    gyro: impl Fn(f64) -> i32,
    goal: impl Fn(f64) -> Option<usize>,
    command: impl Fn(f64) -> i32,
) -> Trace {
    let n = (secs * 200.0).round() as u64;
    let rows = (1..=n)
        .map(|k| {
            let t_us = k * 5_000;
            let t = t_us as f64 * 1e-6;
            // The loop records the goal set at the start of the tick ending at t.
            let tg = t - 0.005;
            TraceRow {
                t_us,
                gyro: gyro(t),
                bin: 0,
                goal: goal(tg),
                command: command(t),
                perturbation: 0.0,
            }
        })
        .collect();
    Trace {
        duration_us: n * 5_000,
        rows,
        bins: (0..5)
            .map(|b| (400.0 * b as f64, 400.0 * (b + 1) as f64))
            .collect(),
        ..Trace::default()
    }
}

const CFG: MetricsConfig = MetricsConfig {
    settle_hold: snn_runtime::Time(1_000_000),
    smoothing: snn_runtime::Time(100_000),
};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn first_step_settles_when_the_gyro_enters_the_bin() {
    let t = trace(
        5.0,
        |t| if t > 2.0 { 1000 } else { 300 },
        |_| Some(2),
        |_| 30,
    );
    let s = summarize(&t, &CFG, 42, 2.5, false);
    assert_eq!(s.steps.len(), 1);
    let st = &s.steps[0];
    assert_eq!(
        (st.from, st.goal, st.rising, st.reached),
        (None, 2, true, true)
    );
    assert!(close(st.settling_s.unwrap(), 2.0), "{:?}", st.settling_s);
    assert_eq!(st.overshoot, 0.0);
    assert_eq!((st.mean, st.std), (1000.0, 0.0));
    assert_eq!(s.neurons_used, 42);
    assert!(close(s.real_time_factor, 2.0));
    assert!(s.hold.is_none());
}

#[test]
fn overshoot_and_a_dip_delay_settling() {
    // Goal 1 (600) until 5 s, then goal 2: 1300 on (5, 6], 600 on (6, 6.4], then 1000 ± 50.
    let gyro = |t: f64| match t {
        t if t <= 5.0 => 600,
        t if t <= 6.0 => 1300,
        t if t <= 6.4 => 600,
        t => {
            1000 + if ((t * 200.0).round() as i64) % 2 == 0 {
                50
            } else {
                -50
            }
        }
    };
    let goal = |t: f64| Some(if t < 5.0 { 1 } else { 2 });
    let s = summarize(&trace(10.0, gyro, goal, |_| 0), &CFG, 0, 1.0, false);
    assert_eq!(s.steps.len(), 2);
    let first = &s.steps[0];
    assert!(close(first.settling_s.unwrap(), 0.0));
    let st = &s.steps[1];
    assert_eq!((st.from, st.goal, st.rising), (Some(1), 2, true));
    assert!(close(st.t_s, 5.0), "{}", st.t_s);
    assert!(close(st.settling_s.unwrap(), 1.4), "{:?}", st.settling_s);
    assert!(close(st.overshoot, 100.0), "{}", st.overshoot);
    assert_eq!(st.overshoot_bins, 1);
    assert!(close(st.mean, 1000.0), "{}", st.mean);
    // 720 samples alternating ±50: sample std = 50·sqrt(720/719).
    assert!(
        close(st.std, 50.0 * (720.0f64 / 719.0).sqrt()),
        "{}",
        st.std
    );
    assert!(close(st.length_s, 5.0));
}

#[test]
fn a_falling_step_that_never_arrives_is_not_reached() {
    let goal = |t: f64| Some(if t < 3.0 { 2 } else { 0 });
    let s = summarize(&trace(6.0, |_| 1000, goal, |_| 0), &CFG, 0, 1.0, false);
    let st = &s.steps[1];
    assert_eq!(
        (st.goal, st.rising, st.reached, st.settling_s),
        (0, false, false, None)
    );
    assert!(close(st.overshoot, 0.0));
    assert_eq!(st.mean, 1000.0);
}

#[test]
fn recovery_after_a_hold_is_measured_from_release() {
    let gyro = |t: f64| if t > 8.0 && t <= 13.0 { 0 } else { 600 };
    let cmd = |t: f64| {
        if t > 8.0 && t <= 12.0 {
            20 + (t - 8.0) as i32 * 10
        } else {
            20
        }
    };
    let mut t = trace(20.0, gyro, |_| Some(1), cmd);
    t.holds.push((8_000_000, 12_000_000));
    let s = summarize(&t, &CFG, 0, 1.0, false);
    let h = s.hold.unwrap();
    assert_eq!(
        (h.goal, h.command_before, h.command_peak, h.reached),
        (Some(1), 20, 60, true)
    );
    assert!(close(h.recovery_s.unwrap(), 1.0), "{:?}", h.recovery_s);
    assert!(close(h.length_s, 4.0));
}

#[test]
fn probes_time_from_the_goal_onset_and_hide_their_steps() {
    // Learning at goal 2 until 20 s; probe (20, 24): goal off for 1 s, then goal 2 again.
    let goal = |t: f64| {
        if (20.0..21.0).contains(&t) {
            None
        } else {
            Some(2)
        }
    };
    let gyro = |t: f64| if t > 20.0 && t <= 21.5 { 0 } else { 1000 };
    let mut t = trace(24.0, gyro, goal, |_| 0);
    t.probes.push(ProbeWindow {
        name: "learned_2".into(),
        start_us: 20_000_000,
        length_us: 4_000_000,
    });
    let s = summarize(&t, &CFG, 0, 1.0, false);
    assert_eq!(
        s.steps.len(),
        1,
        "the re-set inside the probe is not a step"
    );
    let p = &s.probes[0];
    assert_eq!(
        (p.name.as_str(), p.command.as_str(), p.reached),
        ("learned_2", "goal=2", true)
    );
    assert!(close(p.time_s.unwrap(), 0.5), "{:?}", p.time_s);
    // Same probe but the gyro never returns: not reached.
    let mut t2 = trace(24.0, |t| if t > 20.0 { 0 } else { 1000 }, goal, |_| 0);
    t2.probes = t.probes.clone();
    let p2 = &summarize(&t2, &CFG, 0, 1.0, true).probes[0];
    assert_eq!((p2.reached, p2.time_s), (false, None));
}

#[test]
fn the_fluctuation_is_pooled_over_the_steps_near_the_operating_point() {
    use snn_runtime::{StepMetrics, Summary};
    let step = |goal: usize, settling: Option<f64>, std: f64, plant: f64| StepMetrics {
        t_s: 0.0,
        from: None,
        goal,
        rising: true,
        reached: settling.is_some(),
        settling_s: settling,
        overshoot: 0.0,
        overshoot_bins: 0,
        mean: 200.0 + 400.0 * goal as f64,
        std,
        length_s: 10.0,
        plant_std: Some(plant),
    };
    let s = Summary {
        // Goal 2 twice: steady 9 s at std 60 and 3 s at std 100 (plant 50 and 70); goal 1 and an
        // unreached goal 2 are left out.
        steps: vec![
            step(2, Some(1.0), 60.0, 50.0),
            step(1, Some(1.0), 10.0, 10.0),
            step(2, Some(7.0), 100.0, 70.0),
            step(2, None, 500.0, 50.0),
        ],
        ..Summary::default()
    };
    let f = s
        .pooled_fluctuation(800.0, 1200.0)
        .expect("two steps qualify");
    assert_eq!(f.steps, 2);
    assert!(close(f.mean, 1000.0));
    // sqrt((9 * 60² + 3 * 100²) / 12) = sqrt(5200), sqrt((9 * 50² + 3 * 70²) / 12) = sqrt(3100).
    assert!(close(f.std, 5200f64.sqrt()), "{}", f.std);
    assert!(close(f.plant_std, 3100f64.sqrt()), "{}", f.plant_std);
    assert!(s.pooled_fluctuation(1200.0, 1600.0).is_none());
}
