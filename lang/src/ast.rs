//! The owned syntax tree of a `.snn` file, with byte spans on every node.
//!
//! Produced by [`crate::parse`]; consumed by the checker ([`crate::check`]), the formatter
//! ([`crate::fmt`]) and the lowering in `snn-compiler`. Nothing here refers to pest. The tree
//! is exactly what the user wrote (no defaults filled in, no constants folded): the checker's
//! [`crate::check::Resolved`] holds the evaluated sizes and constants.
//!
//! Conventions:
//! - Every node that can be blamed in a diagnostic carries a [`Span`] (byte offsets).
//! - Names are [`Ident`]s (text + span); resolution happens in the checker.
//! - Quantities keep the number as written, its unit, and the value normalised to SI
//!   ([`Quantity::si`]: Hz, s, A, V).
//! - Index expressions distinguish constants ([`ExprKind::Const`]) from index variables
//!   ([`ExprKind::Var`]): a name is a variable where a construct binds it (the variable of
//!   `map(v -> ...)`, and `i` (row) and `j` (column) in a relation's `out` read-outs).

use crate::Span;

/// A whole `.snn` source file.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    /// The top-level items in source order.
    pub items: Vec<Item>,
    /// Every comment in the file, in source order (kept for the formatter).
    pub comments: Vec<Comment>,
    /// The whole file.
    pub span: Span,
}

/// A comment (`// ...` or `/* ... */`), kept so that `snn fmt` does not lose it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comment {
    /// The comment text including its `//` or `/* */` delimiters.
    pub text: String,
    /// Where it is.
    pub span: Span,
}

/// A name as written, with its place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ident {
    /// The name.
    pub name: String,
    /// Where it is written.
    pub span: Span,
}

/// One top-level item.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `const N = 5;`
    Const(ConstDecl),
    /// `params { tau_mem = 20 ms; }`
    Params(ParamsBlock),
    /// `pop goal[N] { tonic 400 Hz; }`
    Pop(PopDecl),
    /// `relation delta[N, N] { ... }`
    Relation(RelationDecl),
    /// `wta ms[N] { ... }`
    Wta(WtaDecl),
    /// `connect a -> b all +3;`
    Connect(Connect),
    /// `plastic learn -> mr all init low gate silent(dplus[1..]);`
    Plastic(Plastic),
    /// `sensor imu: gyro bins(N, 0 .. 2000) -> feedback at 800 Hz;`
    Sensor(Sensor),
    /// `command goal_cmd[N]: inhibit goal at 800 Hz;`
    Command(Command),
    /// `motor wheel = count(mr, 100 ms) * 4;`
    Motor(Motor),
}

impl Item {
    /// The span of the whole item (keyword to `;` or `}`).
    pub fn span(&self) -> Span {
        match self {
            Item::Const(x) => x.span,
            Item::Params(x) => x.span,
            Item::Pop(x) => x.span,
            Item::Relation(x) => x.span,
            Item::Wta(x) => x.span,
            Item::Connect(x) => x.span,
            Item::Plastic(x) => x.span,
            Item::Sensor(x) => x.span,
            Item::Command(x) => x.span,
            Item::Motor(x) => x.span,
        }
    }
}

// ------------------------------------------------------------------------ expressions

/// An integer expression (sizes, indices, range bounds).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where it is written (parentheses around it are not included).
    pub span: Span,
}

/// The forms of [`Expr`]. Parentheses leave no node: the tree encodes the grouping.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExprKind {
    /// An integer literal (non-negative; `-` is [`ExprKind::Neg`]).
    Int(i64),
    /// A reference to a `const`.
    Const(Ident),
    /// An index variable bound by the enclosing construct (`map(v -> ...)`, or `i`/`j` in `out`).
    Var(Ident),
    /// `-e`
    Neg(Box<Expr>),
    /// `lhs op rhs`
    Binary {
        /// The operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Expr>,
        /// Right operand.
        rhs: Box<Expr>,
    },
    /// `min(a, b, ...)` or `max(a, b, ...)` (at least one argument).
    Call {
        /// Which function.
        func: Func,
        /// The arguments.
        args: Vec<Expr>,
    },
}

/// Binary integer operators. Division truncates toward zero; division by zero is an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

impl BinOp {
    /// The operator as written.
    pub fn as_str(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

/// Built-in integer functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// Smallest argument.
    Min,
    /// Largest argument.
    Max,
}

impl Func {
    /// The function name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Func::Min => "min",
            Func::Max => "max",
        }
    }
}

