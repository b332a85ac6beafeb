//! `emit`: from the compiler's outputs (a validated [`Network`] with its [`NetworkInfo`],
//! [`Placement`] and [`Quantized`]) to a checked [`ChipImage`].
//!
//! Steps, in order (each collects all its errors; the first step with errors stops the pass):
//! 1. map: every logical neuron to a physical neuron `0..256`, injective;
//! 2. synapses: the latch bits of every cell; design rules: every level within ±4 and of the
//!    synapse's sign, plastic synapses excitatory with an initial state, no cell written twice
//!    with different values (identical repeats listed in `NetworkInfo::duplicates` are skipped);
//! 3. routes: every input route onto virtual row 512..516 (excitatory) or 516..520
//!    (inhibitory) of its physical neuron, inside the address map; sensors, commands, taps;
//! 4. biases: the calibrated defaults, then the non-plastic level currents from quantisation
//!    (`Quantized::exc/inh` × [`WEIGHT_UNIT_CURRENT`] or the `weight_unit` param), then the
//!    program's `params` block ([`PARAMS`]): unknown names, wrong units, unphysical values and
//!    params that would overwrite the quantised level currents are errors at the param's span;
//!    last the potentiated current `PA_WHIDN_N` from the plastic weight, in the same unit
//!    weights (E2012 if `params` sets it too while a plastic line writes a weight);
//! 5. the image is validated as a whole.
//!
//! Errors are [`Diagnostic`]s with codes `E2001`..`E2012` (the back-end range; snn-lang uses
//! E0xxx, snn-compiler E1xxx; listed in docs/image-format.md).

use std::collections::BTreeMap;

use snn_compiler::Handle;
use snn_compiler::{
    ArrayKind, ChipParam, CommandKind as IrCommandKind, InputSource, Network, PlaceStrategy,
    Placement, PlasticState, Polarity, ProjectionId, Quantized,
};
use snn_compiler::{
    Compiled, MismatchProfile, NetworkInfo, PlaceConfig, neuron_name, plastic_units,
};
use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use crate::bias::{self, BIAS_COUNT, id};
use crate::circuit::{self, C_CA, C_MEM, C_SYN, PhysicalParams, Q_REF};
use crate::image::{
    BiasOrigin, BiasSetting, ChipImage, CommandKind, CommandSpec, LTP_CONNECT, LTP_HIGH, PopShape,
    PopulationMap, Route, RouteSource, SensorSpec, Strategy, Tap, stp_bits,
};
use crate::spec::{self, NEURONS, Rolls, StpLevel, TauSelect};

/// \[A\] Current of one unit weight (level 1 at the default level currents 1, 2, 3, 4) in A: the
/// circuit's nominal base branch `NPA_WEIGHT_EXC_P` = 50 nA. The `weight_unit` param sets it.
pub const WEIGHT_UNIT_CURRENT: f64 = 50e-9;

/// Provenance the compiler's outputs do not carry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EmitMeta {
    /// The `.snn` source text (its blake3 hash goes into the image).
    pub source: String,
    /// Chip id of the mismatch profile used for placement (empty if none).
    pub profile_chip_id: String,
}

/// What a `params` entry sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ParamKind {
    /// A leak time constant (s) on capacitance `c`: sets the bias to `C U_T / (κ τ)`. If
    /// `gain_bias` is given, that bias is scaled along so the DPI gain `I_th/I_τ` is kept.
    Tau {
        /// The leak bias.
        bias: u8,
        /// Capacitance, F.
        c: f64,
        /// The paired gain bias.
        gain_bias: Option<u8>,
    },
    /// The refractory period (s): `IF_RFR1_N = Q_REF / t`.
    Refractory,
    /// A current (A) written to a bias directly.
    Current(u8),
    /// The unit weight current (A) the quantised levels are scaled by.
    WeightUnit,
}

