//! Lowering: a checked `.snn` file ([`ast::File`]) to a [`Network`] of neurons, synapses and
//! input routes. One module per construct, each listing its steps:
//! - [`population`]: populations (plain, relation arrays and outputs, WTA members and pools),
//!   their settings (tonic drive, leak select, pins);
//! - [`projection`]: `connect` and the shared pattern expansion (one-to-one, all, map, pairs);
//! - [`relation`]: relation arrays (row / column / release inputs, diagonal read-outs);
//! - [`wta`]: winner-take-all groups (pool, inhibition, self-excitation, inputs);
//! - [`plastic`]: plastic projections and their learning gates;
//! - [`interface`]: sensors, commands, motor outputs and chip parameters.
//!
//! The front end's checker runs first ([`snn_lang::resolve`]), so lowering can rely on known
//! names, matching sizes and valid units; it reuses the checker's constant evaluation
//! ([`Resolved::eval`] and friends) so integer semantics live in one place. Whatever lowering
//! still finds wrong (an index map pointing outside its target, say) is reported with the span
//! of the construct, all errors at once.
//!
//! Order: populations are created in declaration order (a WTA pool right after its members),
//! then items are wired in source order, so handles and dumps follow the source.

mod interface;
mod plastic;
mod population;
mod projection;
mod relation;
mod wta;

use std::collections::BTreeMap;

use snn_lang::Resolved;
use snn_lang::ast::{self, Item, PopRef};
use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use crate::ir::{Network, NeuronId, PopId, ProjectionKind, Weight};

/// Rate (Hz) lowering gives a gate inverter's tonic drive; a target with a rate model
/// replaces it (and picks the row) in the rate stage ([`crate::rates`]).
pub const INVERTER_TONIC_HZ: f64 = 300.0;

/// Most neurons lowering builds: 2^20, sixteen times the largest target benchmarked (64K). A
/// bigger network is refused before anything is allocated, so a slip such as `pop a[4000000000]`
/// is an error (E1106) rather than memory exhaustion, and every size fits the IR's `u32` handles.
pub const MAX_NEURONS: usize = 1 << 20;

/// Most synapses lowering builds, all projections together: 2^24 (a 4096 × 4096 `all`). The
/// cross products (`all`, `map`, WTA pools, gates, relation inputs) are counted before they are
/// expanded; beyond the budget lowering stops with E1107 instead of allocating.
pub const MAX_SYNAPSES: usize = 1 << 24;

/// Shared state of one lowering run.
pub(crate) struct Cx<'a> {
    /// The checker's facts (constants, sizes).
    pub res: &'a Resolved,
    /// The network being built.
    pub net: Network,
    /// Source name -> population (an unnamed WTA pool is `<name>.pool`, not nameable in source).
    pub pops: BTreeMap<String, PopId>,
    /// Every error so far.
    pub errs: Vec<Diagnostic>,
    /// Synapses promised so far by [`Cx::budget`] (an upper bound of those built).
    pub planned_synapses: usize,
}

