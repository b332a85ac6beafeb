//! The closed loop with a tiny fake chip: a feedback law reaches its goals, holds recover,
//! interruption leaves complete files.

use std::ops::ControlFlow;

use snn_runtime::PopulationMap;
use snn_runtime::SimPushbot;
use snn_runtime::summarize;
use snn_runtime::{ChipError, SpikingChip};
use snn_runtime::{Experiment, ImageDescription, PopulationDesc, Runner};

#[path = "common/fake_law.rs"]
mod fake_law;
use fake_law::Law;

const F0: u8 = 10; // feedback neurons 10..15
const G0: u8 = 20; // goal neurons 20..25
const MR0: u8 = 100; // rate-coded motor neurons 100..105

/// A fake chip implementing an integral law on the *decoded* interface: it reads which feedback
/// neuron is stimulated (the IMU bin) and which goal neuron is inhibited, keeps a command level m
/// (0..4) that moves one step towards the goal every 400 ms, and fires Mr[0..=m] at 100 Hz, so the
/// decoder sees 10·(m+1) spikes per 100 ms. It also fires the stimulated F neuron at 100 Hz.
struct LawChip {
    law: Law,
    learning_calls: Vec<bool>,
}

impl LawChip {
    fn new() -> Self {
        LawChip {
            law: Law::default(),
            learning_calls: vec![],
        }
    }
}

impl SpikingChip for LawChip {
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        let law = &mut self.law;
        law.read(stimuli, F0, G0);
        while law.t < until_us {
            if law.t.is_multiple_of(10_000) {
                for j in 0..=law.m {
                    out.push((law.t, MR0 + j as u8));
                }
                if let Some(f) = law.f {
                    out.push((law.t, F0 + f as u8));
                }
            }
            law.tick();
        }
        out.sort_by_key(|s| s.0);
        Ok(())
    }

    fn set_learning(&mut self, enabled: bool) {
        self.learning_calls.push(enabled);
    }
}

fn image() -> ImageDescription {
    let pop = |name: &str, a: u8| PopulationDesc {
        name: name.into(),
        neurons: (a..a + 5).collect(),
    };
    fake_law::image(
        vec![pop("F", F0), pop("G", G0), pop("Mr", MR0)],
        F0,
        G0,
        MR0,
    )
}

const EXP: &str = r#"
duration = "36 s"
plant_seed = 5
[[event]]
at = 0
learning = true
[[event]]
at = 0
set = "goal"
value = 3
[[event]]
at = "10 s"
set = "goal"
value = 1
[[event]]
at = "20 s"
set = "goal"
value = 2
[[event]]
at = "26 s"
hold = "4 s"
"#;

#[test]
fn a_feedback_law_reaches_each_goal_and_recovers_from_a_hold() {
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let mut chip = LawChip::new();
    let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).unwrap();
    let mut ticks = 0;
    let out = Runner::new(&exp, &img)
        .on_progress(|p| {
            ticks += 1;
            assert!(p.t_us <= p.duration_us);
            ControlFlow::Continue(())
        })
        .run(&mut chip, &mut robot)
        .unwrap();
    assert_eq!(ticks, 360, "every 100 ms of 36 s");
    assert!(!out.interrupted);
    assert_eq!(chip.learning_calls, [true]);
    let t = &out.trace;
    assert_eq!(t.rows.len(), 7200);
    assert_eq!(t.motor.len(), 360);
    let s = summarize(
        t,
        &exp.metrics,
        img.neurons_used(),
        out.wall_s,
        out.interrupted,
    );
    assert_eq!(s.steps.len(), 3);
    let (up, down) = (&s.steps[0], &s.steps[1]);
    assert!(up.reached && up.rising && up.goal == 3, "{up:?}");
    assert!(up.settling_s.unwrap() < 3.0, "{up:?}");
    assert!(down.reached && !down.rising && down.goal == 1, "{down:?}");
    // Steady at u = 20: 600 units, std of the plant noise (≈ 57 units).
    assert!((down.mean - 600.0).abs() < 25.0, "{down:?}");
    assert!(down.std > 40.0 && down.std < 75.0, "{down:?}");
    let h = s.hold.unwrap();
    assert!(
        h.command_peak > h.command_before,
        "the law drives the motor up: {h:?}"
    );
    assert!(h.reached && h.recovery_s.unwrap() < 5.0, "{h:?}");
    assert_eq!(h.goal, Some(2));
    assert_eq!(s.neurons_used, 15);
    // The perturbation is in the trace.
    assert!(t.rows.iter().any(|r| r.perturbation == 1.0));
}

