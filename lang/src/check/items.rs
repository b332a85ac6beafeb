//! Pass 2 of the checker, one method per kind of item: settings, relation arrays, WTA
//! groups, projection patterns, plastic projections and the interface (sensors, commands,
//! motors). Each method reports into the checker and never stops at the first error.

use std::collections::BTreeMap;

use super::{
    Checker, MOTOR_LIMIT, SENSOR_RANGE_LIMIT, Sign, WINDOW_RANGE_S, declare_name, unknown_unit,
};
use crate::ast::*;
use crate::codes;
use crate::eval::{MAX_ELABORATION, PopInfo, PopKind, check_within};
use crate::{Diagnostic, Span};

impl Checker {
    pub(super) fn params(&mut self, p: &ParamsBlock) {
        for x in &p.params {
            if let Some(first) = self.param_names.get(&x.name.name) {
                let d = Diagnostic::error(
                    codes::E0204,
                    format!("parameter `{}` set twice", x.name.name),
                    x.name.span,
                    "set again here",
                )
                .with_secondary(*first, "first set here");
                self.push(d);
            } else {
                self.param_names.insert(x.name.name.clone(), x.name.span);
            }
            if let Some(u) = &x.value.unit
                && u.unit.si().is_none()
            {
                self.push(unknown_unit(u));
            }
        }
    }

    pub(super) fn settings(&mut self, pop: &str, settings: &[Setting]) {
        let size = self.res.pop(pop).map(|(_, p)| p.size);
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        for s in settings {
            let key = match s {
                Setting::Tonic { on: None, .. } => Some("tonic"),
                Setting::Tonic { .. } => None,
                Setting::Leak { .. } => Some("leak"),
                Setting::Pins { .. } => Some("at"),
            };
            if let Some(k) = key {
                if let Some(first) = seen.get(k) {
                    let d = Diagnostic::error(
                        codes::E0802,
                        format!("`{k}` given twice"),
                        s.span(),
                        "given again here",
                    )
                    .with_secondary(*first, "first given here");
                    self.push(d);
                } else {
                    seen.insert(k, s.span());
                }
            }
            match s {
                Setting::Tonic { rate, on, row, .. } => {
                    self.rate(rate);
                    if let Some(e) = row {
                        self.virtual_row(e);
                    }
                    if let (Some(ix), Some(n)) = (on, size) {
                        self.index_in(ix, n, pop);
                    }
                }
                Setting::Leak { which, .. } => {
                    if which.name != "tau1" && which.name != "tau2" {
                        self.push(
                            Diagnostic::error(
                                codes::E0800,
                                format!("unknown leak setting `{}`", which.name),
                                which.span,
                                "expected `tau1` or `tau2`",
                            )
                            .with_note("each neuron selects one of the chip's two leak biases"),
                        );
                    }
                }
                Setting::Pins { range, .. } => self.pins(range, size),
            }
        }
    }

    /// Checks an index or range against `0..n` of population `pop`.
    pub(super) fn index_in(
        &mut self,
        ix: &Index,
        n: usize,
        pop: &str,
    ) -> Option<std::ops::Range<usize>> {
        let ok = match ix {
            Index::One(e) => self.consts_ok(e),
            Index::Range(r) => {
                r.lo.as_ref().is_none_or(|e| self.consts_ok(e))
                    & r.hi.as_ref().is_none_or(|e| self.consts_ok(e))
            }
        };
        if !ok {
            return None;
        }
        let r = match self.res.eval_index(ix, n, &[]) {
            Ok(r) => r,
            Err(d) => {
                self.push(d);
                return None;
            }
        };
        match check_within(r, n, ix.span(), pop) {
            Ok(r) => Some(r),
            Err(d) => {
                self.push(d);
                None
            }
        }
    }