impl Cx<'_> {
    /// Records an evaluation error from the front end's evaluator (boxed there).
    #[allow(clippy::boxed_local)]
    pub fn eval_err(&mut self, d: Box<Diagnostic>) {
        self.errs.push(*d);
    }

    /// The virtual row a `row K` asks for (`Ok(None)` without one); `Err(())` after recording
    /// the error when K does not evaluate or is not a row index (E1105).
    pub fn virtual_row(&mut self, row: Option<&ast::Expr>) -> Result<Option<u8>, ()> {
        let Some(e) = row else { return Ok(None) };
        match self.res.eval(e, &[]) {
            Ok(k) if (0..=i64::from(u8::MAX)).contains(&k) => Ok(Some(k as u8)),
            Ok(k) => {
                self.errs.push(Diagnostic::error(
                    codes::E1105,
                    format!("virtual row {k} is not a row index"),
                    e.span,
                    "row",
                ));
                Err(())
            }
            Err(d) => {
                self.eval_err(d);
                Err(())
            }
        }
    }

    /// Reserves room for at most `count` synapses of the construct at `span`; false (and
    /// error E1107, reported once) when that would exceed [`MAX_SYNAPSES`].
    pub fn budget(&mut self, count: usize, span: Span) -> bool {
        let over = self.planned_synapses > MAX_SYNAPSES;
        self.planned_synapses = self.planned_synapses.saturating_add(count);
        if self.planned_synapses <= MAX_SYNAPSES {
            return true;
        }
        if !over {
            self.errs.push(
                Diagnostic::error(
                    codes::E1107,
                    "too many synapses to lower",
                    span,
                    format!("up to {count} synapses here"),
                )
                .with_note(format!(
                    "the network would have more than {MAX_SYNAPSES} synapses; no chip holds that many"
                )),
            );
        }
        false
    }

    /// The population and the selected index range of a reference.
    pub fn select(&mut self, r: &PopRef) -> Option<(PopId, std::ops::Range<usize>)> {
        let Some(&pop) = self.pops.get(&r.name.name) else {
            self.errs.push(Diagnostic::error(
                codes::E1100,
                format!("unknown population `{}`", r.name.name),
                r.name.span,
                "not declared",
            ));
            return None;
        };
        match self.res.pop_range(r) {
            Ok(range) => Some((pop, range)),
            Err(d) => {
                self.eval_err(d);
                None
            }
        }
    }

    /// The selected neurons of a reference, in order.
    pub fn neurons(&mut self, r: &PopRef) -> Vec<NeuronId> {
        match self.select(r) {
            Some((pop, range)) => range
                .filter_map(|i| self.net.neuron(pop, i as u32))
                .collect(),
            None => Vec::new(),
        }
    }

    /// Adds a projection with `pairs` of neurons, all with `weight` on the static array.
    pub fn wire(
        &mut self,
        name: String,
        span: Span,
        kind: ProjectionKind,
        pairs: &[(NeuronId, NeuronId)],
        weight: Weight,
    ) {
        if pairs.is_empty() {
            return;
        }
        let proj = self.net.add_projection(name, span, kind);
        for &(pre, post) in pairs {
            self.net.connect(pre, post, weight, proj);
        }
    }
}

/// The IR weight of a source weight.
pub(crate) fn weight(w: &ast::Weight) -> Weight {
    match w.kind {
        ast::WeightKind::Level(l) => Weight::Level(l),
        ast::WeightKind::Real(r) => Weight::Real(r),
    }
}

/// Lowers `file`: runs the front end's checks, then builds the network.
pub fn lower(file: &ast::File) -> Result<Network, Vec<Diagnostic>> {
    let res = snn_lang::resolve(file)?;
    lower_resolved(file, &res)
}

/// Lowers `file` with the checker's facts `res` already computed.
pub fn lower_resolved(file: &ast::File, res: &Resolved) -> Result<Network, Vec<Diagnostic>> {
    too_large(res)?;
    let mut cx = Cx {
        res,
        net: Network::new(),
        pops: BTreeMap::new(),
        errs: Vec::new(),
        planned_synapses: 0,
    };
    population::declare(&mut cx);
    for item in &file.items {
        match item {
            Item::Const(_) => {}
            Item::Params(p) => interface::params(&mut cx, p),
            Item::Pop(p) => population::settings(&mut cx, &p.name, &p.settings),
            Item::Relation(r) => relation::lower(&mut cx, r),
            Item::Wta(w) => wta::lower(&mut cx, w),
            Item::Connect(c) => projection::connect(&mut cx, c),
            Item::Plastic(p) => plastic::lower(&mut cx, p),
            Item::Sensor(s) => interface::sensor(&mut cx, s),
            Item::Command(c) => interface::command(&mut cx, c),
            Item::Motor(m) => interface::motor(&mut cx, m),
        }
    }
    if cx.errs.is_empty() {
        Ok(cx.net)
    } else {
        Err(cx.errs)
    }
}

/// E1106 when the file declares more than [`MAX_NEURONS`] neurons, at its largest population.
fn too_large(res: &Resolved) -> Result<(), Vec<Diagnostic>> {
    let total = res.neuron_count();
    let Some(largest) = res.pops.iter().max_by_key(|p| p.size) else {
        return Ok(());
    };
    if total <= MAX_NEURONS {
        return Ok(());
    }
    Err(vec![
        Diagnostic::error(
            codes::E1106,
            "network too large to lower",
            largest.span,
            format!("`{}` declares {} neurons", largest.name, largest.size),
        )
        .with_note(if total == usize::MAX {
            format!("the file declares more neurons than a 64-bit count holds; the compiler builds at most {MAX_NEURONS}")
        } else {
            format!("the file declares {total} neurons; the compiler builds at most {MAX_NEURONS}")
        }),
    ])
}
