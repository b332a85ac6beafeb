//! Name resolution and semantic checks of a parsed file, reporting every error at once.
//!
//! Pass 1 walks the items in order: constants are evaluated (a constant must be defined
//! before it is used, which also rules out cycles) and every population is declared with its
//! concrete size (plain populations, relation arrays and their outputs, WTA members).
//! Pass 2 checks every use: populations may be used before their declaration (the
//! controller's loops need that), so pass 2 sees all of them. Errors are collected, never
//! thrown; a name whose declaration already failed is not reported again at its uses.
//! The result is a [`Resolved`] (constants, sizes) and the diagnostics sorted by position.
//! Error codes are listed in `docs/language.md`.

use std::collections::{BTreeMap, BTreeSet};

use crate::ast::*;
use crate::eval::{DEFAULT_WTA_POOL, PopId, PopInfo, PopKind, Resolved, check_within};
use crate::{Diagnostic, Span};

/// Highest stimulation / tonic rate accepted (Hz).
pub const MAX_RATE_HZ: f64 = 10_000.0;
/// Shortest and longest motor counting window (s).
pub const WINDOW_RANGE_S: (f64, f64) = (1e-3, 10.0);
/// Largest weight level magnitude of the chip family (levels are ±1..±4).
pub const MAX_LEVEL: i8 = 4;

/// Checks a file; an empty vector means it is valid.
pub fn check(file: &File) -> Vec<Diagnostic> {
    analyse(file).1
}

/// Checks a file and returns its elaborated facts, or every error.
pub fn resolve(file: &File) -> Result<Resolved, Vec<Diagnostic>> {
    let (res, diags) = analyse(file);
    if diags.iter().any(Diagnostic::is_error) {
        Err(diags)
    } else {
        Ok(res)
    }
}