/// The physical params a ROLLS program may set, with their unit. Raw bias names (e.g.
/// `IF_DC_P`) are accepted as well, with unit `A`.
pub(crate) const PARAMS: [(&str, &str, ParamKind); 12] = [
    (
        "tau_mem",
        "s",
        ParamKind::Tau {
            bias: id::IF_TAU2_N,
            c: C_MEM,
            gain_bias: None,
        },
    ),
    (
        "tau_mem_alt",
        "s",
        ParamKind::Tau {
            bias: id::IF_TAU1_N,
            c: C_MEM,
            gain_bias: None,
        },
    ),
    ("refractory", "s", ParamKind::Refractory),
    (
        "tau_syn_exc",
        "s",
        ParamKind::Tau {
            bias: id::NPDPIE_TAU_P,
            c: C_SYN[0],
            gain_bias: Some(id::NPDPIE_THR_P),
        },
    ),
    (
        "tau_syn_inh",
        "s",
        ParamKind::Tau {
            bias: id::NPDPII_TAU_P,
            c: C_SYN[1],
            gain_bias: Some(id::NPDPII_THR_P),
        },
    ),
    (
        "tau_syn_plastic",
        "s",
        ParamKind::Tau {
            bias: id::PDPI_TAU_P,
            c: C_SYN[2],
            gain_bias: Some(id::PDPI_THR_P),
        },
    ),
    (
        "tau_virtual_exc",
        "s",
        ParamKind::Tau {
            bias: id::VDPIE_TAU_P,
            c: C_SYN[3],
            gain_bias: Some(id::VDPIE_THR_P),
        },
    ),
    (
        "tau_virtual_inh",
        "s",
        ParamKind::Tau {
            bias: id::VDPII_TAU_N,
            c: C_SYN[4],
            gain_bias: Some(id::VDPII_THR_N),
        },
    ),
    (
        "tau_ca",
        "s",
        ParamKind::Tau {
            bias: id::SL_CATAU_P,
            c: C_CA,
            gain_bias: Some(id::SL_CATHR_P),
        },
    ),
    ("virtual_exc_weight", "A", ParamKind::Current(id::VA_EXC_N)),
    ("virtual_inh_weight", "A", ParamKind::Current(id::VA_INH_P)),
    ("weight_unit", "A", ParamKind::WeightUnit),
];

/// The level-current biases `emit` derives from quantisation (params may not set them).
const LEVEL_BIASES: [u8; 6] = [
    id::NPA_WEIGHT_EXC_P,
    id::NPA_WEIGHT_EXC0_P,
    id::NPA_WEIGHT_EXC1_P,
    id::NPA_WEIGHT_INH_N,
    id::NPA_WEIGHT_INH0_N,
    id::NPA_WEIGHT_INH1_N,
];

fn diag(code: snn_lang::Code, msg: impl Into<String>, span: Span, label: &str) -> Diagnostic {
    Diagnostic::error(code, msg, span, label)
}

/// Parses, checks, compiles and emits `src` for ROLLS (the build of `snn compile` and of
/// `snn snapshot`), the image's metadata naming `source`; or the first failing stage's
/// diagnostics.
pub fn compile_image(
    src: &str,
    profile: &MismatchProfile,
    strategy: PlaceStrategy,
    seed: u64,
    source: String,
) -> Result<(Compiled, ChipImage), Vec<Diagnostic>> {
    let file = snn_lang::parse(src)?;
    let diags = snn_lang::check(&file);
    if diags.iter().any(|d| d.is_error()) {
        return Err(diags);
    }
    let cfg = PlaceConfig { seed, strategy };
    let c = snn_compiler::compile(&file, &Rolls::new(), profile, &cfg)?;
    let meta = EmitMeta {
        source,
        profile_chip_id: profile.chip.clone(),
    };
    let img = emit(&c.network, &c.info, &c.placement, &c.quantized, &meta)?;
    Ok((c, img))
}

