//! Name resolution and semantic checks of a parsed file, reporting every error at once.
//!
//! Pass 1 walks the items in order: constants are evaluated (a constant must be defined
//! before it is used, which also rules out cycles) and every population is declared with its
//! concrete size (plain populations, relation arrays and their outputs, WTA members).
//! Pass 2 checks every use: populations may be used before their declaration (the
//! controller's loops need that), so pass 2 sees all of them. Errors are collected, never
//! thrown; a name whose declaration already failed is not reported again at its uses.
//! The result is a [`Resolved`] (constants, sizes) and the diagnostics sorted by position.
//! Error codes are listed in `docs/language.md`. The per-item checks of pass 2 are in
//! `items.rs`.

use std::collections::{BTreeMap, BTreeSet};

use crate::ast::*;
use crate::codes;
use crate::eval::{DEFAULT_WTA_POOL, DeclaredPopId, PopInfo, PopKind, Resolved};
use crate::{Diagnostic, Span};

mod items;

/// Highest stimulation / tonic rate accepted (Hz).
pub const MAX_RATE_HZ: f64 = 10_000.0;
/// Shortest and longest motor counting window (s).
pub const WINDOW_RANGE_S: (f64, f64) = (1e-3, 10.0);
/// Largest magnitude of a sensor range end, in raw sensor units. Sensor readings are 16-bit
/// words (the gyro saturates at −32768 ..= 32767), so a larger end can only be a mistake; the
/// bound also keeps the range's width and its bins finite.
pub const SENSOR_RANGE_LIMIT: f64 = 1e6;
/// Largest magnitude of a motor's gain, offset and clamp ends: a motor command is a 32-bit
/// integer.
pub const MOTOR_LIMIT: f64 = 2_147_483_648.0;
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
pub(crate) fn distance(a: &str, b: &str) -> usize {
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

/// Names longer than this get no "did you mean" hint: the edit distance costs the product of
/// the two lengths, and a hostile file could hold names of megabytes.
const SUGGEST_MAX_LEN: usize = 256;

fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a String>) -> Option<String> {
    let n = name.chars().count();
    if !(3..=SUGGEST_MAX_LEN).contains(&n) {
        return None;
    }
    let limit = n.div_ceil(3);
    candidates
        .filter(|c| c.chars().count().abs_diff(n) <= limit)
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
                    codes::E0203,
                    format!("constant `{}` used before its definition", id.name),
                    id.span,
                    "used here",
                )
                .with_secondary(*def, "defined later here")
                .with_note("constants must be defined before they are used")
            } else {
                let mut d = Diagnostic::error(
                    codes::E0202,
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
                codes::E0302,
                format!("negative size of {what}"),
                e.span,
                format!("evaluates to {v}"),
            ));
            None
        } else if v == 0 {
            self.push(
                Diagnostic::error(
                    codes::E0303,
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
                // Saturating: an absurd size stays absurd (lowering refuses it, E1106) instead
                // of overflowing.
                let size = rows.zip(cols).map(|(a, b)| a.saturating_mul(b));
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
                let mut pool = Some(DEFAULT_WTA_POOL);
                let mut pool_name = None;
                for it in &w.items {
                    if let WtaItem::Pool { size: e, name, .. } = it {
                        pool = self.size(e, "the WTA pool");
                        pool_name = name.clone();
                    }
                }
                let kind = PopKind::Wta {
                    pool: pool.unwrap_or(DEFAULT_WTA_POOL),
                };
                let declared = self.declare_pop(&w.name, size, kind);
                // The pool is a population of its own, right after the members; a name given
                // with `as` is an ordinary population name (duplicates are E0201). The default
                // `<name>.pool` is only taken if the members were (one E0201 per duplicate).
                let pool_name = match pool_name {
                    Some(n) => n,
                    None if declared => Ident {
                        name: format!("{}.pool", w.name.name),
                        span: w.name.span,
                    },
                    None => return,
                };
                let kind = PopKind::WtaPool {
                    group: w.name.name.clone(),
                };
                self.declare_pop(&pool_name, size.and(pool), kind);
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
                    codes::E0201,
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

    /// Declares a population; false (after reporting E0201) if the name is taken.
    fn declare_pop(&mut self, name: &Ident, size: Option<usize>, kind: PopKind) -> bool {
        if let Some(d) = declare_name(&mut self.pop_names, name, "population") {
            self.push(d);
            return false;
        }
        if let Some(size) = size {
            let id = DeclaredPopId(self.res.pops.len() as u32);
            self.res.by_name.insert(name.name.clone(), id);
            self.res.pops.push(PopInfo {
                name: name.name.clone(),
                size,
                kind,
                span: name.span,
            });
        }
        true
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
                    codes::E0200,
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
                    codes::E0402,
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
                    codes::E0400,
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
                        codes::E0403,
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
                codes::E0401,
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
                codes::E0500,
                format!("missing unit on a {}", dim.as_str()),
                q.span,
                format!("write e.g. `{examples}`"),
            ));
            return None;
        };
        match u.unit.si() {
            None => {
                self.push(unknown_unit(u));
                None
            }
            Some((d, _)) if d != dim => {
                self.push(Diagnostic::error(
                    codes::E0502,
                    format!("expected a {}, found a {}", dim.as_str(), d.as_str()),
                    u.span,
                    format!("write e.g. `{examples}`"),
                ));
                None
            }
            Some(_) => Some(q.si()),
        }
    }

    /// A requested virtual row (a sensor's or a tonic drive's `row K`) must not be negative
    /// (E0706); whether the target has that row is the back end's check.
    fn virtual_row(&mut self, row: &Expr) {
        if let Some(v) = self.eval(row, &[])
            && v < 0
        {
            self.push(Diagnostic::error(
                codes::E0706,
                "negative virtual row",
                row.span,
                format!("evaluates to {v}"),
            ));
        }
    }

    fn rate(&mut self, q: &Quantity) {
        if let Some(hz) = self.unit(q, Dim::Rate, "800 Hz")
            && !(hz > 0.0 && hz <= MAX_RATE_HZ)
        {
            self.push(
                Diagnostic::error(
                    codes::E0503,
                    "rate out of range",
                    q.span,
                    format!("{hz} Hz"),
                )
                .with_note("rates must be above 0 Hz and at most 10 kHz"),
            );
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

/// E0501 for a unit the front end does not know, with a hint at the nearest known spelling.
pub(super) fn unknown_unit(u: &UnitLit) -> Diagnostic {
    Diagnostic::error(
        codes::E0501,
        format!("unknown unit `{}`", u.unit.as_str()),
        u.span,
        "not a unit",
    )
    .with_note(unit_hint(u.unit.as_str()))
}

/// Declares `name` in one namespace (`what`: "population", "interface"): `None` the first time,
/// the E0201 duplicate diagnostic (pointing at both declarations) after that.
pub(super) fn declare_name(
    names: &mut BTreeMap<String, Span>,
    name: &Ident,
    what: &str,
) -> Option<Diagnostic> {
    if let Some(first) = names.get(&name.name) {
        return Some(
            Diagnostic::error(
                codes::E0201,
                format!("duplicate {what} `{}`", name.name),
                name.span,
                "declared again here",
            )
            .with_secondary(*first, "first declared here"),
        );
    }
    names.insert(name.name.clone(), name.span);
    None
}