/// A comparison `lhs op rhs` in a `when` clause (several are joined by `and`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cond {
    /// Left side.
    pub lhs: Expr,
    /// The comparison.
    pub op: CmpOp,
    /// Right side.
    pub rhs: Expr,
    /// The whole comparison.
    pub span: Span,
}

/// Comparison operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

impl CmpOp {
    /// The operator as written.
    pub fn as_str(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }
}

/// A range `lo..hi` (exclusive) or `lo..=hi` (inclusive); either bound may be omitted in a
/// slice (`dplus[1..]`), where the missing bound means the start or the end of the population.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Range {
    /// Lower bound (inclusive), if written.
    pub lo: Option<Expr>,
    /// Upper bound, if written.
    pub hi: Option<Expr>,
    /// `..=` (true) or `..` (false).
    pub inclusive: bool,
    /// The whole range.
    pub span: Span,
}

/// A single index or a range of indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Index {
    /// One index: `dplus[0]`, `i -> i + 1`.
    One(Expr),
    /// Several: `dplus[1..]`, `i -> 0..=i`.
    Range(Range),
}

impl Index {
    /// The span of the index or range.
    pub fn span(&self) -> Span {
        match self {
            Index::One(e) => e.span,
            Index::Range(r) => r.span,
        }
    }
}

/// A reference to a population, optionally sliced: `dminus`, `dplus[1..]`, `ms[0]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PopRef {
    /// The population (or relation array) name.
    pub name: Ident,
    /// The selected neurons; `None` means all of them.
    pub slice: Option<Index>,
    /// The whole reference.
    pub span: Span,
}

// ------------------------------------------------------------------------ values

/// A unit of a physical quantity as written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unit {
    /// `Hz`
    Hz,
    /// `kHz`
    KHz,
    /// `s`
    S,
    /// `ms`
    Ms,
    /// `us` or `µs`
    Us,
    /// `pA`
    PA,
    /// `nA`
    NA,
    /// `uA` or `µA`
    UA,
    /// `mV`
    MV,
    /// `V`
    V,
    /// Anything else (reported by the checker).
    Unknown(String),
}

/// The physical dimension of a [`Unit`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// A rate (Hz).
    Rate,
    /// A duration (s).
    Time,
    /// A current (A).
    Current,
    /// A voltage (V).
    Voltage,
}

impl Dim {
    /// Human name used in diagnostics.
    pub fn as_str(self) -> &'static str {
        match self {
            Dim::Rate => "rate",
            Dim::Time => "time",
            Dim::Current => "current",
            Dim::Voltage => "voltage",
        }
    }
}

impl Unit {
    /// Parses a unit as written (case-sensitive: `ms` is not `Ms`).
    pub fn from_text(text: &str) -> Unit {
        match text {
            "Hz" => Unit::Hz,
            "kHz" => Unit::KHz,
            "s" => Unit::S,
            "ms" => Unit::Ms,
            "us" | "µs" => Unit::Us,
            "pA" => Unit::PA,
            "nA" => Unit::NA,
            "uA" | "µA" => Unit::UA,
            "mV" => Unit::MV,
            "V" => Unit::V,
            other => Unit::Unknown(other.to_string()),
        }
    }

    /// The canonical spelling.
    pub fn as_str(&self) -> &str {
        match self {
            Unit::Hz => "Hz",
            Unit::KHz => "kHz",
            Unit::S => "s",
            Unit::Ms => "ms",
            Unit::Us => "us",
            Unit::PA => "pA",
            Unit::NA => "nA",
            Unit::UA => "uA",
            Unit::MV => "mV",
            Unit::V => "V",
            Unit::Unknown(t) => t,
        }
    }

    /// Dimension and factor to SI, `None` for an unknown unit.
    pub fn si(&self) -> Option<(Dim, f64)> {
        Some(match self {
            Unit::Hz => (Dim::Rate, 1.0),
            Unit::KHz => (Dim::Rate, 1e3),
            Unit::S => (Dim::Time, 1.0),
            Unit::Ms => (Dim::Time, 1e-3),
            Unit::Us => (Dim::Time, 1e-6),
            Unit::PA => (Dim::Current, 1e-12),
            Unit::NA => (Dim::Current, 1e-9),
            Unit::UA => (Dim::Current, 1e-6),
            Unit::MV => (Dim::Voltage, 1e-3),
            Unit::V => (Dim::Voltage, 1.0),
            Unit::Unknown(_) => return None,
        })
    }
}

