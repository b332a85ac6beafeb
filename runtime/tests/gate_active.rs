//! `gate active(P)` (issue #18): the plastic projection learns only while P fires. The gate's
//! inverter gets its drive from the rate model; before, it was driven below threshold, never
//! fired, and learning went on whether P fired or not.

mod common;

use snn_rolls::ChipImage;
use snn_runtime::Experiment;
use snn_runtime::session;

const SRC: &str = include_str!("../../tests/fixtures/gate_active.snn");

fn image() -> ChipImage {
    common::ideal_image(SRC)
}

/// Learning phase 0-4 s (cue and drive on, the teacher too if `teach`), then the probe until
/// 6 s: learning frozen, drive off, cue and teacher on (the open gate lets the cue through, so
/// `out` fires only through what the cue learned).
fn experiment(teach: bool) -> Experiment {
    let from = if teach { "0 s" } else { "4 s" };
    let teacher = format!("[[event]]\nat = \"{from}\"\nswitch = \"teach_on\"\non = true\n");
    let src = format!(
        "duration = \"6 s\"\nplant_seed = 1\ngoal = \"cue_on\"\n\
         [[event]]\nat = \"0 s\"\nswitch = \"cue_on\"\non = true\n\
         [[event]]\nat = \"0 s\"\nswitch = \"drive_on\"\non = true\n\
         [[event]]\nat = \"0 s\"\nlearning = true\n{teacher}\
         [[event]]\nat = \"4 s\"\nswitch = \"drive_on\"\non = false\n\
         [[event]]\nat = \"4 s\"\nlearning = false\n"
    );
    Experiment::parse(&src).unwrap_or_else(|e| panic!("experiment: {e:?}"))
}

/// Spikes of population `name` in the probe, from 4.5 s to 6 s.
fn probe_spikes(img: &ChipImage, teach: bool, chip: u64, name: &str) -> usize {
    let out = session::run_experiment_quiet(img, chip, &experiment(teach)).expect("runs");
    let pop = img
        .meta
        .populations
        .iter()
        .find(|p| p.name == name)
        .expect("population in the image");
    out.trace
        .spikes
        .iter()
        .filter(|(t, n)| *t >= 4_500_000 && pop.phys.contains(n))
        .count()
}

#[test]
fn cue_learns_only_while_the_teacher_fires_on_chips_1_to_3() {
    let img = image();
    for chip in 1..=3 {
        let silent = probe_spikes(&img, false, chip, "out");
        assert_eq!(
            silent, 0,
            "chip {chip}: the cue drives `out` ({silent} spikes), but the teacher was silent while it learned"
        );
        let taught = probe_spikes(&img, true, chip, "out");
        assert!(
            taught >= 15,
            "chip {chip}: the cue drives `out` only {taught} times after learning with the teacher"
        );
    }
}
