//! The ROLLS back end (`snn-rolls` runs nothing; the emulator lives in `snn-runtime`).
//!
//! What a user of the crate needs is re-exported here:
//! - the chip ([`Rolls`], `impl Target`), its facts ([`NEURONS`], the rows, the address map
//!   [`addr`], [`TauSelect`], [`StpLevel`], the default biases) and its rate model
//!   ([`RollsRates`], `Target::rate_model`);
//! - [`emit()`]: from the compiler's outputs to a checked [`ChipImage`] (design rules, params ->
//!   biases); [`compile_image`]: source text to image in one call (parse, check, compile, emit);
//! - [`ChipImage`] and its parts, plain data, with its invariants ([`ChipImage::validate`],
//!   [`ImageError`]) and bounds ([`limits`]);
//! - the typed AER words ([`AerWord`]): exact encode and decode of the 32-bit word.
//!
//! The formats and tables are modules, each a namespace of functions or constants:
//! - [`binary`], [`text`]: the `.rolls` file and the readable text form, both read and write.
//! - [`program`]: the AER programming stream of an image, its decoder (the load path) and the
//!   hash of the bias set it programs.
//! - [`inspect`]: summary, JSON and diff for `snn inspect` / `snn diff`.
//! - [`snapshot`]: the placement snapshot text and its logical diff (`snn snapshot`).
//! - [`bias`]: the 67 biases (ids, names, groups) and their coarse/fine current codes.
//! - [`circuit`]: circuit constants and the bias <-> physical parameter mapping.
//!
//! Data flow: `emit` → `ChipImage` → `binary::encode` (file) / `text::to_text` (review) /
//! `program::encode` (chip); loading goes `binary::decode` → `program::replay`.

mod aer;
pub mod bias;
pub mod binary;
pub mod circuit;
mod emit;
mod image;
pub mod inspect;
pub mod program;
mod rates;
pub mod snapshot;
mod spec;
pub mod text;

pub use aer::{
    AerDecodeError, AerEncodeError, AerWord, AerWordError, Dpi, LtpLatch, StpLatch, decode_words,
    encode_words,
};
pub use emit::{EmitMeta, WEIGHT_UNIT_CURRENT, compile_image, emit};
pub use image::{
    BiasCode, BiasOrigin, BiasSetting, ChipImage, CommandKind, CommandSpec, FORMAT_VERSION,
    ImageError, ImageItem, ImageProblem, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH, LatchArray,
    LatchMatrix, MatrixSizeError, Meta, NeuronSetting, PopShape, PopulationMap, Route, RouteSource,
    SensorSpec, Strategy, Tap, limits, stp_bits,
};
pub use rates::RollsRates;
pub use spec::{
    ARRAY_CELLS, BiasDefault, DefaultSource, LAB_BIASES, MAX_LEVEL, MAX_LEVEL_CURRENT, NEURONS,
    NON_PLASTIC_ROWS, PLASTIC_ROWS, ROWS, Rolls, RowKind, StpLevel, TauSelect, VIRTUAL_EXC_ROWS,
    VIRTUAL_INH_ROWS, VIRTUAL_ROWS, addr, bias_name, default_bias_currents, row_kind,
};