#[test]
fn an_interrupted_run_leaves_complete_files() {
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let mut robot = SimPushbot::new(&exp.plant, 1).unwrap();
    let out = Runner::new(&exp, &img)
        .on_progress(|p| {
            if p.t_us >= 2_000_000 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .run(&mut LawChip::new(), &mut robot)
        .unwrap();
    assert!(out.interrupted);
    assert_eq!(out.trace.duration_us, 2_000_000);
    let dir = std::env::temp_dir().join(format!("snn-loop-{}", std::process::id()));
    let pops = PopulationMap::new(
        img.populations
            .iter()
            .map(|p| (p.name.as_str(), p.neurons.as_slice())),
    );
    out.trace.write_csvs(&dir, &pops).unwrap();
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let lines: Vec<&str> = trace.lines().collect();
    assert_eq!(lines[0], "time_s,gyro,bin,goal,command,perturbation");
    assert_eq!(lines.len(), 401);
    assert!(lines.last().unwrap().starts_with("2.000,"));
    assert!(lines[1..].iter().all(|l| l.split(',').count() == 6));
    let spikes = std::fs::read_to_string(dir.join("spikes.csv")).unwrap();
    assert!(spikes.lines().any(|l| l.ends_with(",Mr,0")));
    assert!(spikes.lines().any(|l| l.contains(",F,")));
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_is_deterministic_and_checks_the_image_first() {
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let run = || {
        let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).unwrap();
        Runner::new(&exp, &img)
            .run(&mut LawChip::new(), &mut robot)
            .unwrap()
            .trace
    };
    assert_eq!(run(), run());
    let mut bad = img.clone();
    bad.commands.clear();
    let mut robot = SimPushbot::new(&exp.plant, 1).unwrap();
    let err = Runner::new(&exp, &bad)
        .run(&mut LawChip::new(), &mut robot)
        .unwrap_err();
    assert!(err.to_string().contains("unknown command `goal`"), "{err}");
    assert_eq!(robot.plant().now_us(), 0, "nothing ran");
}

#[test]
fn write_outputs_writes_every_file_and_a_readable_summary() {
    use snn_runtime::FigureSpec;
    use snn_runtime::write_outputs;
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).unwrap();
    let out = Runner::new(&exp, &img)
        .run(&mut LawChip::new(), &mut robot)
        .unwrap();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("loop_outputs");
    let _ = std::fs::remove_dir_all(&dir);
    let summary = write_outputs(&dir, &out, &exp, &img, &FigureSpec::paper("law chip")).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "figure.png",
            "figure.svg",
            "settling.png",
            "settling.svg",
            "spikes.csv",
            "summary.json",
            "trace.csv",
            "weights.csv"
        ]
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["steps"].as_array().unwrap().len(), summary.steps.len());
    for key in [
        "from",
        "goal",
        "reached",
        "settling_s",
        "overshoot",
        "mean",
        "std",
    ] {
        assert!(json["steps"][0].get(key).is_some(), "steps[] lacks {key}");
    }
    assert!(json["hold"]["recovery_s"].as_f64().unwrap() > 0.0);
    assert_eq!(json["neurons_used"], 15);
    assert!(json["real_time_factor"].as_f64().unwrap() > 0.0);
    // The law adds nothing to the plant's own noise at the steady speed (within 15 %).
    let down = &summary.steps[1];
    let ratio = down.std / down.plant_std.unwrap();
    assert!(
        ratio > 0.8 && ratio < 1.15,
        "std {} vs plant {:?}",
        down.std,
        down.plant_std
    );
}

/// A chip that fails after 1 s, like a lost connection to hardware.
struct FailingChip;

impl SpikingChip for FailingChip {
    fn advance(
        &mut self,
        until_us: u64,
        _stimuli: &[(u64, u32)],
        _out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        if until_us > 1_000_000 {
            return Err(ChipError::Link(std::io::Error::new(
                std::io::ErrorKind::ConnectionAborted,
                "connection lost",
            )));
        }
        Ok(())
    }
    fn set_learning(&mut self, _: bool) {}
}

#[test]
fn a_chip_error_ends_the_run_with_that_error() {
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let mut robot = SimPushbot::new(&exp.plant, 1).unwrap();
    let err = Runner::new(&exp, &img)
        .run(&mut FailingChip, &mut robot)
        .unwrap_err();
    assert_eq!(err.to_string(), "chip: connection lost");
}
