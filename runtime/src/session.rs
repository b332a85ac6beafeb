//! A closed-loop session on the emulated chip: load a chip image the way hardware is loaded,
//! then run an experiment with the simulated Pushbot.
//!
//! - [`load`] programs a fresh chip instance **only** by replaying the image's AER programming
//!   stream ([`snn_rolls::program::encode`]) through [`Chip::apply`], the path a real ROLLS is
//!   programmed by, and returns the [`Chip`]: it is the loop's
//!   [`SpikingChip`](crate::interface::SpikingChip) itself. Host-side parts of the image (routes, taps, sensors, commands) never reach
//!   the chip; the interface layer uses them through [`ImageDescription`].
//! - [`run_experiment`] checks the experiment against the image (located errors before anything
//!   runs), loads the chip, builds the [`SimPushbot`] from the experiment's plant settings and
//!   plant seed, and runs the [`Runner`].
//!
//! Everything is deterministic: the chip's mismatch comes from `chip_seed`, the plant's noise
//! from the experiment's `plant_seed`, so the same inputs give the same trace bit for bit (only
//! the wall-clock fields of the output differ).

use std::ops::ControlFlow;

use snn_rolls::ChipImage;
use snn_rolls::program::{self, ProgramError};

use crate::emu::{Chip, ChipConfig, EmuError};
use crate::experiment::{
    Experiment, ExperimentErrors, ImageDescription, OutputError, Progress, RunError, RunFiles,
    RunOutput, Runner,
};
use crate::interface::InterfaceError;
use crate::learned::LearnedState;
use crate::metrics::Summary;
use crate::plot::FigureSpec;
use crate::robot::{RobotError, SimPushbot};
use crate::trace::PopulationMap;

/// Why a session could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The image has no valid programming stream.
    #[error("cannot program the chip: {0}")]
    Program(#[from] ProgramError),
    /// The emulator refused a programming word.
    #[error("the emulated chip refused programming word {index}: {error}")]
    Load {
        /// Index of the word in the stream.
        index: usize,
        /// Why.
        error: EmuError,
    },
    /// The image's routes or taps cannot drive the interface layer.
    #[error("the image's interface is unusable: {0}")]
    Interface(#[from] InterfaceError),
    /// The experiment does not fit the image (located in the experiment file).
    #[error("{0}")]
    Experiment(#[from] ExperimentErrors),
    /// The simulated robot could not be built from the plant settings.
    #[error("cannot build the simulated robot: {0}")]
    Robot(#[from] RobotError),
    /// The run failed after it started.
    #[error("the run failed: {0}")]
    Run(#[from] RunError),
    /// The run's output files could not be written.
    #[error("{0}")]
    Output(#[from] OutputError),
}

/// A fresh chip instance `chip_seed` programmed with `image` by replaying its AER programming
/// stream word by word (the hardware path), at time 0.
pub fn load(image: &ChipImage, chip_seed: u64, cfg: ChipConfig) -> Result<Chip, SessionError> {
    let words = program::encode(image)?;
    let mut chip = Chip::new(chip_seed, cfg);
    for (index, w) in words.into_iter().enumerate() {
        chip.apply(w)
            .map_err(|error| SessionError::Load { index, error })?;
    }
    Ok(chip)
}

/// Runs `exp` on chip instance `chip_seed` (default [`ChipConfig`]) programmed with `image`, in
/// closed loop with a [`SimPushbot`] built from the experiment's plant settings and plant seed.
///
/// The experiment is checked against [`ImageDescription::from_chip_image`] first, so a
/// mismatch (unknown command, value out of range, no sensor or motor) is reported, located in
/// the experiment file, before the chip is built or anything runs. `progress` is called every
/// 100 ms of simulated time; `ControlFlow::Break(())` stops the run early (the output is then
/// marked `interrupted`). The output's `learned` holds the plastic synapses read back from the
/// chip where the run ended.
pub fn run_experiment(
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
    progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<RunOutput, SessionError> {
    let (desc, mut chip, mut robot) = prepare(image, chip_seed, exp)?;
    let mut out = Runner::new(exp, &desc)
        .on_progress(progress)
        .run(&mut chip, &mut robot)?;
    out.learned = LearnedState::read(image, &chip);
    Ok(out)
}

/// Runs `exp` like [`run_experiment`] and writes its outputs into `dir` (created if missing)
/// as the run goes: `trace.csv`, `spikes.csv` (2-D populations indexed `"row,col"`, from the
/// image's shapes), then `weights.csv` (the plastic synapses' initial and final states),
/// `summary.json`, `figure.png/.svg` and `settling.png/.svg` drawn with
/// `figure`. Memory stays bounded whatever the duration ([`RunFiles`]); the files are those
/// [`write_outputs`](crate::write_outputs) writes from the whole trace. A run
/// stopped by `progress` writes everything simulated so far, marked `"interrupted": true`. On
/// an error the CSV files are removed (files already written stay). Returns the summary.
pub fn run_experiment_to(
    dir: &std::path::Path,
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
    figure: &FigureSpec,
    progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Summary, SessionError> {
    run_recorded(Some(dir), image, chip_seed, exp, figure, progress)
}

/// Runs `exp` like [`run_experiment`] keeping only its metrics (bounded memory) and returns
/// its summary; nothing is written.
pub fn run_experiment_summary(
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
    progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Summary, SessionError> {
    run_recorded(
        None,
        image,
        chip_seed,
        exp,
        &FigureSpec::paper(""),
        progress,
    )
}

fn run_recorded(
    dir: Option<&std::path::Path>,
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
    figure: &FigureSpec,
    progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Summary, SessionError> {
    let (desc, mut chip, mut robot) = prepare(image, chip_seed, exp)?;
    let pops = PopulationMap::with_shapes(
        image
            .meta
            .populations
            .iter()
            .map(|p| (p.name.as_str(), p.phys.as_slice(), Some(p.shape))),
    );
    let mut files = match dir {
        Some(d) => RunFiles::create(Some(d), exp, pops, true).map_err(OutputError::from)?,
        None => RunFiles::summary_only(exp),
    };
    let end = Runner::new(exp, &desc)
        .on_progress(progress)
        .run_recording(&mut chip, &mut robot, &mut files)?;
    files.set_learned(LearnedState::read(image, &chip));
    Ok(files.finish(dir, end, exp, &desc, figure)?)
}

/// What every run starts from: the image's interface with `exp` checked against it (before
/// anything is built), then the programmed chip and the robot.
fn prepare(
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
) -> Result<(ImageDescription, Chip, SimPushbot), SessionError> {
    let desc = ImageDescription::from_chip_image(image)?;
    exp.check(&desc)?;
    let chip = load(image, chip_seed, ChipConfig::default())?;
    let robot = SimPushbot::new(&exp.plant, exp.plant_seed)?;
    Ok((desc, chip, robot))
}

/// [`run_experiment`] without a progress callback.
pub fn run_experiment_quiet(
    image: &ChipImage,
    chip_seed: u64,
    exp: &Experiment,
) -> Result<RunOutput, SessionError> {
    run_experiment(image, chip_seed, exp, |_| ControlFlow::Continue(()))
}