/// Checks a file and returns what could be resolved together with all diagnostics.
pub fn analyse(file: &File) -> (Resolved, Vec<Diagnostic>) {
    let mut c = Checker::default();
    for item in &file.items {
        if let Item::Const(k) = item {
            c.const_defs
                .entry(k.name.name.clone())
                .or_insert(k.name.span);
        }
    }
    for item in &file.items {
        c.declare(item);
    }
    for item in &file.items {
        c.item(item);
    }
    let mut diags = c.diags;
    diags.sort_by_key(|d| (d.primary.span.start, d.primary.span.end));
    (c.res, diags)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Sign {
    Exc,
    Inh,
    Any,
}

#[derive(Default)]
struct Checker {
    res: Resolved,
    diags: Vec<Diagnostic>,
    /// First definition of every constant name anywhere in the file.
    const_defs: BTreeMap<String, Span>,
    /// Constants whose definition failed (uses are not reported again).
    bad_consts: BTreeSet<String>,
    /// Every declared population name (valid or not) with its first declaration.
    pop_names: BTreeMap<String, Span>,
    /// Interface names (sensors, commands, motors).
    iface_names: BTreeMap<String, Span>,
    /// Parameter names.
    param_names: BTreeMap<String, Span>,
}

/// Levenshtein distance, for "did you mean" hints.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a String>) -> Option<String> {
    if name.chars().count() < 3 {
        return None;
    }
    let limit = name.chars().count().div_ceil(3);
    candidates
        .map(|c| (distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

fn collect_consts<'a>(e: &'a Expr, out: &mut Vec<&'a Ident>) {
    match &e.kind {
        ExprKind::Int(_) | ExprKind::Var(_) => {}
        ExprKind::Const(id) => out.push(id),
        ExprKind::Neg(x) => collect_consts(x, out),
        ExprKind::Binary { lhs, rhs, .. } => {
            collect_consts(lhs, out);
            collect_consts(rhs, out);
        }
        ExprKind::Call { args, .. } => args.iter().for_each(|a| collect_consts(a, out)),
    }
}

impl Checker {
    fn push(&mut self, d: impl Into<Box<Diagnostic>>) {
        self.diags.push(*d.into());
    }

    // ------------------------------------------------------------ expressions

    /// Reports every unknown constant in `e`; false if any is missing.
    fn consts_ok(&mut self, e: &Expr) -> bool {
        let mut ids = Vec::new();
        collect_consts(e, &mut ids);
        let mut ok = true;
        for id in ids {
            if self.res.consts.contains_key(&id.name) {
                continue;
            }
            ok = false;
            if self.bad_consts.contains(&id.name) {
                continue;
            }
            let d = if let Some(def) = self.const_defs.get(&id.name) {
                Diagnostic::error(
                    "E0203",
                    format!("constant `{}` used before its definition", id.name),
                    id.span,
                    "used here",
                )
                .with_secondary(*def, "defined later here")
                .with_note("constants must be defined before they are used")
            } else {
                let mut d = Diagnostic::error(
                    "E0202",
                    format!("unknown constant `{}`", id.name),
                    id.span,
                    "not defined",
                );
                if self.pop_names.contains_key(&id.name) {
                    d = d.with_note(format!(
                        "`{}` is a population; sizes and indices take integer constants",
                        id.name
                    ));
                } else if id.name == "i" || id.name == "j" {
                    d = d.with_note(
                        "`i` and `j` are bound only in a relation's `out` lines; \
                         elsewhere bind a variable with `map(v -> ...)`",
                    );
                } else if let Some(s) = suggest(&id.name, self.const_defs.keys()) {
                    d = d.with_note(s);
                }
                d
            };
            self.push(d);
        }
        ok
    }

    /// Evaluates `e` (reporting errors); `None` if it failed.
    fn eval(&mut self, e: &Expr, vars: &[(&str, i64)]) -> Option<i64> {
        if !self.consts_ok(e) {
            return None;
        }
        match self.res.eval(e, vars) {
            Ok(v) => Some(v),
            Err(d) => {
                self.push(d);
                None
            }
        }
    }

    /// Evaluates a size (must be at least 1).
    fn size(&mut self, e: &Expr, what: &str) -> Option<usize> {
        let v = self.eval(e, &[])?;
        if v < 0 {
            self.push(Diagnostic::error(
                "E0302",
                format!("negative size of {what}"),
                e.span,
                format!("evaluates to {v}"),
            ));
            None
        } else if v == 0 {
            self.push(
                Diagnostic::error(
                    "E0303",
                    format!("{what} has no neurons"),
                    e.span,
                    "evaluates to 0",
                )
                .with_note("sizes must be at least 1"),
            );
            None
        } else {
            Some(v as usize)
        }
    }

    // ------------------------------------------------------------ pass 1: declarations

    fn declare(&mut self, item: &Item) {
        match item {
            Item::Const(k) => self.const_decl(k),
            Item::Pop(p) => {
                let size = self.size(&p.size, &format!("population `{}`", p.name.name));
                self.declare_pop(&p.name, size, PopKind::Plain);
            }
            Item::Relation(r) => {
                let what = format!("relation `{}`", r.name.name);
                let rows = self.size(&r.rows, &format!("the rows of {what}"));
                let cols = self.size(&r.cols, &format!("the columns of {what}"));
                let kind = PopKind::RelationArray {
                    rows: rows.unwrap_or(0),
                    cols: cols.unwrap_or(0),
                };
                let size = rows.zip(cols).map(|(a, b)| a * b);
                self.declare_pop(&r.name, size, kind);
                for ro in &r.readouts {
                    let outs: Vec<&OutDecl> = match ro {
                        Readout::Preset { plus, minus, .. } => vec![plus, minus],
                        Readout::General { out, .. } => vec![out],
                    };
                    for o in outs {
                        let s = self.size(&o.size, &format!("output `{}`", o.name.name));
                        let kind = PopKind::RelationOut {
                            relation: r.name.name.clone(),
                        };
                        self.declare_pop(&o.name, s, kind);
                    }
                }
            }
            Item::Wta(w) => {
                let size = self.size(&w.size, &format!("WTA group `{}`", w.name.name));
                let mut pool = DEFAULT_WTA_POOL;
                for it in &w.items {
                    if let WtaItem::Pool { size: e, .. } = it {
                        pool = self.size(e, "the WTA pool").unwrap_or(DEFAULT_WTA_POOL);
                    }
                }
                self.declare_pop(&w.name, size, PopKind::Wta { pool });
            }
            _ => {}
        }
    }

    fn const_decl(&mut self, k: &ConstDecl) {
        if self.res.consts.contains_key(&k.name.name) || self.bad_consts.contains(&k.name.name) {
            let first = self
                .const_defs
                .get(&k.name.name)
                .copied()
                .unwrap_or(k.name.span);
            self.push(
                Diagnostic::error(
                    "E0201",
                    format!("duplicate constant `{}`", k.name.name),
                    k.name.span,
                    "defined again here",
                )
                .with_secondary(first, "first defined here"),
            );
            return;
        }
        match self.eval(&k.value, &[]) {
            Some(v) => {
                self.res.consts.insert(k.name.name.clone(), v);
            }
            None => {
                self.bad_consts.insert(k.name.name.clone());
            }
        }
    }

    fn declare_pop(&mut self, name: &Ident, size: Option<usize>, kind: PopKind) {
        if let Some(first) = self.pop_names.get(&name.name) {
            let d = Diagnostic::error(
                "E0201",
                format!("duplicate population `{}`", name.name),
                name.span,
                "declared again here",
            )
            .with_secondary(*first, "first declared here");
            self.push(d);
            return;
        }
        self.pop_names.insert(name.name.clone(), name.span);
        if let Some(size) = size {
            let id = PopId(self.res.pops.len() as u32);
            self.res.by_name.insert(name.name.clone(), id);
            self.res.pops.push(PopInfo {
                name: name.name.clone(),
                size,
                kind,
                span: name.span,
            });
        }
    }

    // ------------------------------------------------------------ pass 2: uses

    fn item(&mut self, item: &Item) {
        match item {
            Item::Const(_) => {}
            Item::Params(p) => self.params(p),
            Item::Pop(p) => self.settings(&p.name.name, &p.settings),
            Item::Relation(r) => self.relation(r),
            Item::Wta(w) => self.wta(w),
            Item::Connect(c) => {
                let src = self.pop_ref(&c.source);
                let dst = self.pop_ref(&c.target);
                self.pattern(&c.pattern, src, dst, &c.source, &c.target);
                self.weight(&c.weight, Sign::Any, "connect");
            }
            Item::Plastic(p) => self.plastic(p),
            Item::Sensor(s) => self.sensor(s),
            Item::Command(c) => self.command(c),
            Item::Motor(m) => self.motor(m),
        }
    }

    /// Resolves a population reference to the size of the selection.
    fn pop_ref(&mut self, p: &PopRef) -> Option<usize> {
        if self.res.pop(&p.name.name).is_none() {
            if !self.pop_names.contains_key(&p.name.name) {
                let mut d = Diagnostic::error(
                    "E0200",
                    format!("unknown population `{}`", p.name.name),
                    p.name.span,
                    "not declared",
                );
                if self.iface_names.contains_key(&p.name.name) {
                    d = d.with_note(format!(
                        "`{}` is an interface, not a population",
                        p.name.name
                    ));
                } else if let Some(s) = suggest(&p.name.name, self.pop_names.keys()) {
                    d = d.with_note(s);
                }
                self.push(d);
            }
            return None;
        }
        if let Some(ix) = &p.slice {
            let ok = match ix {
                Index::One(e) => self.consts_ok(e),
                Index::Range(r) => {
                    let a = r.lo.as_ref().is_none_or(|e| self.consts_ok(e));
                    let b = r.hi.as_ref().is_none_or(|e| self.consts_ok(e));
                    a && b
                }
            };
            if !ok {
                return None;
            }
        }
        match self.res.pop_range(p) {
            Ok(r) => Some(r.len()),
            Err(d) => {
                self.push(d);
                None
            }
        }
    }

    fn weight(&mut self, w: &Weight, want: Sign, role: &str) {
        if !w.signed {
            self.push(
                Diagnostic::error(
                    "E0402",
                    "weight without a sign",
                    w.span,
                    "write `+` or `-` here",
                )
                .with_note("the sign says excitatory (`+3`) or inhibitory (`-3`)"),
            );
            return;
        }
        match w.kind {
            WeightKind::Level(l) if l == 0 || l.abs() > MAX_LEVEL => {
                let d = Diagnostic::error(
                    "E0400",
                    "weight level outside ±1..±4",
                    w.span,
                    if l == 0 {
                        "a zero weight".to_string()
                    } else {
                        "no such level".to_string()
                    },
                )
                .with_note(
                    "the chip offers four levels per synapse type: +1..+4 excitatory, -1..-4 \
                     inhibitory; write a real weight like `+0.5` to have it quantised",
                );
                self.push(d);
                return;
            }
            WeightKind::Real(r) if r == 0.0 || r.abs() > f64::from(MAX_LEVEL) => {
                self.push(
                    Diagnostic::error(
                        "E0403",
                        "real weight out of range",
                        w.span,
                        "must be 0 < |w| <= 4",
                    )
                    .with_note("real weights are in level units and are quantised later"),
                );
                return;
            }
            _ => {}
        }
        let (bad, needs) = match want {
            Sign::Exc => (w.is_inhibitory(), "an excitatory (positive)"),
            Sign::Inh => (!w.is_inhibitory(), "an inhibitory (negative)"),
            Sign::Any => (false, ""),
        };
        if bad {
            let label = if w.is_inhibitory() {
                "this is inhibitory"
            } else {
                "this is excitatory"
            };
            self.push(Diagnostic::error(
                "E0401",
                format!("`{role}` needs {needs} weight"),
                w.span,
                label,
            ));
        }
    }

    /// Checks a quantity's unit against `dim`; returns its SI value.
    fn unit(&mut self, q: &Quantity, dim: Dim, examples: &str) -> Option<f64> {
        let Some(u) = &q.unit else {
            self.push(Diagnostic::error(
                "E0500",
                format!("missing unit on a {}", dim.as_str()),
                q.span,
                format!("write e.g. `{examples}`"),
            ));
            return None;
        };
        match u.unit.si() {
            None => {
                self.push(
                    Diagnostic::error(
                        "E0501",
                        format!("unknown unit `{}`", u.unit.as_str()),
                        u.span,
                        "not a unit",
                    )
                    .with_note(unit_hint(u.unit.as_str())),
                );
                None
            }
            Some((d, _)) if d != dim => {
                self.push(Diagnostic::error(
                    "E0502",
                    format!("expected a {}, found a {}", dim.as_str(), d.as_str()),
                    u.span,
                    format!("write e.g. `{examples}`"),
                ));
                None
            }
            Some(_) => Some(q.si()),
        }
    }

    fn rate(&mut self, q: &Quantity) {
        if let Some(hz) = self.unit(q, Dim::Rate, "800 Hz")
            && !(hz > 0.0 && hz <= MAX_RATE_HZ)
        {
            self.push(
                Diagnostic::error("E0503", "rate out of range", q.span, format!("{hz} Hz"))
                    .with_note("rates must be above 0 Hz and at most 10 kHz"),
            );
        }
    }

    // ------------------------------------------------------------ items

    fn params(&mut self, p: &ParamsBlock) {
        for x in &p.params {
            if let Some(first) = self.param_names.get(&x.name.name) {
                let d = Diagnostic::error(
                    "E0204",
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
                self.push(
                    Diagnostic::error(
                        "E0501",
                        format!("unknown unit `{}`", u.unit.as_str()),
                        u.span,
                        "not a unit",
                    )
                    .with_note(unit_hint(u.unit.as_str())),
                );
            }
        }
    }

    fn settings(&mut self, pop: &str, settings: &[Setting]) {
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
                        "E0802",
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
                Setting::Tonic { rate, on, .. } => {
                    self.rate(rate);
                    if let (Some(ix), Some(n)) = (on, size) {
                        self.index_in(ix, n, pop);
                    }
                }
                Setting::Leak { which, .. } => {
                    if which.name != "tau1" && which.name != "tau2" {
                        self.push(
                            Diagnostic::error(
                                "E0800",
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
    fn index_in(&mut self, ix: &Index, n: usize, pop: &str) -> Option<std::ops::Range<usize>> {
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

    fn pins(&mut self, range: &Range, size: Option<usize>) {
        if range.lo.is_none() || range.hi.is_none() {
            self.push(Diagnostic::error(
                "E0312",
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
                "E0311",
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
                "E0801",
                "pin count does not match the population size",
                range.span,
                format!("{} physical neurons for {n} neurons", hi - lo),
            ));
        }
    }

    fn relation(&mut self, r: &RelationDecl) {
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
                    "E0323",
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
                    "E0324",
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

    fn rel_input(&mut self, input: &RelInput, shape: Option<(usize, usize)>, rel: &str) {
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
                    "E0321",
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
    fn map(&mut self, m: &Map, n_src: usize, n_dst: usize, dst: &str) {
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
        if ok && let Err(d) = self.res.map_pairs(m, n_src, n_dst, dst) {
            self.push(d);
        }
    }

    fn readout(&mut self, ro: &Readout, shape: Option<(usize, usize)>, rel: &str) {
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
                            "E0322",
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
                        .all(|c| self.consts_ok(&c.lhs) & self.consts_ok(&c.rhs));
                if ok && let Err(d) = self.res.readout_synapses(ro, rows, cols) {
                    self.push(d);
                }
            }
        }
    }

    fn wta(&mut self, w: &WtaDecl) {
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
                    "E0802",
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

    fn pattern(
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

    fn plastic(&mut self, p: &Plastic) {
        let src = self.pop_ref(&p.source);
        let dst = self.pop_ref(&p.target);
        self.pattern(&p.pattern, src, dst, &p.source, &p.target);
        if let Some(w) = &p.weight {
            if w.signed && w.is_inhibitory() {
                self.push(
                    Diagnostic::error(
                        "E0601",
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
                    "E0600",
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
                    self.weight(w, Sign::Any, "gate active");
                }
            }
        }
    }

    fn iface_name(&mut self, name: &Ident) {
        if let Some(first) = self.iface_names.get(&name.name) {
            let d = Diagnostic::error(
                "E0201",
                format!("duplicate interface `{}`", name.name),
                name.span,
                "declared again here",
            )
            .with_secondary(*first, "first declared here");
            self.push(d);
        } else {
            self.iface_names.insert(name.name.clone(), name.span);
        }
    }

    fn sensor(&mut self, s: &Sensor) {
        self.iface_name(&s.name);
        let count = self.size(&s.bins.count, "the bins");
        if s.bins.lo.value >= s.bins.hi.value || s.bins.lo.value.is_nan() {
            self.push(Diagnostic::error(
                "E0702",
                "empty sensor value range",
                s.bins.lo.span.join(s.bins.hi.span),
                "the lower end must be below the upper end",
            ));
        }
        self.rate(&s.rate);
        if let Some(row) = &s.row
            && let Some(v) = self.eval(row, &[])
            && v < 0
        {
            self.push(Diagnostic::error(
                "E0706",
                "negative virtual row",
                row.span,
                format!("evaluates to {v}"),
            ));
        }
        match &s.target {
            None => self.push(
                Diagnostic::error(
                    "E0700",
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
                            "E0701",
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

    fn command(&mut self, c: &Command) {
        self.iface_name(&c.name);
        let size = c
            .size
            .as_ref()
            .and_then(|e| self.size(e, &format!("command `{}`", c.name.name)));
        for a in &c.actions {
            self.rate(&a.rate);
            for t in &a.targets {
                if let (Some(n), Some(k)) = (self.pop_ref(t), size)
                    && n != k
                {
                    self.push(
                        Diagnostic::error(
                            "E0703",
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

    fn motor(&mut self, m: &Motor) {
        self.iface_name(&m.name);
        if let (Some(ix), Some((_, info))) = (&m.source.slice, self.res.pop(&m.source.name.name))
            && let Ok(r) = self.res.eval_index(ix, info.size, &[])
            && r.end <= r.start
        {
            self.push(Diagnostic::error(
                "E0704",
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
                    "E0504",
                    "time out of range",
                    m.window.span,
                    format!("{t} s"),
                )
                .with_note("counting windows must be between 1 ms and 10 s"),
            );
        }
        if let Some((lo, hi)) = &m.clamp
            && lo.value >= hi.value
        {
            self.push(Diagnostic::error(
                "E0705",
                "empty clamp range",
                lo.span.join(hi.span),
                "the lower end must be below the upper end",
            ));
        }
    }
}

/// The note for an unknown unit: a case fix if one exists, else the list of units.
fn unit_hint(text: &str) -> String {
    const UNITS: &[&str] = &["Hz", "kHz", "s", "ms", "us", "pA", "nA", "uA", "mV", "V"];
    match UNITS.iter().find(|u| u.eq_ignore_ascii_case(text)) {
        Some(u) => format!("did you mean `{u}`? units are case-sensitive"),
        None => "units: Hz, kHz (rates); s, ms, us (times); pA, nA, uA (currents); mV, V".into(),
    }
}

fn one_to_one_mismatch(s: &PopRef, n: usize, dst: &Ident, m: usize) -> Diagnostic {
    Diagnostic::error(
        "E0320",
        "size mismatch in a one-to-one projection",
        s.span,
        format!("{n} neurons"),
    )
    .with_note(format!(
        "`{}` has {m} neurons; one-to-one needs equal sizes",
        dst.name
    ))
}