    pub(super) fn pins(&mut self, range: &Range, size: Option<usize>) {
        if range.lo.is_none() || range.hi.is_none() {
            self.push(Diagnostic::error(
                codes::E0312,
                "open range not allowed here",
                range.span,
                "pins need both ends, e.g. `at 10..15`",
            ));
            return;
        }
        let lo = range.lo.as_ref().and_then(|e| self.eval(e, &[]));
        let hi = range.hi.as_ref().and_then(|e| self.eval(e, &[]));
        let (Some(lo), Some(hi)) = (lo, hi) else {
            return;
        };
        let hi = if range.inclusive {
            hi.saturating_add(1)
        } else {
            hi
        };
        if lo < 0 || hi <= lo {
            self.push(Diagnostic::error(
                codes::E0311,
                "empty range",
                range.span,
                format!("physical neurons {lo}..{hi}"),
            ));
            return;
        }
        if let Some(n) = size
            && (hi - lo) as usize != n
        {
            self.push(Diagnostic::error(
                codes::E0801,
                "pin count does not match the population size",
                range.span,
                format!("{} physical neurons for {n} neurons", hi - lo),
            ));
        }
    }

    pub(super) fn relation(&mut self, r: &RelationDecl) {
        let name = r.name.name.as_str();
        let shape = match self.res.pop(name) {
            Some((
                _,
                PopInfo {
                    kind: PopKind::RelationArray { rows, cols },
                    ..
                },
            )) => Some((*rows, *cols)),
            _ => None,
        };
        self.settings(name, &r.settings);
        if !r.inputs.iter().any(|i| i.role == InputRole::Rows) {
            self.push(
                Diagnostic::error(
                    codes::E0323,
                    format!("relation `{name}` has no row input"),
                    r.name.span,
                    "no `rows` line",
                )
                .with_note("add `rows POP +w;`: the population whose neuron k excites row k"),
            );
        }
        if !r.inputs.iter().any(|i| i.role != InputRole::Rows) {
            self.push(
                Diagnostic::error(
                    codes::E0324,
                    format!("relation `{name}` has no column input"),
                    r.name.span,
                    "no `cols` or `release` line",
                )
                .with_note(
                    "add `cols POP +w;` (coincidence) or `release POP -w;` (double inhibition)",
                ),
            );
        }
        for input in &r.inputs {
            self.rel_input(input, shape, name);
        }
        for ro in &r.readouts {
            self.readout(ro, shape, name);
        }
    }

    pub(super) fn rel_input(&mut self, input: &RelInput, shape: Option<(usize, usize)>, rel: &str) {
        let role = input.role.as_str();
        let want = if input.role == InputRole::Release {
            Sign::Inh
        } else {
            Sign::Exc
        };
        self.weight(&input.weight, want, role);
        let src = self.pop_ref(&input.source);
        let (Some(n_src), Some((rows, cols))) = (src, shape) else {
            return;
        };
        let (len, what) = if input.role == InputRole::Rows {
            (rows, "rows")
        } else {
            (cols, "columns")
        };
        match &input.map {
            None if n_src != len => {
                let d = Diagnostic::error(
                    codes::E0321,
                    format!("size mismatch in the `{role}` input of relation `{rel}`"),
                    input.source.span,
                    format!("{n_src} neurons"),
                )
                .with_note(format!(
                    "relation `{rel}` has {len} {what}; use `map(k -> ...)` to wire a different size"
                ));
                self.push(d);
            }
            None => {}
            Some(m) => self.map(m, n_src, len, &format!("{what} of `{rel}`")),
        }
    }

    /// Checks `map(v -> target when ...)` for every source index `0..n_src` against `0..n_dst`.
    pub(super) fn map(&mut self, m: &Map, n_src: usize, n_dst: usize, dst: &str) {
        let mut ok = m
            .when
            .iter()
            .all(|c| self.consts_ok(&c.lhs) & self.consts_ok(&c.rhs));
        ok &= match &m.target {
            Index::One(e) => self.consts_ok(e),
            Index::Range(r) => {
                r.lo.as_ref().is_none_or(|e| self.consts_ok(e))
                    & r.hi.as_ref().is_none_or(|e| self.consts_ok(e))
            }
        };
        ok &= n_src.saturating_mul(n_dst) <= MAX_ELABORATION;
        if ok && let Err(d) = self.res.map_pairs(m, n_src, n_dst, dst) {
            self.push(d);
        }
    }

