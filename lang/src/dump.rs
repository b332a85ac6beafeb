//! The stable text form of the AST ([`File::dump`]), used by snapshot tests and `--dump-ast`.
//!
//! One line per node, indented by depth; item lines end with their byte span `@start..end`.
//! Expressions are printed fully parenthesised, index variables with a `$` (`$i`), constants
//! bare (`N`), so the tree structure is visible without reading the grammar. Quantities show
//! the value as written and normalised to SI.

use std::fmt::Write;

use crate::Span;
use crate::ast::*;
use crate::fmt::IndexText;

impl File {
    /// A stable, readable text dump of the tree (for snapshots and debugging).
    pub fn dump(&self) -> String {
        let mut d = Dumper { out: String::new() };
        for item in &self.items {
            d.item(item);
        }
        d.out
    }
}

/// Fully parenthesised text of an expression (`$` marks index variables).
pub fn dump_expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Int(v) => v.to_string(),
        ExprKind::Const(id) => id.name.clone(),
        ExprKind::Var(id) => format!("${}", id.name),
        ExprKind::Neg(x) => format!("(-{})", dump_expr(x)),
        ExprKind::Binary { op, lhs, rhs } => {
            format!("({} {} {})", dump_expr(lhs), op.as_str(), dump_expr(rhs))
        }
        ExprKind::Call { func, args } => {
            let a: Vec<String> = args.iter().map(dump_expr).collect();
            format!("{}({})", func.as_str(), a.join(", "))
        }
    }
}

/// The dump's index printers (fully parenthesised expressions).
const TEXT: IndexText = IndexText(dump_expr);

fn quantity(q: &Quantity) -> String {
    match &q.unit {
        None => format!("{} (no unit)", q.value),
        Some(u) => match u.unit.si() {
            Some((dim, _)) => format!(
                "{} {} (= {:e} SI {})",
                q.value,
                u.unit.as_str(),
                q.si(),
                dim.as_str()
            ),
            None => format!("{} {} (unknown unit)", q.value, u.unit.as_str()),
        },
    }
}

fn weight(w: &Weight) -> String {
    let s = match w.kind {
        WeightKind::Level(l) => format!("level {l:+}"),
        WeightKind::Real(r) => format!("real {r:+}"),
    };
    if w.signed {
        s
    } else {
        format!("{s} (unsigned)")
    }
}

fn map(m: &Map) -> String {
    let mut s = format!("map ${} -> {}", m.var.name, TEXT.index(&m.target));
    if !m.when.is_empty() {
        let _ = write!(s, " when {}", TEXT.conds(&m.when));
    }
    s
}

fn pattern(p: &Pattern) -> String {
    TEXT.pattern(p, map, |ps| format!("pairs {ps}"))
}

struct Dumper {
    out: String,
}

impl Dumper {
    fn line(&mut self, depth: usize, text: &str) {
        for _ in 0..depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn head(&mut self, text: &str, span: Span) {
        self.line(0, &format!("{text} @{}..{}", span.start, span.end));
    }

    fn setting(&mut self, depth: usize, s: &Setting) {
        let t = match s {
            Setting::Tonic { rate, on, row, .. } => {
                let mut t = format!("tonic {}", quantity(rate));
                if let Some(i) = on {
                    t += &format!(" on [{}]", TEXT.index(i));
                }
                if let Some(e) = row {
                    t += &format!(" row {}", dump_expr(e));
                }
                t
            }
            Setting::Leak { which, .. } => format!("leak {}", which.name),
            Setting::Pins { range: r, .. } => format!("at {}", TEXT.range(r)),
        };
        self.line(depth, &t);
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Const(c) => self.head(
                &format!("const {} = {}", c.name.name, dump_expr(&c.value)),
                c.span,
            ),
            Item::Params(p) => {
                self.head("params", p.span);
                for x in &p.params {
                    self.line(1, &format!("{} = {}", x.name.name, quantity(&x.value)));
                }
            }
            Item::Pop(p) => {
                self.head(
                    &format!("pop {}[{}]", p.name.name, dump_expr(&p.size)),
                    p.span,
                );
                for s in &p.settings {
                    self.setting(1, s);
                }
            }
            Item::Relation(r) => self.relation(r),
            Item::Wta(w) => self.wta(w),
            Item::Connect(c) => self.head(
                &format!(
                    "connect {} -> {} {} {}",
                    TEXT.pop_ref(&c.source),
                    TEXT.pop_ref(&c.target),
                    pattern(&c.pattern),
                    weight(&c.weight)
                ),
                c.span,
            ),
            Item::Plastic(p) => self.plastic(p),
            Item::Sensor(s) => {
                self.head(
                    &format!("sensor {}: {}", s.name.name, s.channel.name),
                    s.span,
                );
                let b = &s.bins;
                self.line(
                    1,
                    &format!(
                        "bins {} over {} .. {}",
                        dump_expr(&b.count),
                        b.lo.value,
                        b.hi.value
                    ),
                );
                match &s.target {
                    Some(t) => self.line(1, &format!("target {}", TEXT.pop_ref(t))),
                    None => self.line(1, "target (none)"),
                }
                self.line(1, &format!("rate {}", quantity(&s.rate)));
                if let Some(r) = &s.row {
                    self.line(1, &format!("row {}", dump_expr(r)));
                }
            }
            Item::Command(c) => {
                let size = c
                    .size
                    .as_ref()
                    .map(|e| format!("[{}]", dump_expr(e)))
                    .unwrap_or_default();
                let kind = if c.size.is_some() {
                    "indexed"
                } else {
                    "switch"
                };
                self.head(&format!("command {}{size} ({kind})", c.name.name), c.span);
                for a in &c.actions {
                    let k = match a.kind {
                        ActionKind::Excite => "excite",
                        ActionKind::Inhibit => "inhibit",
                    };
                    let row = a
                        .row
                        .as_ref()
                        .map(|r| format!(" row {}", dump_expr(r)))
                        .unwrap_or_default();
                    self.line(
                        1,
                        &format!(
                            "{k} {} at {}{row}",
                            TEXT.pops(&a.targets),
                            quantity(&a.rate)
                        ),
                    );
                }
            }
            Item::Motor(m) => {
                self.head(
                    &format!("motor {} = count({})", m.name.name, TEXT.pop_ref(&m.source)),
                    m.span,
                );
                self.line(1, &format!("window {}", quantity(&m.window)));
                if let Some(g) = &m.gain {
                    self.line(1, &format!("gain {}", g.value));
                }
                if let Some(c) = &m.offset {
                    self.line(1, &format!("offset {}", c.value));
                }
                if let Some((lo, hi)) = &m.clamp {
                    self.line(1, &format!("clamp {} .. {}", lo.value, hi.value));
                }
            }
        }
    }

