//! A tiny network compiled from inline `.snn` source runs in closed loop on the emulated chip,
//! loaded through its AER programming stream: it reaches each goal, and the same seeds give the
//! same trace.

mod common;

use snn_rolls::ChipImage;
use snn_runtime::session::{self, SessionError};
use snn_runtime::{Experiment, RunOutput};
use snn_runtime::{MetricsConfig, Summary, summarize};

/// The two-goal network shared with the command-line tests (its header says what it does).
const SRC: &str = include_str!("../../tests/fixtures/two_goals.snn");

fn image() -> ChipImage {
    common::ideal_image(SRC)
}

const EXP: &str = r#"
duration = "12 s"
plant_seed = 4
[[event]]
at = "0 s"
set = "goal"
value = 0
[[event]]
at = "6 s"
set = "goal"
value = 1
"#;

fn summary(out: &RunOutput) -> Summary {
    summarize(
        &out.trace,
        &MetricsConfig::default(),
        6,
        out.wall_s,
        out.interrupted,
    )
}

#[test]
fn the_loaded_image_reaches_each_goal_on_two_chips() {
    let img = image();
    let exp = Experiment::parse(EXP).expect("valid experiment");
    for chip in [1, 2] {
        let out = session::run_experiment_quiet(&img, chip, &exp).expect("runs");
        assert!(!out.interrupted);
        assert_eq!(out.trace.duration_us, 12_000_000);
        // 2 400 gyro samples at 200 Hz, 120 motor windows of 100 ms.
        assert_eq!(out.trace.rows.len(), 2_400);
        assert_eq!(out.trace.motor.len(), 120);
        let s = summary(&out);
        assert_eq!(s.steps.len(), 2, "chip {chip}: {:?}", s.steps);
        for st in &s.steps {
            assert!(st.reached, "chip {chip}: {st:?}");
            assert!(st.settling_s.expect("settled") < 3.0, "chip {chip}: {st:?}");
        }
        // Goal 1 runs two drive neurons: a faster robot than goal 0.
        assert!(s.steps[1].mean > s.steps[0].mean + 400.0, "{:?}", s.steps);
        // Only the image's neurons fire, and the drive neurons are among them.
        let used: Vec<u8> = img
            .meta
            .populations
            .iter()
            .flat_map(|p| p.phys.clone())
            .collect();
        assert!(out.trace.spikes.iter().all(|(_, n)| used.contains(n)));
    }
}

#[test]
fn same_seeds_give_the_same_trace_and_another_chip_differs() {
    let img = image();
    let exp = Experiment::parse(EXP).expect("valid experiment");
    let run = |chip| {
        session::run_experiment_quiet(&img, chip, &exp)
            .expect("runs")
            .trace
    };
    let a = run(3);
    assert_eq!(a, run(3));
    assert!(a.spikes.len() > 500, "{} spikes", a.spikes.len());
    assert_ne!(a.spikes, run(4).spikes, "mismatch differs between chips");
}

#[test]
fn the_progress_callback_sees_the_run_and_can_stop_it() {
    let img = image();
    let exp = Experiment::parse(EXP).expect("valid experiment");
    let mut seen = Vec::new();
    let out = session::run_experiment(&img, 1, &exp, |p| {
        seen.push(p.t_us);
        if p.t_us >= 3_000_000 {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    })
    .expect("runs");
    assert!(out.interrupted);
    assert_eq!(out.trace.duration_us, 3_000_000);
    assert_eq!(seen.len(), 30, "every 100 ms");
    assert_eq!(seen[0], 100_000);
}

#[test]
fn an_experiment_that_does_not_fit_the_image_is_located_before_anything_runs() {
    let img = image();
    let bad = EXP.replace("value = 1", "value = 2").replace(
        "at = \"0 s\"\nset = \"goal\"",
        "at = \"0 s\"\nset = \"speed\"",
    );
    let exp = Experiment::parse(&bad).expect("valid on its own");
    let err = session::run_experiment(&img, 1, &exp, |_| {
        panic!("nothing may run for a mismatched experiment")
    })
    .unwrap_err();
    let SessionError::Experiment(errs) = &err else {
        panic!("expected located experiment errors, got {err}");
    };
    let text = err.to_string();
    assert_eq!(errs.0.len(), 2, "{text}");
    assert!(text.contains("6:7: unknown command `speed`"), "{text}");
    assert!(
        text.contains("11:9: command `goal` has values 0..=1, got 2"),
        "{text}"
    );
}

#[test]
fn load_programs_the_chip_through_its_aer_words() {
    use snn_runtime::SimPushbot;
    use snn_runtime::emu::{Chip, ChipConfig};
    use snn_runtime::{ImageDescription, Runner};
    let img = image();
    let words = snn_rolls::program::encode(&img).expect("encodes");
    let loaded = session::load(&img, 1, ChipConfig::default()).expect("loads");
    assert_eq!((loaded.now_us(), loaded.seed()), (0, 1));
    // Every bias word reached the chip.
    for w in &words {
        if let (snn_rolls::AerWord::Bias { id, .. }, Some(i)) = (w, w.bias_current()) {
            assert_eq!(loaded.biases()[usize::from(*id)], i, "bias {id}");
        }
    }
    // The latches matter: on an unprogrammed chip sel[0] cannot silence drive[1], so goal 0
    // drives the motor with both drive neurons.
    let exp = Experiment::parse(EXP).expect("valid experiment");
    let desc = ImageDescription::from_chip_image(&img).expect("describes");
    let run = |mut chip: Chip| {
        let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).expect("robot");
        let out = Runner::new(&exp, &desc)
            .run(&mut chip, &mut robot)
            .expect("runs");
        summary(&out).steps[0].mean
    };
    let programmed = run(loaded);
    let blank = run(Chip::new(1, ChipConfig::default()));
    assert!(
        programmed < 1000.0 && blank > programmed + 300.0,
        "{programmed} vs {blank}"
    );
}