/// Build the chip image of a compiled network; all design-rule violations of the first failing
/// step are returned.
pub fn emit(
    net: &Network,
    info: &NetworkInfo,
    placement: &Placement,
    quantized: &Quantized,
    meta: &EmitMeta,
) -> Result<ChipImage, Vec<Diagnostic>> {
    let mut img = ChipImage::new();
    let phys = map_neurons(net, placement, &mut img)?;
    synapses(net, info, quantized, &phys, &mut img)?;
    interface(net, info, &phys, &mut img)?;
    program_biases(net, quantized, &mut img)?;
    img.meta.compiler_version = env!("CARGO_PKG_VERSION").into();
    img.meta.source_hash = *blake3::hash(meta.source.as_bytes()).as_bytes();
    img.meta.profile_chip_id = meta.profile_chip_id.clone();
    img.meta.seed = placement.seed;
    img.meta.placement = match placement.strategy {
        PlaceStrategy::Mismatch => Strategy::Mismatch,
        PlaceStrategy::Naive => Strategy::Naive,
    };
    img.validate().map_err(|e| {
        vec![diag(
            codes::E2009,
            format!("the emitted image is invalid: {e}"),
            Span::default(),
            "emitted from this program",
        )]
    })?;
    Ok(img)
}

/// Step 1: the physical neuron of every logical neuron, populations and τ selects.
fn map_neurons(
    net: &Network,
    pl: &Placement,
    img: &mut ChipImage,
) -> Result<Vec<u8>, Vec<Diagnostic>> {
    let mut errs = Vec::new();
    let mut phys = vec![0u8; net.neurons.len()];
    let mut owner: Vec<Option<String>> = vec![None; NEURONS];
    for (n, neuron) in net.neurons.iter() {
        let span = net
            .populations
            .get(neuron.pop)
            .map_or(Span::default(), |p| p.span);
        let name = neuron_name(net, n);
        let p = pl.phys_of(n);
        let Some(p) = p.and_then(|p| u8::try_from(p).ok()) else {
            errs.push(diag(
                codes::E2001,
                format!("{name} is placed on physical neuron {p:?}, outside 0..256"),
                span,
                "population placed here",
            ));
            continue;
        };
        if let Some(other) = &owner[usize::from(p)] {
            errs.push(diag(
                codes::E2001,
                format!("{name} and {other} are both placed on physical neuron {p}"),
                span,
                "population placed here",
            ));
        }
        owner[usize::from(p)] = Some(name);
        phys[n.index()] = p;
        let setting = &mut img.neurons[usize::from(p)];
        setting.used = true;
        if let Some(pop) = net.populations.get(neuron.pop)
            && pop.settings.tau == TauSelect::Alternative
        {
            setting.tau = TauSelect::Alternative;
        }
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    for (_, pop) in net.populations.iter() {
        img.meta.populations.push(PopulationMap {
            name: pop.name.clone(),
            shape: match pop.shape {
                snn_compiler::Shape::D1(n) => PopShape::D1(n),
                snn_compiler::Shape::D2(r, c) => PopShape::D2(r, c),
            },
            phys: pop.neurons().map(|n| phys[n.index()]).collect(),
            auxiliary: !matches!(pop.role, snn_compiler::PopRole::Regular),
        });
    }
    Ok(phys)
}

/// Step 2: latch bits of both arrays, with the design rules.
fn synapses(
    net: &Network,
    info: &NetworkInfo,
    q: &Quantized,
    phys: &[u8],
    img: &mut ChipImage,
) -> Result<(), Vec<Diagnostic>> {
    let (_, mut errs) = plastic_weight(net, q);
    // Which synapse wrote each cell first, to name both in a conflict.
    let mut writer: Vec<Option<usize>> = vec![None; 2 * spec::ARRAY_CELLS];
    for (s, syn) in net.synapses.iter() {
        if info.duplicates.binary_search(&s).is_ok() {
            continue;
        }
        let proj = net.projections.get(syn.projection);
        let span = proj.map_or(Span::default(), |p| p.span);
        let what = format!(
            "{} -> {}",
            neuron_name(net, syn.pre),
            neuron_name(net, syn.post)
        );
        let (Some(&pre), Some(&post)) = (phys.get(syn.pre.index()), phys.get(syn.post.index()))
        else {
            errs.push(diag(
                codes::E2001,
                format!("synapse {what} names a neuron without placement"),
                span,
                "synapse made here",
            ));
            continue;
        };
        let bits = match syn.array {
            ArrayKind::Static => {
                let level = q.levels.get(s.index()).copied().unwrap_or(0);
                let inh = syn.weight.polarity() == Polarity::Inh;
                let cell = StpLevel::from_level(level).filter(|_| level != 0 && (level < 0) == inh);
                let Some(cell) = cell else {
                    errs.push(diag(
                        codes::E2002,
                        format!(
                            "synapse {what} has level {level}: it must be {} 1..=4",
                            if inh { "-" } else { "+" }
                        ),
                        span,
                        "synapse made here",
                    ));
                    continue;
                };
                stp_bits(cell, false)
            }
            ArrayKind::Plastic => {
                match (syn.weight.polarity(), syn.plastic_init) {
                    (Polarity::Exc, Some(init)) => {
                        LTP_CONNECT
                            | if init == PlasticState::High {
                                LTP_HIGH
                            } else {
                                0
                            }
                    }
                    _ => {
                        errs.push(diag(
                        codes::E2002,
                        format!("plastic synapse {what} must be excitatory and have an initial state"),
                        span,
                        "synapse made here",
                    ));
                        continue;
                    }
                }
            }
        };
        let plastic = syn.array == ArrayKind::Plastic;
        let matrix = if plastic { &mut img.ltp } else { &mut img.stp };
        let old = matrix.get(post, pre);
        let slot = usize::from(plastic) * spec::ARRAY_CELLS
            + usize::from(post) * NEURONS
            + usize::from(pre);
        if old != 0 && old != bits {
            let first = writer[slot].and_then(|i| net.synapses.as_slice().get(i));
            let first_span = first
                .and_then(|f| net.projections.get(f.projection))
                .map_or(Span::default(), |p| p.span);
            errs.push(
                diag(
                    codes::E2003,
                    format!("cell {what} (physical {pre} -> {post}) is written twice with different values"),
                    span,
                    "second write",
                )
                .with_secondary(first_span, "first write"),
            );
            continue;
        }
        matrix.set(post, pre, bits);
        if writer[slot].is_none() {
            writer[slot] = Some(s.index());
        }
    }
    if errs.is_empty() { Ok(()) } else { Err(errs) }
}

/// The one potentiated weight of the program's plastic synapses, in unit weights
/// ([`snn_compiler::plastic_units`]), with the projection that first gives it; `None`
/// without plastic synapses. ROLLS has one potentiated current for every plastic synapse (the
/// chip-wide `PA_WHIDN_N`), so plastic projections asking for different weights cannot all be
/// honoured: that is an error (E2010) rather than a silent loss.
fn plastic_weight(net: &Network, q: &Quantized) -> (Option<(f64, ProjectionId)>, Vec<Diagnostic>) {
    let mut first: Option<(f64, ProjectionId)> = None;
    let mut errs = Vec::new();
    let span_of = |p: ProjectionId| net.projections.get(p).map_or(Span::default(), |j| j.span);
    for (_, syn) in net.synapses.iter() {
        if syn.array != ArrayKind::Plastic {
            continue;
        }
        let Some(units) = plastic_units(syn.weight, &q.exc) else {
            errs.push(diag(
                codes::E2002,
                format!("plastic weight {} has no excitatory level", syn.weight),
                span_of(syn.projection),
                "plastic projection",
            ));
            break;
        };
        match first {
            None => first = Some((units, syn.projection)),
            Some((w, p)) if (w - units).abs() > 1e-9 * w.abs().max(units.abs()) => {
                errs.push(
                    diag(
                        codes::E2010,
                        "plastic projections with different weights",
                        span_of(syn.projection),
                        "this plastic weight differs",
                    )
                    .with_secondary(span_of(p), "from this one")
                    .with_note(
                        "ROLLS has one potentiated current for all plastic synapses (bias \
                         PA_WHIDN_N, set by the plastic weight); give every plastic projection \
                         the same weight",
                    ),
                );
                // One report is enough: the note says how to fix every projection.
                break;
            }
            Some(_) => {}
        }
    }
    (first, errs)
}

/// Charge one spike delivers through a static excitatory synapse over the charge through a
/// plastic one, per ampere of weight current, at the image's biases (as the chip gets them:
/// the codes). A DPI integrates `gain × I_w` over the pulse, so its time constant spreads
/// that charge without changing it; at the default biases both DPIs have gain 1 and a 10 µs
/// pulse and the ratio is 1. `None` if the plastic DPI delivers no charge.
fn static_to_plastic_charge(img: &ChipImage) -> Option<f64> {
    let mut b = [0.0; BIAS_COUNT];
    for (o, s) in b.iter_mut().zip(&img.biases) {
        *o = s.code_current();
    }
    let p = PhysicalParams::from_biases(&b).ok()?;
    let r = p.dpi[0].charge_per_ampere() / p.dpi[2].charge_per_ampere();
    (r.is_finite() && r > 0.0).then_some(r)
}

/// The potentiated current `PA_WHIDN_N` of a plastic weight of `units` unit weights (current
/// `unit`): what a static synapse of that weight gets, times [`static_to_plastic_charge`], so
/// that a potentiated plastic synapse drives its target like the static one.
fn plastic_bias(
    net: &Network,
    (units, proj): (f64, ProjectionId),
    unit: f64,
    img: &mut ChipImage,
    errs: &mut Vec<Diagnostic>,
) {
    let span = net.plastic_weights.get(&proj).copied().unwrap_or_else(|| {
        net.projections
            .get(proj)
            .map_or(Span::default(), |j| j.span)
    });
    let Some(ratio) = static_to_plastic_charge(img) else {
        errs.push(
            diag(
                codes::E2007,
                "the plastic synapses' DPI delivers no charge at these biases",
                span,
                "plastic weight",
            )
            .with_note("PDPI_THR_P and PA_PWLK_P must be above zero for a plastic synapse to act"),
        );
        return;
    };
    let current = units * unit * ratio;
    let max = bias::code_current(0, u8::MAX).unwrap_or(0.0);
    if current > max {
        errs.push(
            diag(
                codes::E2007,
                format!(
                    "plastic weight {units} needs PA_WHIDN_N = {current:.3e} A, beyond the largest \
                     bias current {max:.3e} A"
                ),
                span,
                "plastic weight",
            )
            .with_note("write a smaller plastic weight, or a smaller `weight_unit`"),
        );
        return;
    }
    set_bias(
        img,
        id::PA_WHIDN_N,
        current,
        BiasOrigin::Weights,
        span,
        errs,
    );
}

/// Step 3: sensors, commands, routes and taps.
fn interface(
    net: &Network,
    info: &NetworkInfo,
    phys: &[u8],
    img: &mut ChipImage,
) -> Result<(), Vec<Diagnostic>> {
    let mut errs = Vec::new();
    for (_, s) in net.sensors.iter() {
        img.sensors.push(SensorSpec {
            name: s.name.clone(),
            channel: s.channel.clone(),
            lo: s.lo,
            hi: s.hi,
            bins: s.bins,
        });
    }
    for (_, c) in net.commands.iter() {
        img.commands.push(CommandSpec {
            name: c.name.clone(),
            kind: match c.kind {
                IrCommandKind::Select { size } => CommandKind::Select(size),
                IrCommandKind::Switch => CommandKind::Switch,
            },
        });
    }
    // The host stimulates every route of one command at one rate (a command is one stream per
    // value); different rates would be refused when the image is run, so refuse them here,
    // where the route can be pointed at. Per command: its first rate and span, and whether the
    // error was reported (once per command).
    let mut command_rate: BTreeMap<String, (f64, Span, bool)> = BTreeMap::new();
    for (i, r) in net.inputs.iter() {
        let base = match r.polarity {
            Polarity::Exc => spec::VIRTUAL_EXC_ROWS,
            Polarity::Inh => spec::VIRTUAL_INH_ROWS,
        };
        let k = info.input_rows.get(i.index()).copied();
        let row = k
            .map(|k| base.start + u16::from(k))
            .filter(|row| base.contains(row));
        let neuron = phys.get(r.target.index()).copied();
        let (Some(row), Some(neuron)) = (row, neuron) else {
            errs.push(diag(
                codes::E2004,
                format!(
                    "input route onto {} needs virtual row {:?} of the {} group {}..{}: outside the address map",
                    neuron_name(net, r.target),
                    k,
                    r.polarity,
                    base.start,
                    base.end
                ),
                r.span,
                "route made here",
            ));
            continue;
        };
        let source = match r.source {
            InputSource::Tonic => RouteSource::Tonic,
            InputSource::SensorBin { sensor, bin } => RouteSource::Sensor {
                sensor: net
                    .sensors
                    .get(sensor)
                    .map_or_else(|| sensor.to_string(), |s| s.name.clone()),
                bin,
            },
            InputSource::Command { command, value } => RouteSource::Command {
                command: net
                    .commands
                    .get(command)
                    .map_or_else(|| command.to_string(), |c| c.name.clone()),
                value,
            },
        };
        if let RouteSource::Command { command, .. } = &source {
            let (rate, first, reported) = command_rate
                .entry(command.clone())
                .or_insert((r.rate_hz, r.span, false));
            if !*reported && (*rate - r.rate_hz).abs() > 1e-9 {
                *reported = true;
                errs.push(
                    diag(
                        codes::E2011,
                        format!(
                            "command `{command}` stimulates at {rate} Hz and at {} Hz; a command has one rate for all its routes",
                            r.rate_hz
                        ),
                        r.span,
                        "this rate differs",
                    )
                    .with_secondary(*first, "first rate given here"),
                );
            }
        }
        img.routes.push(Route {
            source,
            neuron,
            row,
            rate_hz: r.rate_hz,
        });
    }
    for (_, o) in net.outputs.iter() {
        img.taps.push(Tap {
            motor: o.name.clone(),
            neurons: o
                .neurons
                .iter()
                .filter_map(|n| phys.get(n.index()).copied())
                .collect(),
            window_s: o.window_s,
            gain: o.gain,
            offset: o.offset,
            clamp: o.clamp,
        });
    }
    if errs.is_empty() { Ok(()) } else { Err(errs) }
}

/// Step 4: level currents from quantisation, then the params block (also the biases the rate
/// model reads, [`crate::rates::RollsRates::for_program`]).
pub(crate) fn program_biases(
    net: &Network,
    q: &Quantized,
    img: &mut ChipImage,
) -> Result<(), Vec<Diagnostic>> {
    let mut errs = Vec::new();
    let mut unit = WEIGHT_UNIT_CURRENT;
    let mut requested: Vec<(u8, f64, &ChipParam)> = Vec::new();
    for (_, p) in net.params.iter() {
        match param_biases(p, img) {
            Ok(ParamEffect::Unit(u)) => unit = u,
            Ok(ParamEffect::Biases(list)) => {
                requested.extend(list.into_iter().map(|(b, v)| (b, v, p)))
            }
            Err(d) => errs.push(*d),
        }
    }
    let (exc, inh) = (&q.exc, &q.inh);
    if exc.branches.len() != 2 || inh.branches.len() != 2 {
        errs.push(diag(
            codes::E2009,
            "quantisation must give a base and two branch currents per sign (ROLLS W0, W1)",
            Span::default(),
            "compiled from this program",
        ));
    }
    let levels = [
        (id::NPA_WEIGHT_EXC_P, exc.base),
        (
            id::NPA_WEIGHT_EXC0_P,
            exc.branches.first().copied().unwrap_or(0.0),
        ),
        (
            id::NPA_WEIGHT_EXC1_P,
            exc.branches.get(1).copied().unwrap_or(0.0),
        ),
        (id::NPA_WEIGHT_INH_N, inh.base),
        (
            id::NPA_WEIGHT_INH0_N,
            inh.branches.first().copied().unwrap_or(0.0),
        ),
        (
            id::NPA_WEIGHT_INH1_N,
            inh.branches.get(1).copied().unwrap_or(0.0),
        ),
    ];
    for (b, units) in levels {
        set_bias(
            img,
            b,
            units * unit,
            BiasOrigin::Weights,
            Span::default(),
            &mut errs,
        );
    }
    let (plastic, _) = plastic_weight(net, q);
    let written = net.plastic_weights.values().next().copied();
    let mut whidn_param = false;
    for (b, v, p) in requested {
        if b == id::PA_WHIDN_N && plastic.is_some() {
            whidn_param = true;
            if let Some(weight) = written {
                errs.push(
                    diag(
                        codes::E2012,
                        format!(
                            "param `{}` sets PA_WHIDN_N, which the weight on the plastic line sets",
                            p.name
                        ),
                        p.span,
                        "param set here",
                    )
                    .with_secondary(weight, "the plastic weight sets PA_WHIDN_N")
                    .with_note(
                        "a plastic weight is in unit weights like a static one and sets the \
                         potentiated current; remove the param, or the weight to set the current \
                         directly",
                    ),
                );
                continue;
            }
        }
        if LEVEL_BIASES.contains(&b) {
            errs.push(diag(
                codes::E2008,
                format!("param `{}` sets {}, which weight quantisation sets; scale weights with `weight_unit` instead", p.name, spec::bias_name(b)),
                p.span,
                "param set here",
            ));
            continue;
        }
        set_bias(img, b, v, BiasOrigin::Param, p.span, &mut errs);
    }
    // After the params: the conversion reads the DPI biases they may set.
    if let Some(plastic) = plastic.filter(|_| !whidn_param) {
        plastic_bias(net, plastic, unit, img, &mut errs);
    }
    if errs.is_empty() { Ok(()) } else { Err(errs) }
}

enum ParamEffect {
    Unit(f64),
    Biases(Vec<(u8, f64)>),
}

/// The bias currents one param sets (reading the current default of a paired gain bias).
fn param_biases(p: &ChipParam, img: &ChipImage) -> Result<ParamEffect, Box<Diagnostic>> {
    let (kind, unit) = match PARAMS.iter().find(|(n, _, _)| *n == p.name) {
        Some((_, unit, kind)) => (*kind, *unit),
        None => match crate::bias::by_name(&p.name) {
            Some(b) => (ParamKind::Current(b.id), "A"),
            None => {
                let known: Vec<&str> = PARAMS.iter().map(|(n, _, _)| *n).collect();
                return Err(Box::new(
                    diag(
                        codes::E2005,
                        format!("unknown ROLLS param `{}`", p.name),
                        p.span,
                        "unknown name",
                    )
                    .with_note(format!(
                        "known params: {}, or a bias name such as IF_DC_P (in A)",
                        known.join(", ")
                    )),
                ));
            }
        },
    };
    if p.unit != unit {
        let shown = if p.unit.is_empty() {
            "no unit"
        } else {
            p.unit.as_str()
        };
        return Err(Box::new(diag(
            codes::E2006,
            format!("param `{}` takes a value in {unit}, found {shown}", p.name),
            p.span,
            "wrong unit",
        )));
    }
    let positive = matches!(
        kind,
        ParamKind::Tau { .. } | ParamKind::Refractory | ParamKind::WeightUnit
    );
    if !p.value.is_finite() || p.value < 0.0 || (positive && p.value == 0.0) {
        return Err(Box::new(diag(
            codes::E2007,
            format!(
                "param `{}` = {} {unit} is not a physical value",
                p.name, p.value
            ),
            p.span,
            "value set here",
        )));
    }
    let current = |b: u8| img.biases.get(usize::from(b)).map_or(0.0, |s| s.current);
    Ok(match kind {
        ParamKind::WeightUnit => ParamEffect::Unit(p.value),
        ParamKind::Current(b) => ParamEffect::Biases(vec![(b, p.value)]),
        ParamKind::Refractory => ParamEffect::Biases(vec![(id::IF_RFR1_N, Q_REF / p.value)]),
        ParamKind::Tau { bias, c, gain_bias } => {
            let i_tau = circuit::itau_for(c, p.value);
            let mut list = vec![(bias, i_tau)];
            if let Some(g) = gain_bias {
                let old = current(bias);
                let gain = if old > 0.0 { current(g) / old } else { 1.0 };
                list.push((g, gain * i_tau));
            }
            ParamEffect::Biases(list)
        }
    })
}

fn set_bias(
    img: &mut ChipImage,
    b: u8,
    current: f64,
    origin: BiasOrigin,
    span: Span,
    errs: &mut Vec<Diagnostic>,
) {
    match BiasSetting::for_current(b, current, origin) {
        Some(s) if usize::from(b) < BIAS_COUNT => img.biases[usize::from(b)] = s,
        _ => errs.push(diag(
            codes::E2007,
            format!("bias {} = {current} A has no code", spec::bias_name(b)),
            span,
            "value set here",
        )),
    }
}