/// A unit with its place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnitLit {
    /// The unit.
    pub unit: Unit,
    /// Where it is written.
    pub span: Span,
}

/// A number with an optional unit: `800 Hz`, `100 ms`, `20 pA`, `1.5`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The number as written (in the written unit).
    pub value: f64,
    /// The unit, if any (a missing unit is an error where a rate or time is expected).
    pub unit: Option<UnitLit>,
    /// The whole quantity.
    pub span: Span,
}

impl Quantity {
    /// The dimension, if the unit is known.
    pub fn dim(&self) -> Option<Dim> {
        self.unit.as_ref().and_then(|u| u.unit.si()).map(|(d, _)| d)
    }

    /// The value in SI units (Hz, s, A, V); the plain number if there is no or no known unit.
    pub fn si(&self) -> f64 {
        match self.unit.as_ref().and_then(|u| u.unit.si()) {
            Some((_, f)) => self.value * f,
            None => self.value,
        }
    }
}

/// A signed literal number (sensor ranges, gains, clamps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number {
    /// The value.
    pub value: f64,
    /// Where it is written.
    pub span: Span,
}

/// A synapse weight: a chip level or a real value to be quantised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weight {
    /// Level or real.
    pub kind: WeightKind,
    /// False if the user wrote no `+`/`-` (an error: the sign says excitatory or inhibitory).
    pub signed: bool,
    /// Where it is written.
    pub span: Span,
}

/// The two ways to write a weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightKind {
    /// An integer chip level, `+1..+4` excitatory or `-1..-4` inhibitory (written without a
    /// decimal point). Literals beyond `i8` saturate; the checker rejects anything outside ±1..±4.
    Level(i8),
    /// A real weight in level units (written with a decimal point, `+0.75`), quantised later.
    Real(f64),
}

impl Weight {
    /// True for a negative (inhibitory) weight.
    pub fn is_inhibitory(&self) -> bool {
        match self.kind {
            WeightKind::Level(l) => l < 0,
            WeightKind::Real(r) => r < 0.0,
        }
    }
}

// ------------------------------------------------------------------------ items

/// `const NAME = expr;`
#[derive(Clone, Debug, PartialEq)]
pub struct ConstDecl {
    /// The constant.
    pub name: Ident,
    /// Its value (may use earlier constants).
    pub value: Expr,
    /// The whole item.
    pub span: Span,
}

/// `params { name = value; ... }`: chip-global settings, validated by the back end.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamsBlock {
    /// The settings in order.
    pub params: Vec<Param>,
    /// The whole block.
    pub span: Span,
}

/// One `name = value;` in a `params` block.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The (possibly dotted) name, e.g. `tau_mem` or `syn.exc_fast.weight`.
    pub name: Ident,
    /// The value.
    pub value: Quantity,
    /// The whole entry.
    pub span: Span,
}

/// Neuron settings shared by populations, relation arrays and WTA groups.
#[derive(Clone, Debug, PartialEq)]
pub enum Setting {
    /// `tonic 400 Hz;`, `tonic 40 Hz on [0];` or `tonic 400 Hz row 3;`: a constant external
    /// drive (virtual excitatory synapse) of every neuron, or of the selected ones, optionally
    /// on a given virtual row.
    Tonic {
        /// The rate.
        rate: Quantity,
        /// The driven neurons; `None` means all.
        on: Option<Index>,
        /// The virtual excitatory row to use (`row k`), if given.
        row: Option<Expr>,
        /// The whole setting.
        span: Span,
    },
    /// `leak tau2;`: which of the chip's two leak settings the neurons use.
    Leak {
        /// `tau1` or `tau2`.
        which: Ident,
        /// The whole setting.
        span: Span,
    },
    /// `at 10..15;`: place the neurons on these physical neurons, in order.
    Pins {
        /// The physical neuron range.
        range: Range,
        /// The whole setting.
        span: Span,
    },
}

impl Setting {
    /// The span of the whole setting.
    pub fn span(&self) -> Span {
        match self {
            Setting::Tonic { span, .. }
            | Setting::Leak { span, .. }
            | Setting::Pins { span, .. } => *span,
        }
    }
}

