//! The paper's controller in closed loop with the Pushbot plant: `examples/controller.snn`,
//! compiled with the profile of a chip and run on that same emulated chip, must meet the
//! issue's bounds on fixed chip seeds.
//!
//! - Sweep (shortened: goals 0 -> 1 -> 2 -> 3 -> 4 -> 2 -> 0, steps of 1 and 2, 8 s each): every
//!   goal reached, median settling at most 5 s rising and 3 s falling, and the steady gyro
//!   fluctuation near the paper's operating point (mean 800-1200) at most 10 % above the
//!   plant's own noise.
//! - Stop-and-go (`examples/experiments/stop_and_go.toml`): the motor is driven up during the
//!   8 s hold and the gyro is back in the goal bin within 5 s of the release.
//! - Learning (`examples/experiments/learning.toml`: each goal 12 s with learning on, then each
//!   learned command alone): the learned commands reach their goal's bin within 1 s.
//!
//! The whole suite on 20 chips, mismatch-aware against naive placement, is a documented command
//! (docs/results.md), not a test. The chips here are fixed: 1, 2 and 5 pass the whole suite in
//! that run. Bounds, not traces: a legitimate change of the emulator moves spikes, and the
//! assertions only fail if the behaviour leaves the paper's envelope.

mod common;

use std::sync::OnceLock;

use common::{compile_for, read};
use snn_compiler::PlaceStrategy;
use snn_rolls::ChipImage;
use snn_runtime::Summary;
use snn_runtime::session;
use snn_runtime::{Experiment, RunOutput};

/// The chip seeds of these tests.
const SEEDS: [u64; 3] = [1, 2, 5];

/// The image of chip `seed`, compiled once per test binary.
fn image(seed: u64) -> &'static ChipImage {
    static IMAGES: [OnceLock<ChipImage>; 3] = [const { OnceLock::new() }; 3];
    let k = SEEDS.iter().position(|&s| s == seed).expect("a known seed");
    IMAGES[k].get_or_init(|| compile_for(seed, PlaceStrategy::Mismatch))
}

fn run(seed: u64, exp: &Experiment) -> (RunOutput, Summary) {
    let img = image(seed);
    let out = session::run_experiment_quiet(img, seed, exp).expect("runs");
    assert!(!out.interrupted);
    let neurons = img.meta.populations.iter().map(|p| p.phys.len()).sum();
    let s = out.summary(exp, neurons);
    (out, s)
}

fn median(mut xs: Vec<f64>) -> f64 {
    assert!(!xs.is_empty());
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// An experiment made of goal steps of `hold_s` seconds each, learning off.
fn steps(goals: &[usize], hold_s: u32) -> String {
    let mut t = format!(
        "duration = \"{} s\"\nplant_seed = 1\ngoal = \"goal_cmd\"\n\n\
         [[event]]\nat = \"0 s\"\nlearning = false\n",
        goals.len() as u32 * hold_s
    );
    for (k, g) in goals.iter().enumerate() {
        t += &format!(
            "\n[[event]]\nat = \"{} s\"\nset = \"goal_cmd\"\nvalue = {g}\n",
            k as u32 * hold_s
        );
    }
    t
}

#[test]
fn sweep_reaches_every_goal_settles_in_time_and_is_as_quiet_as_the_plant() {
    let exp = Experiment::parse(&steps(&[0, 1, 2, 3, 4, 2, 0], 8)).expect("valid");
    for seed in SEEDS {
        let (_, s) = run(seed, &exp);
        assert_eq!(s.steps.len(), 7, "chip {seed}");
        let (mut rise, mut fall) = (Vec::new(), Vec::new());
        for st in &s.steps {
            assert!(
                st.reached,
                "chip {seed}: goal {} not reached: {st:?}",
                st.goal
            );
            // The first step starts from rest at goal 0: no settling to speak of.
            if st.from.is_some() {
                let t = st.settling_s.expect("a reached step has settled");
                if st.rising { &mut rise } else { &mut fall }.push(t);
            }
            // No single step near the operating point much noisier than the plant.
            if (800.0..1200.0).contains(&st.mean) {
                let plant = st.plant_std.expect("plant noise known");
                assert!(
                    st.std <= 1.2 * plant,
                    "chip {seed}: gyro std {:.0} vs plant {plant:.0} at {:.0}",
                    st.std,
                    st.mean
                );
            }
        }
        // The bound: the steady fluctuation over the sweep, pooled over the steps in
        // the operating point's bin (goal 2, twice here), at most 10 % above the plant's.
        let f = s.pooled_fluctuation(800.0, 1200.0).expect("goal 2 settled");
        assert_eq!(f.steps, 2, "chip {seed}");
        assert!(
            f.std <= 1.1 * f.plant_std,
            "chip {seed}: pooled gyro std {:.0} vs plant {:.0} at {:.0}",
            f.std,
            f.plant_std,
            f.mean
        );
        assert!(median(rise.clone()) <= 5.0, "chip {seed}: rising {rise:?}");
        assert!(median(fall.clone()) <= 3.0, "chip {seed}: falling {fall:?}");
        // Each goal sits in its own bin: the speed grows with the goal.
        for w in s.steps[..5].windows(2) {
            assert!(w[1].mean > w[0].mean + 250.0, "chip {seed}: {:?}", s.steps);
        }
    }
}

#[test]
fn stop_and_go_drives_the_motor_up_during_the_hold_and_recovers() {
    let exp = Experiment::parse(&read("examples/experiments/stop_and_go.toml")).expect("valid");
    for seed in SEEDS {
        let (_, s) = run(seed, &exp);
        let h = s.hold.as_ref().expect("the experiment holds the robot");
        assert!(
            h.command_peak >= h.command_before + 15,
            "chip {seed}: the motor is not driven up during the hold: {h:?}"
        );
        let r = h.recovery_s.expect("back in the goal bin");
        assert!(h.reached && r <= 5.0, "chip {seed}: {h:?}");
    }
}

#[test]
fn learned_commands_alone_reach_their_goals() {
    // The shipped experiment: each goal 12 s with learning on (from 2 s), then each learned
    // command alone (goal off for 1.5 s, then goal g with the feedback controller inhibited).
    let exp = Experiment::parse(&read("examples/experiments/learning.toml")).expect("valid");
    for seed in SEEDS {
        let (_, s) = run(seed, &exp);
        assert_eq!(s.probes.len(), 5, "chip {seed}");
        for p in &s.probes {
            let t = p.time_s.filter(|_| p.reached);
            assert!(
                t.is_some_and(|t| t <= 1.0),
                "chip {seed}: probe {} not at its goal within 1 s: {p:?}",
                p.name
            );
        }
    }
}

#[test]
fn the_same_chip_and_seeds_give_the_same_closed_loop_trace() {
    let exp = Experiment::parse(&steps(&[0, 2], 3)).expect("valid");
    let (a, _) = run(SEEDS[0], &exp);
    let (b, _) = run(SEEDS[0], &exp);
    assert_eq!(a.trace, b.trace);
}
