//! The interface computed in software around the chip, and chip-global parameters.
//!
//! Steps:
//! - `sensor S: ch bins(n, lo..hi) -> P at r [row k]`: a [`Sensor`]; bin b adds an excitatory
//!   input route `S.bin b` at rate r onto P[b] (P selected, `n` neurons), on virtual row k if
//!   given (validation checks it against the target);
//! - `command C[n]: excite|inhibit P at r, ...`: a select command; value g adds a route
//!   `C = g` onto P[g] of every target P, on the excitatory or inhibitory virtual synapses;
//!   `command C: ...` (switch): a route `C` onto every neuron of every target;
//! - `motor M = count(P, w) * g clamp a..b`: a [`MotorOutput`] counting the selected neurons;
//! - `params { name = value; }`: a [`ChipParam`] per entry, value in SI units, passed through.

use snn_lang::Diagnostic;
use snn_lang::ast::{self, ActionKind, Dim, Motor, ParamsBlock};
use snn_lang::codes;

use super::Cx;
use crate::ir::{ChipParam, Command, CommandKind, InputSource, MotorOutput, Polarity, Sensor};

pub(crate) fn params(cx: &mut Cx<'_>, p: &ParamsBlock) {
    for e in &p.params {
        let unit = match e.value.dim() {
            Some(Dim::Rate) => "Hz",
            Some(Dim::Time) => "s",
            Some(Dim::Current) => "A",
            Some(Dim::Voltage) => "V",
            None => "",
        };
        cx.net.params.push(ChipParam {
            name: e.name.name.clone(),
            value: e.value.si(),
            unit: unit.into(),
            span: e.span,
        });
    }
}

pub(crate) fn sensor(cx: &mut Cx<'_>, s: &ast::Sensor) {
    let bins = match cx.res.eval(&s.bins.count, &[]) {
        Ok(b) if b > 0 && b <= i64::from(u32::MAX) => b as u32,
        Ok(b) => {
            cx.errs.push(Diagnostic::error(
                codes::E1105,
                format!("a sensor needs at least one bin, found {b}"),
                s.bins.span,
                "bins",
            ));
            return;
        }
        Err(d) => return cx.eval_err(d),
    };
    let id = cx.net.sensors.push(Sensor {
        name: s.name.name.clone(),
        channel: s.channel.name.clone(),
        lo: s.bins.lo.value,
        hi: s.bins.hi.value,
        bins,
        span: s.span,
    });
    let Some(target) = &s.target else { return };
    let ns = cx.neurons(target);
    if ns.is_empty() {
        return;
    }
    if ns.len() != bins as usize {
        cx.errs.push(Diagnostic::error(
            codes::E1103,
            format!(
                "sensor `{}` has {bins} bins but `{}` selects {} neurons",
                s.name.name,
                target.name.name,
                ns.len()
            ),
            target.span,
            "one neuron per bin",
        ));
        return;
    }
    let Ok(row) = cx.virtual_row(s.row.as_ref()) else {
        return;
    };
    for (b, n) in ns.into_iter().enumerate() {
        let src = InputSource::SensorBin {
            sensor: id,
            bin: b as u32,
        };
        let i = cx.net.add_input(src, n, Polarity::Exc, s.rate.si(), s.span);
        cx.net.inputs[i].row = row;
    }
}

pub(crate) fn command(cx: &mut Cx<'_>, c: &ast::Command) {
    let size = match &c.size {
        None => None,
        Some(e) => match cx.res.eval(e, &[]) {
            Ok(v) if v > 0 && v <= i64::from(u32::MAX) => Some(v as u32),
            Ok(v) => {
                cx.errs.push(Diagnostic::error(
                    codes::E1105,
                    format!("a command needs at least one value, found {v}"),
                    e.span,
                    "size",
                ));
                return;
            }
            Err(d) => return cx.eval_err(d),
        },
    };
    let kind = size.map_or(CommandKind::Switch, |size| CommandKind::Select { size });
    let id = cx.net.commands.push(Command {
        name: c.name.name.clone(),
        kind,
        span: c.span,
    });
    for a in &c.actions {
        let pol = match a.kind {
            ActionKind::Excite => Polarity::Exc,
            ActionKind::Inhibit => Polarity::Inh,
        };
        let Ok(row) = cx.virtual_row(a.row.as_ref()) else {
            continue;
        };
        for t in &a.targets {
            let ns = cx.neurons(t);
            match size {
                None => {
                    for n in ns {
                        let src = InputSource::Command {
                            command: id,
                            value: None,
                        };
                        let i = cx.net.add_input(src, n, pol, a.rate.si(), a.span);
                        cx.net.inputs[i].row = row;
                    }
                }
                Some(k) if ns.len() == k as usize => {
                    for (g, n) in ns.into_iter().enumerate() {
                        let src = InputSource::Command {
                            command: id,
                            value: Some(g as u32),
                        };
                        let i = cx.net.add_input(src, n, pol, a.rate.si(), a.span);
                        cx.net.inputs[i].row = row;
                    }
                }
                Some(k) if !ns.is_empty() => cx.errs.push(Diagnostic::error(
                    codes::E1103,
                    format!(
                        "command `{}` has {k} values but `{}` selects {} neurons",
                        c.name.name,
                        t.name.name,
                        ns.len()
                    ),
                    t.span,
                    "one neuron per value",
                )),
                Some(_) => {}
            }
        }
    }
}

pub(crate) fn motor(cx: &mut Cx<'_>, m: &Motor) {
    let neurons = cx.neurons(&m.source);
    cx.net.outputs.push(MotorOutput {
        name: m.name.name.clone(),
        neurons,
        window_s: m.window.si(),
        gain: m.gain.map_or(1.0, |g| g.value),
        offset: m.offset.map_or(0.0, |c| c.value),
        clamp: m.clamp.map(|(a, b)| (a.value, b.value)),
        span: m.span,
    });
}