/// `pop NAME[size];` or `pop NAME[size] { settings }`
#[derive(Clone, Debug, PartialEq)]
pub struct PopDecl {
    /// The population.
    pub name: Ident,
    /// Its size.
    pub size: Expr,
    /// Neuron settings (empty for the `;` form).
    pub settings: Vec<Setting>,
    /// True if written with a `{ }` block (kept so `fmt` keeps an empty block).
    pub block: bool,
    /// The whole item.
    pub span: Span,
}

/// How an input population drives a relation array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputRole {
    /// `rows X`: X[k] excites every neuron of row k.
    Rows,
    /// `cols Y`: Y[k] excites every neuron of column k (coincidence with the rows).
    Cols,
    /// `release Y`: Y[k] inhibits every neuron of column k, so column k is active only while
    /// Y[k] is silent (double inhibition).
    Release,
}

impl InputRole {
    /// The keyword.
    pub fn as_str(self) -> &'static str {
        match self {
            InputRole::Rows => "rows",
            InputRole::Cols => "cols",
            InputRole::Release => "release",
        }
    }
}

/// An index map `map(v -> target when cond)`: source neuron `v` drives the target index or
/// range (evaluated with `v` bound); the optional conditions select the source neurons.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Map {
    /// The variable, bound to the source index.
    pub var: Ident,
    /// The target index or range.
    pub target: Index,
    /// All must hold (empty: always).
    pub when: Vec<Cond>,
    /// The whole `map(...)`.
    pub span: Span,
}

/// One input of a relation array: `rows dminus map(k -> k + 1) +3;`
#[derive(Clone, Debug, PartialEq)]
pub struct RelInput {
    /// Rows, columns or release.
    pub role: InputRole,
    /// The input population.
    pub source: PopRef,
    /// Source index -> row/column index; `None` is the identity (sizes must then match).
    pub map: Option<Map>,
    /// The weight of each synapse.
    pub weight: Weight,
    /// The whole line.
    pub span: Span,
}

/// A preset read-out of a relation array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// `difference`: first[j - i] when j >= i, second[i - j - 1] when i > j
    /// (sizes cols and rows - 1).
    Difference,
    /// `sum`: first[min(i + j, cols - 1)], second[max(j - i, 0)] (sizes cols and cols).
    Sum,
}

impl Preset {
    /// The keyword.
    pub fn as_str(self) -> &'static str {
        match self {
            Preset::Difference => "difference",
            Preset::Sum => "sum",
        }
    }
}

/// An output population declared by a relation: `dplus[N]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutDecl {
    /// The new population.
    pub name: Ident,
    /// Its size.
    pub size: Expr,
    /// The whole declaration.
    pub span: Span,
}

/// A read-out of a relation array.
#[derive(Clone, Debug, PartialEq)]
pub enum Readout {
    /// `readout difference -> dplus[N], dminus[N - 1] +3;`
    Preset {
        /// Which preset.
        preset: Preset,
        /// The first output (D+ or R+).
        plus: OutDecl,
        /// The second output (D- or R-).
        minus: OutDecl,
        /// Weight of every read-out synapse.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// `out rplus[N] = [min(i + j, N - 1)] +3 when ...;`: array neuron (i, j) excites
    /// `rplus[index]` when all conditions hold.
    General {
        /// The output population.
        out: OutDecl,
        /// The target index, over `i` (row) and `j` (column).
        index: Expr,
        /// Weight of every read-out synapse.
        weight: Weight,
        /// All must hold (empty: every array neuron).
        when: Vec<Cond>,
        /// The whole line.
        span: Span,
    },
}

impl Readout {
    /// The span of the whole read-out line.
    pub fn span(&self) -> Span {
        match self {
            Readout::Preset { span, .. } | Readout::General { span, .. } => *span,
        }
    }
}

/// `relation NAME[rows, cols] { inputs; read-outs; settings }`: a 2-D array of neurons
/// A[i, j] (row i, column j) with its input and output wiring.
#[derive(Clone, Debug, PartialEq)]
pub struct RelationDecl {
    /// The array (usable as a population of rows*cols neurons, row-major).
    pub name: Ident,
    /// Number of rows.
    pub rows: Expr,
    /// Number of columns.
    pub cols: Expr,
    /// Row/column inputs in order.
    pub inputs: Vec<RelInput>,
    /// Read-outs in order.
    pub readouts: Vec<Readout>,
    /// Neuron settings of the array (e.g. `tonic` for double inhibition).
    pub settings: Vec<Setting>,
    /// The order of the lines in the block (kept for the formatter).
    pub order: Vec<RelLine>,
    /// The whole item.
    pub span: Span,
}

/// Which list a line of a relation block went to, in source order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelLine {
    /// `inputs[k]`
    Input(usize),
    /// `readouts[k]`
    Readout(usize),
    /// `settings[k]`
    Setting(usize),
}

