//! The runtime: an emulated ROLLS chip in closed loop with a Pushbot plant.
//!
//! `snn-runtime` never parses `.snn` source. Its parts, each a private module whose API is
//! re-exported here:
//! - `emu` (public): the emulated chip (DPI neurons, synapse arrays, bistable plastic synapses,
//!   mismatch frozen per chip seed), programmed only by replaying AER words.
//! - `profile` (public): the paper's mismatch-measurement protocol.
//! - `session` (public): an image loaded on the emulated chip through AER, run in an experiment.
//! - `plant`: the Pushbot turning in place; `robot`: the `Robot` boundary (Pushbot command set).
//! - `interface`: IMU bins to stimulation, spike counts to motor commands.
//! - `experiment`, `metrics`, `trace`, `learned`, `plot`: closed-loop runs and what they
//!   produce; `output`: the one place files are written (atomically).

pub mod emu;
mod experiment;
mod interface;
mod learned;
mod metrics;
mod output;
mod plant;
mod plot;
pub mod profile;
mod robot;
pub mod session;
pub mod suite;
mod trace;

// The experiment file, its check against an image, and the closed loop that runs it.
pub use experiment::{
    Action, Event, Experiment, ExperimentError, ExperimentErrors, HoldBack, ImageDescription,
    OPEN_LOOP_TICK_US, OutputError, PopulationDesc, Progress, RunEnd, RunError, RunFiles,
    RunOutput, Runner, write_outputs,
};
// The chip boundary and the interface layer (sensor and command encoders, motor decoder).
#[cfg(any(test, feature = "test-support"))]
pub use interface::RateChip;
pub use interface::{
    ChipError, CommandBinding, CommandEncoder, InterfaceError, MotorDecoder, MotorSpec,
    MotorUpdate, STIMULUS_ADDRESSES, SensorBinding, SensorEncoder, SpikingChip, StimulusTrain,
    StimulusTrains, stimulus_address,
};
// What a run produces: the trace, the metrics, the learned weights and the figures.
pub use learned::{LearnedState, PlasticSynapse};
pub use metrics::{
    Fluctuation, HoldMetrics, MetricsConfig, MetricsStream, OpenLoopSummary, OpenProbe, OpenStats,
    PlasticCounts, PopulationSpikes, ProbeMetrics, StepMetrics, Summary, summarize,
};
pub use plot::{
    FigureData, FigureSpec, PanelGroup, PlotError, draw_run, draw_settling, write_run_figure,
    write_run_figure_data, write_settling_figure, write_settling_figure_data,
};
pub use trace::{
    OpenColumns, OpenRow, OpenTrace, PopulationMap, ProbeWindow, Recorder, Trace, TraceRow,
};
// The plant and the robot boundary.
pub use plant::{
    GyroSample, HoldConfig, HoldKind, Plant, PlantConfig, PlantError, Time, TimeError, TimeRange,
};
pub use robot::{
    Robot, RobotCommand, RobotError, RobotReply, SimPushbot, parse_command, parse_reply,
};