    pub(super) fn readout(&mut self, ro: &Readout, shape: Option<(usize, usize)>, rel: &str) {
        match ro {
            Readout::Preset {
                preset,
                plus,
                minus,
                weight,
                ..
            } => {
                self.weight(weight, Sign::Exc, "readout");
                let Some((rows, cols)) = shape else { return };
                let (want_plus, want_minus, formula) = match preset {
                    Preset::Difference => (
                        cols,
                        rows.saturating_sub(1),
                        "plus[j - i] for j >= i, minus[i - j - 1] for i > j",
                    ),
                    Preset::Sum => (
                        cols,
                        cols,
                        "plus[min(i + j, cols - 1)], minus[max(j - i, 0)]",
                    ),
                };
                for (o, want) in [(plus, want_plus), (minus, want_minus)] {
                    let Some((_, info)) = self.res.pop(&o.name.name) else {
                        continue;
                    };
                    if info.size != want {
                        let d = Diagnostic::error(
                            codes::E0322,
                            format!(
                                "size mismatch in the `{}` read-out of relation `{rel}`",
                                preset.as_str()
                            ),
                            o.size.span,
                            format!("{} neurons, expected {want}", info.size),
                        )
                        .with_note(format!(
                            "a {rows}x{cols} `{}` array reads out {formula}",
                            preset.as_str()
                        ));
                        self.push(d);
                    }
                }
            }
            Readout::General {
                index,
                weight,
                when,
                ..
            } => {
                self.weight(weight, Sign::Exc, "out");
                let Some((rows, cols)) = shape else { return };
                let ok = self.consts_ok(index)
                    & when
                        .iter()
                        .all(|c| self.consts_ok(&c.lhs) & self.consts_ok(&c.rhs))
                    & (rows.saturating_mul(cols) <= MAX_ELABORATION);
                if ok && let Err(d) = self.res.readout_synapses(ro, rows, cols) {
                    self.push(d);
                }
            }
        }
    }

    pub(super) fn wta(&mut self, w: &WtaDecl) {
        let name = w.name.name.as_str();
        let size = self.res.pop(name).map(|(_, p)| p.size);
        let settings: Vec<Setting> = w
            .items
            .iter()
            .filter_map(|i| {
                if let WtaItem::Setting(s) = i {
                    Some(s.clone())
                } else {
                    None
                }
            })
            .collect();
        self.settings(name, &settings);
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        for it in &w.items {
            let key = match it {
                WtaItem::Pool { .. } => "pool",
                WtaItem::Excite { weight, .. } => {
                    self.weight(weight, Sign::Exc, "excite");
                    "excite"
                }
                WtaItem::Inhibit { weight, .. } => {
                    self.weight(weight, Sign::Inh, "inhibit");
                    "inhibit"
                }
                WtaItem::Lateral { weight, .. } => {
                    self.weight(weight, Sign::Inh, "lateral");
                    "lateral"
                }
                WtaItem::SelfExcite { weight, .. } => {
                    self.weight(weight, Sign::Exc, "self");
                    "self"
                }
                WtaItem::From {
                    sources, weight, ..
                } => {
                    self.weight(weight, Sign::Any, "from");
                    for s in sources {
                        if let (Some(n), Some(m)) = (self.pop_ref(s), size)
                            && n != m
                        {
                            self.push(one_to_one_mismatch(s, n, &w.name, m));
                        }
                    }
                    continue;
                }
                WtaItem::Setting(_) => continue,
            };
            if let Some(first) = seen.get(key) {
                let d = Diagnostic::error(
                    codes::E0802,
                    format!("`{key}` given twice"),
                    it.span(),
                    "given again here",
                )
                .with_secondary(*first, "first given here");
                self.push(d);
            } else {
                seen.insert(key, it.span());
            }
        }
    }