/// `wta NAME[size] { pool 2 as NAME; excite +3; inhibit -4; lateral -4; self +1; from a, b +3; settings }`
#[derive(Clone, Debug, PartialEq)]
pub struct WtaDecl {
    /// The member population.
    pub name: Ident,
    /// Its size.
    pub size: Expr,
    /// Lines of the block in source order.
    pub items: Vec<WtaItem>,
    /// True if written with a `{ }` block.
    pub block: bool,
    /// The whole item.
    pub span: Span,
}

/// One line of a `wta` block.
#[derive(Clone, Debug, PartialEq)]
pub enum WtaItem {
    /// `pool 2;` or `pool 2 as NAME;`: size (and optional population name, default
    /// `<wta>.pool`) of the auxiliary inhibitory pool.
    Pool {
        /// The size.
        size: Expr,
        /// The pool's population name, if given with `as`.
        name: Option<Ident>,
        /// The whole line.
        span: Span,
    },
    /// `excite +3;`: member -> pool weight (excitatory).
    Excite {
        /// The weight.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// `inhibit -4;`: pool -> member weight (inhibitory).
    Inhibit {
        /// The weight.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// `lateral -4;`: every member inhibits every other member directly (inhibitory).
    Lateral {
        /// The weight.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// `self +1;`: self-excitation of each member (hysteresis).
    SelfExcite {
        /// The weight.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// `from rplus, rminus +3;`: one-to-one inputs.
    From {
        /// The inputs (each the size of the group).
        sources: Vec<PopRef>,
        /// The weight.
        weight: Weight,
        /// The whole line.
        span: Span,
    },
    /// A neuron setting of the members.
    Setting(Setting),
}

impl WtaItem {
    /// The span of the line.
    pub fn span(&self) -> Span {
        match self {
            WtaItem::Pool { span, .. }
            | WtaItem::Excite { span, .. }
            | WtaItem::Inhibit { span, .. }
            | WtaItem::Lateral { span, .. }
            | WtaItem::SelfExcite { span, .. }
            | WtaItem::From { span, .. } => *span,
            WtaItem::Setting(s) => s.span(),
        }
    }
}

/// A connectivity pattern between a source and a destination (after slicing).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Pattern {
    /// `one_to_one`: src[k] -> dst[k]; sizes must match.
    OneToOne(Span),
    /// `all`: every source neuron to every destination neuron.
    All(Span),
    /// `map(i -> expr)`: src[i] -> dst[expr] (or a range).
    Map(Map),
    /// `pairs(0 -> 1, 2 -> 3..5)`: explicit index pairs.
    Pairs {
        /// The pairs in order.
        pairs: Vec<Pair>,
        /// The whole `pairs(...)`.
        span: Span,
    },
}

impl Pattern {
    /// The span of the pattern.
    pub fn span(&self) -> Span {
        match self {
            Pattern::OneToOne(s) | Pattern::All(s) => *s,
            Pattern::Map(m) => m.span,
            Pattern::Pairs { span, .. } => *span,
        }
    }
}

/// `from -> to` in `pairs(...)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pair {
    /// Source index (constants only).
    pub from: Expr,
    /// Destination index or range.
    pub to: Index,
    /// The whole pair.
    pub span: Span,
}

/// `connect SRC -> DST pattern weight;`
#[derive(Clone, Debug, PartialEq)]
pub struct Connect {
    /// Source neurons.
    pub source: PopRef,
    /// Destination neurons.
    pub target: PopRef,
    /// Which pairs are connected.
    pub pattern: Pattern,
    /// The weight of every synapse.
    pub weight: Weight,
    /// The whole item.
    pub span: Span,
}

/// Initial state of a bistable plastic synapse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitState {
    /// Depressed (default).
    Low,
    /// Potentiated.
    High,
}

/// When a plastic projection may learn.
#[derive(Clone, Debug, PartialEq)]
pub enum Gate {
    /// `silent(a, b[1..])`: only while all listed neurons are silent (lowered to inhibition
    /// of the source by them).
    Silent {
        /// The gating neurons.
        pops: Vec<PopRef>,
        /// Weight of the gating inhibition, if given.
        weight: Option<Weight>,
        /// The whole gate.
        span: Span,
    },
    /// `active(a)`: only while some listed neuron fires (lowered through an inverter neuron).
    Active {
        /// The gating neurons.
        pops: Vec<PopRef>,
        /// Weight of the gating synapses, if given.
        weight: Option<Weight>,
        /// The whole gate.
        span: Span,
    },
    /// `always`: learning is never switched off.
    Always(Span),
}

impl Gate {
    /// The span of the gate.
    pub fn span(&self) -> Span {
        match self {
            Gate::Silent { span, .. } | Gate::Active { span, .. } | Gate::Always(span) => *span,
        }
    }
}

/// `plastic SRC -> DST pattern [weight] [init low|high] gate ...;`: bistable on-chip synapses.
#[derive(Clone, Debug, PartialEq)]
pub struct Plastic {
    /// Source neurons (the pre-synaptic, e.g. learning command).
    pub source: PopRef,
    /// Destination neurons.
    pub target: PopRef,
    /// Which pairs have a plastic synapse.
    pub pattern: Pattern,
    /// Weight of the potentiated state, if given (excitatory only).
    pub weight: Option<Weight>,
    /// Initial state, if given (default low).
    pub init: Option<(InitState, Span)>,
    /// The learning gate (missing: an error, reported by the checker).
    pub gate: Option<Gate>,
    /// The whole item.
    pub span: Span,
}

/// `bins(count, lo .. hi)`: the value range split into `count` equal bins.
#[derive(Clone, Debug, PartialEq)]
pub struct Bins {
    /// Number of bins.
    pub count: Expr,
    /// Lower end of the value range.
    pub lo: Number,
    /// Upper end of the value range.
    pub hi: Number,
    /// The whole `bins(...)`.
    pub span: Span,
}

/// `sensor NAME: channel bins(N, lo .. hi) -> POP at rate [row k];`: bin b stimulates POP[b].
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// The interface name.
    pub name: Ident,
    /// The input channel, e.g. `gyro`.
    pub channel: Ident,
    /// The binning.
    pub bins: Bins,
    /// The stimulated population (missing: an error, reported by the checker).
    pub target: Option<PopRef>,
    /// Stimulation rate of the neuron of the current bin.
    pub rate: Quantity,
    /// Virtual synapse row to use, if given.
    pub row: Option<Expr>,
    /// The whole item.
    pub span: Span,
}

