//! Plastic projections (bistable on-chip synapses) and their learning gates.
//!
//! Steps:
//! 1. expand the pattern between source (pre) and destination (post) and add one plastic
//!    synapse per pair, weight = the potentiated weight (default level +1, in unit weights like
//!    a static weight; where it was written is kept in `Network::plastic_weights`), initial
//!    state from `init` (default low);
//! 2. the gate: learning needs pre-synaptic spikes, so a gate switches the *pre* population:
//!    - `silent(g...)`: every gate neuron inhibits every pre neuron (weight default level −4):
//!      while any gate neuron fires, the pre population is silent and nothing is learned;
//!    - `active(g...)`: an auxiliary inverter neuron `<pre>.inverter` with a tonic drive
//!      ([`super::INVERTER_TONIC_HZ`]) inhibits every pre neuron; every gate neuron inhibits
//!      the inverter (same weight), so the pre population is released only while a gate
//!      neuron fires;
//!    - `always`: no gate wiring.
//!
//!    The gate is recorded as a [`PlasticGate`] so back ends and dumps can show it.

use snn_lang::ast::{Gate, InitState, Plastic};

use super::projection::{describe, neuron_pairs};
use super::{Cx, INVERTER_TONIC_HZ, weight};
use crate::ir::{
    AuxKind, GateMode, InputSource, PlasticGate, PlasticState, Polarity, PopRole, ProjectionKind,
    Shape, Weight,
};

/// Potentiated weight when the source gives none.
pub const DEFAULT_PLASTIC_WEIGHT: Weight = Weight::Level(1);
/// Gate inhibition weight when the source gives none.
pub const DEFAULT_GATE_WEIGHT: Weight = Weight::Level(-4);

pub(crate) fn lower(cx: &mut Cx<'_>, p: &Plastic) {
    let src = cx.neurons(&p.source);
    let dst = cx.neurons(&p.target);
    if src.is_empty() || dst.is_empty() {
        return;
    }
    let pairs = neuron_pairs(cx, &p.pattern, &src, &dst, &p.target.name.name);
    let w = p.weight.as_ref().map_or(DEFAULT_PLASTIC_WEIGHT, weight);
    let init = match p.init {
        Some((InitState::High, _)) => PlasticState::High,
        _ => PlasticState::Low,
    };
    let name = format!(
        "{} => {} ({})",
        p.source.name.name,
        p.target.name.name,
        describe(&p.pattern)
    );
    let proj = cx.net.add_projection(name, p.span, ProjectionKind::Plastic);
    if let Some(written) = &p.weight {
        cx.net.plastic_weights.insert(proj, written.span);
    }
    for (a, b) in pairs {
        cx.net.connect_plastic(a, b, w, init, proj);
    }
    let Some(gate) = &p.gate else { return };
    let (pops, gw, mode, span) = match gate {
        Gate::Silent {
            pops,
            weight: gw,
            span,
        } => (pops, gw, GateMode::WhenSilent, *span),
        Gate::Active {
            pops,
            weight: gw,
            span,
        } => (pops, gw, GateMode::WhenActive, *span),
        Gate::Always(_) => return,
    };
    let gw = gw.as_ref().map_or(DEFAULT_GATE_WEIGHT, weight);
    let gate_neurons: Vec<_> = pops.iter().flat_map(|r| cx.neurons(r)).collect();
    // `silent`: every gate neuron to every pre neuron; `active`: into and out of the inverter.
    let most = match mode {
        GateMode::WhenSilent => gate_neurons.len().saturating_mul(src.len()),
        GateMode::WhenActive => gate_neurons.len().saturating_add(src.len()),
    };
    if !cx.budget(most, span) {
        return;
    }
    let pre = &p.source.name.name;
    let inverter = match mode {
        GateMode::WhenSilent => {
            let pairs: Vec<_> = gate_neurons
                .iter()
                .flat_map(|&g| src.iter().map(move |&s| (g, s)))
                .collect();
            cx.wire(
                format!("gate -| {pre}"),
                span,
                ProjectionKind::Gate,
                &pairs,
                gw,
            );
            None
        }
        GateMode::WhenActive => {
            let inv_name = format!("{pre}.inverter");
            let inv = cx.net.add_population(
                inv_name.clone(),
                Shape::D1(1),
                span,
                PopRole::Auxiliary(AuxKind::GateInverter),
            );
            let Some(n) = cx.net.neuron(inv, 0) else {
                return;
            };
            cx.net.add_input(
                InputSource::Tonic,
                n,
                Polarity::Exc,
                INVERTER_TONIC_HZ,
                span,
            );
            let to_inv: Vec<_> = gate_neurons.iter().map(|&g| (g, n)).collect();
            cx.wire(
                format!("gate -| {inv_name}"),
                span,
                ProjectionKind::Gate,
                &to_inv,
                gw,
            );
            let from_inv: Vec<_> = src.iter().map(|&s| (n, s)).collect();
            cx.wire(
                format!("{inv_name} -| {pre}"),
                span,
                ProjectionKind::Gate,
                &from_inv,
                gw,
            );
            Some(inv)
        }
    };
    cx.net.gates.push(PlasticGate {
        projection: proj,
        gate_neurons,
        mode,
        inverter,
        span,
    });
}