    pub(super) fn pattern(
        &mut self,
        p: &Pattern,
        src: Option<usize>,
        dst: Option<usize>,
        s: &PopRef,
        d: &PopRef,
    ) {
        let (Some(n), Some(m)) = (src, dst) else {
            return;
        };
        match p {
            Pattern::All(_) => {}
            Pattern::OneToOne(_) => {
                if n != m {
                    self.push(
                        one_to_one_mismatch(s, n, &d.name, m)
                            .with_secondary(d.span, format!("{m} neurons")),
                    );
                }
            }
            Pattern::Map(map) => self.map(map, n, m, &d.name.name),
            Pattern::Pairs { pairs, .. } => {
                for pair in pairs {
                    if let Some(from) = self.eval(&pair.from, &[])
                        && let Err(e) = check_within(
                            from..from.saturating_add(1),
                            n,
                            pair.from.span,
                            &s.name.name,
                        )
                    {
                        self.push(e);
                    }
                    self.index_in(&pair.to, m, &d.name.name);
                }
            }
        }
    }

    pub(super) fn plastic(&mut self, p: &Plastic) {
        let src = self.pop_ref(&p.source);
        let dst = self.pop_ref(&p.target);
        self.pattern(&p.pattern, src, dst, &p.source, &p.target);
        if let Some(w) = &p.weight {
            if w.signed && w.is_inhibitory() {
                self.push(
                    Diagnostic::error(
                        codes::E0601,
                        "plastic synapses are excitatory only",
                        w.span,
                        "this is inhibitory",
                    )
                    .with_note("the chip's bistable learning synapses are excitatory"),
                );
            } else {
                self.weight(w, Sign::Exc, "plastic");
            }
        }
        match &p.gate {
            None => self.push(
                Diagnostic::error(
                    codes::E0600,
                    "plastic projection without a learning gate",
                    p.span,
                    "no `gate`",
                )
                .with_note(
                    "add `gate silent(POPS)` (learn only while POPS are silent), \
                         `gate active(POPS)` (learn only while POPS fire) or `gate always`",
                ),
            ),
            Some(Gate::Always(_)) => {}
            Some(Gate::Silent { pops, weight, .. }) => {
                for x in pops {
                    self.pop_ref(x);
                }
                if let Some(w) = weight {
                    self.weight(w, Sign::Inh, "gate silent");
                }
            }
            Some(Gate::Active { pops, weight, .. }) => {
                for x in pops {
                    self.pop_ref(x);
                }
                if let Some(w) = weight {
                    // The weight is the inhibition of both links through the inverter neuron
                    // (gate -> inverter, inverter -> source): an excitatory one would invert the gate.
                    self.weight(w, Sign::Inh, "gate active");
                }
            }
        }
    }

    pub(super) fn iface_name(&mut self, name: &Ident) {
        if let Some(d) = declare_name(&mut self.iface_names, name, "interface") {
            self.push(d);
        }
    }

    pub(super) fn sensor(&mut self, s: &Sensor) {
        self.iface_name(&s.name);
        let count = self.size(&s.bins.count, "the bins");
        let (lo, hi) = (s.bins.lo.value, s.bins.hi.value);
        if let Some(end) = [&s.bins.lo, &s.bins.hi]
            .into_iter()
            .find(|n| n.value.is_nan() || n.value.abs() > SENSOR_RANGE_LIMIT)
        {
            self.push(
                Diagnostic::error(
                    codes::E0707,
                    "sensor value range out of bounds",
                    end.span,
                    format!("{:e}", end.value),
                )
                .with_note(format!(
                    "sensor ranges must lie within ±{SENSOR_RANGE_LIMIT:e} \
                     (the gyro reads 16-bit values, -32768 ..= 32767)"
                )),
            );
        } else if lo >= hi {
            self.push(Diagnostic::error(
                codes::E0702,
                "empty sensor value range",
                s.bins.lo.span.join(s.bins.hi.span),
                "the lower end must be below the upper end",
            ));
        }
        self.rate(&s.rate);
        if let Some(row) = &s.row {
            self.virtual_row(row);
        }
        match &s.target {
            None => self.push(
                Diagnostic::error(
                    codes::E0700,
                    format!("sensor `{}` has no target population", s.name.name),
                    s.name.span,
                    "drives nothing",
                )
                .with_note("write `-> POP` after `bins(...)`: bin b stimulates POP[b]"),
            ),
            Some(t) => {
                if let (Some(n), Some(c)) = (self.pop_ref(t), count)
                    && n != c
                {
                    self.push(
                        Diagnostic::error(
                            codes::E0701,
                            "bins count does not match the target size",
                            s.bins.count.span,
                            format!("{c} bins"),
                        )
                        .with_secondary(t.span, format!("{n} neurons")),
                    );
                }
            }
        }
    }