/// Excite or inhibit, for command actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionKind {
    /// Stimulate an excitatory virtual synapse.
    Excite,
    /// Stimulate an inhibitory virtual synapse.
    Inhibit,
}

/// `inhibit goal, ms at 800 Hz [row k]`
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// Excite or inhibit.
    pub kind: ActionKind,
    /// The stimulated populations.
    pub targets: Vec<PopRef>,
    /// The stimulation rate.
    pub rate: Quantity,
    /// Virtual synapse row (of the action's polarity) to use, if given.
    pub row: Option<Expr>,
    /// The whole action.
    pub span: Span,
}

/// `command NAME[N]: actions;` (indexed: value g stimulates target[g]) or
/// `command NAME: actions;` (switch: while on, every neuron of the targets).
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// The interface name.
    pub name: Ident,
    /// Number of values of an indexed command; `None` for a switch.
    pub size: Option<Expr>,
    /// What happens.
    pub actions: Vec<Action>,
    /// The whole item.
    pub span: Span,
}

/// `motor NAME = count(POP, window) [* gain] [+ offset | - offset] [clamp lo .. hi];`
#[derive(Clone, Debug, PartialEq)]
pub struct Motor {
    /// The interface name.
    pub name: Ident,
    /// The counted neurons.
    pub source: PopRef,
    /// The counting window.
    pub window: Quantity,
    /// Gain applied to the count (default 1).
    pub gain: Option<Number>,
    /// Constant added after the gain (default 0), signed; its span covers the sign.
    pub offset: Option<Number>,
    /// Output clamp, if any.
    pub clamp: Option<(Number, Number)>,
    /// The whole item.
    pub span: Span,
}