    fn relation(&mut self, r: &RelationDecl) {
        self.head(
            &format!(
                "relation {}[{}, {}]",
                r.name.name,
                dump_expr(&r.rows),
                dump_expr(&r.cols)
            ),
            r.span,
        );
        for line in &r.order {
            match *line {
                RelLine::Input(k) => {
                    let Some(i) = r.inputs.get(k) else { continue };
                    let m = i
                        .map
                        .as_ref()
                        .map(|m| format!(" {}", map(m)))
                        .unwrap_or_default();
                    self.line(
                        1,
                        &format!(
                            "{} {}{m} {}",
                            i.role.as_str(),
                            TEXT.pop_ref(&i.source),
                            weight(&i.weight)
                        ),
                    );
                }
                RelLine::Readout(k) => match r.readouts.get(k) {
                    Some(Readout::Preset {
                        preset,
                        plus,
                        minus,
                        weight: w,
                        ..
                    }) => self.line(
                        1,
                        &format!(
                            "readout {} -> {}[{}], {}[{}] {}",
                            preset.as_str(),
                            plus.name.name,
                            dump_expr(&plus.size),
                            minus.name.name,
                            dump_expr(&minus.size),
                            weight(w)
                        ),
                    ),
                    Some(Readout::General {
                        out,
                        index: ix,
                        weight: w,
                        when,
                        ..
                    }) => {
                        let c = if when.is_empty() {
                            String::new()
                        } else {
                            format!(" when {}", TEXT.conds(when))
                        };
                        self.line(
                            1,
                            &format!(
                                "out {}[{}] = [{}] {}{c}",
                                out.name.name,
                                dump_expr(&out.size),
                                dump_expr(ix),
                                weight(w)
                            ),
                        );
                    }
                    None => {}
                },
                RelLine::Setting(k) => {
                    if let Some(s) = r.settings.get(k) {
                        self.setting(1, s);
                    }
                }
            }
        }
    }

    fn wta(&mut self, w: &WtaDecl) {
        self.head(
            &format!("wta {}[{}]", w.name.name, dump_expr(&w.size)),
            w.span,
        );
        for it in &w.items {
            match it {
                WtaItem::Pool { size, name, .. } => {
                    let name = name
                        .as_ref()
                        .map_or(String::new(), |n| format!(" as {}", n.name));
                    self.line(1, &format!("pool {}{name}", dump_expr(size)))
                }
                WtaItem::Lateral { weight: x, .. } => {
                    self.line(1, &format!("lateral {}", weight(x)))
                }
                WtaItem::Excite { weight: x, .. } => self.line(1, &format!("excite {}", weight(x))),
                WtaItem::Inhibit { weight: x, .. } => {
                    self.line(1, &format!("inhibit {}", weight(x)))
                }
                WtaItem::SelfExcite { weight: x, .. } => {
                    self.line(1, &format!("self {}", weight(x)))
                }
                WtaItem::From {
                    sources, weight: x, ..
                } => self.line(1, &format!("from {} {}", TEXT.pops(sources), weight(x))),
                WtaItem::Setting(s) => self.setting(1, s),
            }
        }
    }

    fn plastic(&mut self, p: &Plastic) {
        self.head(
            &format!(
                "plastic {} -> {} {}",
                TEXT.pop_ref(&p.source),
                TEXT.pop_ref(&p.target),
                pattern(&p.pattern)
            ),
            p.span,
        );
        if let Some(w) = &p.weight {
            self.line(1, &format!("weight {}", weight(w)));
        }
        if let Some((s, _)) = &p.init {
            self.line(
                1,
                if *s == InitState::High {
                    "init high"
                } else {
                    "init low"
                },
            );
        }
        let gw = |w: &Option<Weight>| {
            w.as_ref()
                .map(|w| format!(" {}", weight(w)))
                .unwrap_or_default()
        };
        match &p.gate {
            None => self.line(1, "gate (none)"),
            Some(Gate::Always(_)) => self.line(1, "gate always"),
            Some(Gate::Silent {
                pops: ps,
                weight: w,
                ..
            }) => self.line(1, &format!("gate silent({}){}", TEXT.pops(ps), gw(w))),
            Some(Gate::Active {
                pops: ps,
                weight: w,
                ..
            }) => self.line(1, &format!("gate active({}){}", TEXT.pops(ps), gw(w))),
        }
    }
}