    pub(super) fn command(&mut self, c: &Command) {
        self.iface_name(&c.name);
        let size = c
            .size
            .as_ref()
            .and_then(|e| self.size(e, &format!("command `{}`", c.name.name)));
        for a in &c.actions {
            self.rate(&a.rate);
            if let Some(row) = &a.row {
                self.virtual_row(row);
            }
            for t in &a.targets {
                if let (Some(n), Some(k)) = (self.pop_ref(t), size)
                    && n != k
                {
                    self.push(
                        Diagnostic::error(
                            codes::E0703,
                            "command size does not match its target",
                            t.span,
                            format!("{n} neurons"),
                        )
                        .with_note(format!(
                            "command `{}` has {k} values; value g stimulates neuron g",
                            c.name.name
                        )),
                    );
                }
            }
        }
    }

    pub(super) fn motor(&mut self, m: &Motor) {
        self.iface_name(&m.name);
        if let (Some(ix), Some((_, info))) = (&m.source.slice, self.res.pop(&m.source.name.name))
            && let Ok(r) = self.res.eval_index(ix, info.size, &[])
            && r.end <= r.start
        {
            self.push(Diagnostic::error(
                codes::E0704,
                format!("motor `{}` counts no neuron", m.name.name),
                ix.span(),
                "empty selection",
            ));
        } else {
            self.pop_ref(&m.source);
        }
        if let Some(t) = self.unit(&m.window, Dim::Time, "100 ms")
            && !(WINDOW_RANGE_S.0..=WINDOW_RANGE_S.1).contains(&t)
        {
            self.push(
                Diagnostic::error(
                    codes::E0504,
                    "time out of range",
                    m.window.span,
                    format!("{t} s"),
                )
                .with_note("counting windows must be between 1 ms and 10 s"),
            );
        }
        let numbers = m.gain.iter().chain(&m.offset);
        let numbers = numbers.chain(m.clamp.iter().flat_map(|(lo, hi)| [lo, hi]));
        let mut bounded = true;
        for n in numbers.filter(|n| n.value.is_nan() || n.value.abs() > MOTOR_LIMIT) {
            bounded = false;
            self.push(
                Diagnostic::error(
                    codes::E0708,
                    "motor number out of bounds",
                    n.span,
                    format!("{:e}", n.value),
                )
                .with_note(format!(
                    "gains, offsets and clamps must lie within ±{MOTOR_LIMIT} \
                     (a motor command is a 32-bit integer)"
                )),
            );
        }
        if let Some((lo, hi)) = &m.clamp
            && bounded
            && lo.value >= hi.value
        {
            self.push(Diagnostic::error(
                codes::E0705,
                "empty clamp range",
                lo.span.join(hi.span),
                "the lower end must be below the upper end",
            ));
        }
    }
}

fn one_to_one_mismatch(s: &PopRef, n: usize, dst: &Ident, m: usize) -> Diagnostic {
    Diagnostic::error(
        codes::E0320,
        "size mismatch in a one-to-one projection",
        s.span,
        format!("{n} neurons"),
    )
    .with_note(format!(
        "`{}` has {m} neurons; one-to-one needs equal sizes",
        dst.name
    ))
}
