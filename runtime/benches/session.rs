//! The whole closed loop on one core: `examples/controller.snn` compiled for chip 1 (ideal
//! profile, mismatch-aware placement), loaded through its AER words, run for 10 s of simulated
//! time with the Pushbot (goal 2 from t = 0, a 2 s hold at 5 s). The time per run divided into
//! 10 s is the loop's real-time factor with the paper's controller (emulator + interface +
//! plant + trace).
//!
//! `cargo bench -p snn-runtime --bench session` prints the real-time factor of one timed run,
//! then the divan measurement.
#![allow(clippy::print_stdout, missing_docs)]

use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy};
use snn_rolls::Rolls;
use snn_rolls::{ChipImage, CommandKind};
use snn_rolls::{EmitMeta, emit};
use snn_runtime::Experiment;
use snn_runtime::session;

fn controller() -> ChipImage {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/controller.snn");
    let src = std::fs::read_to_string(path).expect("examples/controller.snn");
    let file = snn_lang::parse(&src).expect("the controller parses");
    let profile = MismatchProfile::ideal("ideal", snn_rolls::NEURONS as u32, 100.0);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    let c = snn_compiler::compile(&file, &Rolls::new(), &profile, &cfg).expect("compiles");
    let meta = EmitMeta {
        source: src.clone(),
        profile_chip_id: profile.chip.clone(),
    };
    emit(&c.network, &c.info, &c.placement, &c.quantized, &meta).expect("emits")
}

/// The experiment, naming the image's first indexed command as the goal (whatever the
/// controller calls it).
fn experiment(img: &ChipImage) -> Experiment {
    let goal = img
        .commands
        .iter()
        .find(|c| matches!(c.kind, CommandKind::Select(_)))
        .map(|c| c.name.clone())
        .expect("the controller has an indexed goal command");
    let text = format!(
        "duration = \"10 s\"\ngoal = \"{goal}\"\nplant_seed = 1\n\
         [[event]]\nat = 0\nset = \"{goal}\"\nvalue = 2\n\
         [[event]]\nat = \"5 s\"\nhold = \"2 s\"\n"
    );
    Experiment::parse(&text).expect("valid experiment")
}

fn main() {
    let img = controller();
    let exp = experiment(&img);
    let out = session::run_experiment_quiet(&img, 1, &exp).expect("runs");
    println!(
        "controller closed loop, 10 s simulated: {:.3} s wall, {:.1}x real time, {} spikes",
        out.wall_s,
        10.0 / out.wall_s,
        out.trace.spikes.len()
    );
    divan::main();
}

#[divan::bench(sample_count = 5)]
fn controller_10s(b: divan::Bencher) {
    let img = controller();
    let exp = experiment(&img);
    b.bench(|| session::run_experiment_quiet(&img, 1, &exp).expect("runs"));
}
