//! The canonical pretty printer behind `snn fmt`.
//!
//! One item per line (blocks one setting per line, indented by four spaces), single spaces
//! around operators and arrows, minimal parentheses (the tree decides grouping), numbers in
//! their shortest form, units as canonically spelled. Comments are kept: a comment on its
//! own line stays before the next line it preceded, a comment after code on the same line
//! stays at the end of that line, and a single blank line is kept where the source had one
//! or more. Formatting is idempotent and a formatted file parses to the same tree (modulo
//! spans); the tests check both over the corpus.

use crate::ast::*;
use crate::{Diagnostic, parse};

/// Parses `src` and prints it in canonical form.
pub fn format_source(src: &str) -> Result<String, Vec<Diagnostic>> {
    let file = parse(src)?;
    Ok(format_file(&file, src))
}

/// Prints a parsed file in canonical form; `src` is the text it was parsed from (for
/// comments and blank lines).
pub fn format_file(file: &File, src: &str) -> String {
    let mut p = Printer {
        src,
        comments: &file.comments,
        next: 0,
        out: String::new(),
        last_end: 0,
        fresh_block: true,
    };
    for item in &file.items {
        p.item(item);
    }
    p.leading(u32::MAX, 0);
    if p.out.is_empty() {
        return p.out;
    }
    while p.out.ends_with("\n\n") {
        p.out.pop();
    }
    p.out
}

/// Canonical text of a number: integers without a decimal point, others shortest.
pub fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

fn real(v: f64) -> String {
    let s = format!("{}", v.abs());
    if s.contains('.') { s } else { format!("{s}.0") }
}

/// Canonical text of a weight (`+3`, `-4`, `+0.75`).
pub fn weight(w: &Weight) -> String {
    let (mag, neg) = match w.kind {
        WeightKind::Level(l) => (i16::from(l).abs().to_string(), l < 0),
        WeightKind::Real(r) => (real(r), r.is_sign_negative()),
    };
    match (w.signed, neg) {
        (false, _) => mag,
        (true, true) => format!("-{mag}"),
        (true, false) => format!("+{mag}"),
    }
}

fn prec(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::Binary {
            op: BinOp::Add | BinOp::Sub,
            ..
        } => 1,
        ExprKind::Binary { .. } => 2,
        ExprKind::Neg(_) => 3,
        _ => 4,
    }
}

/// Canonical text of an expression with minimal parentheses.
pub fn expr(e: &Expr) -> String {
    let wrap = |x: &Expr, paren: bool| {
        if paren {
            format!("({})", expr(x))
        } else {
            expr(x)
        }
    };
    match &e.kind {
        ExprKind::Int(v) => v.to_string(),
        ExprKind::Const(id) | ExprKind::Var(id) => id.name.clone(),
        ExprKind::Neg(x) => format!("-{}", wrap(x, prec(x) < 3)),
        ExprKind::Binary { op, lhs, rhs } => {
            let p = prec(e);
            format!(
                "{} {} {}",
                wrap(lhs, prec(lhs) < p),
                op.as_str(),
                wrap(rhs, prec(rhs) <= p)
            )
        }
        ExprKind::Call { func, args } => {
            let a: Vec<String> = args.iter().map(expr).collect();
            format!("{}({})", func.as_str(), a.join(", "))
        }
    }
}

/// Printers of the index-level syntax (ranges, indices, population references, conditions),
/// shared by this formatter and the AST dump ([`crate::dump`]): the two differ only in how they
/// print an expression, which is the wrapped function.
#[derive(Clone, Copy)]
pub(crate) struct IndexText(pub(crate) fn(&Expr) -> String);

impl IndexText {
    /// `lo..hi` or `lo..=hi`, either bound optional.
    pub(crate) fn range(self, r: &Range) -> String {
        let lo = r.lo.as_ref().map(self.0).unwrap_or_default();
        let hi = r.hi.as_ref().map(self.0).unwrap_or_default();
        format!("{lo}{}{hi}", if r.inclusive { "..=" } else { ".." })
    }

    /// One index expression or a range.
    pub(crate) fn index(self, i: &Index) -> String {
        match i {
            Index::One(e) => (self.0)(e),
            Index::Range(r) => self.range(r),
        }
    }

    /// `name` or `name[index]`.
    pub(crate) fn pop_ref(self, p: &PopRef) -> String {
        match &p.slice {
            None => p.name.name.clone(),
            Some(s) => format!("{}[{}]", p.name.name, self.index(s)),
        }
    }

    /// Population references separated by `, `.
    pub(crate) fn pops(self, ps: &[PopRef]) -> String {
        let each: Vec<String> = ps.iter().map(|p| self.pop_ref(p)).collect();
        each.join(", ")
    }

    /// Comparisons joined by ` and `.
    pub(crate) fn conds(self, cs: &[Cond]) -> String {
        let each: Vec<String> = cs
            .iter()
            .map(|c| {
                format!(
                    "{} {} {}",
                    (self.0)(&c.lhs),
                    c.op.as_str(),
                    (self.0)(&c.rhs)
                )
            })
            .collect();
        each.join(" and ")
    }

    /// A connection pattern: `map` prints a `map` pattern and `pairs` wraps the
    /// `from -> to` list (joined by `, `), the two places where formatter and dump differ.
    pub(crate) fn pattern(
        self,
        p: &Pattern,
        map: fn(&Map) -> String,
        pairs: fn(String) -> String,
    ) -> String {
        match p {
            Pattern::OneToOne(_) => "one_to_one".into(),
            Pattern::All(_) => "all".into(),
            Pattern::Map(m) => map(m),
            Pattern::Pairs { pairs: ps, .. } => {
                let each: Vec<String> = ps
                    .iter()
                    .map(|p| format!("{} -> {}", (self.0)(&p.from), self.index(&p.to)))
                    .collect();
                pairs(each.join(", "))
            }
        }
    }
}

/// The formatter's index printers (minimal parentheses).
const TEXT: IndexText = IndexText(expr);

fn quantity(q: &Quantity) -> String {
    match &q.unit {
        None => number(q.value),
        Some(u) => format!("{} {}", number(q.value), u.unit.as_str()),
    }
}

fn map(m: &Map) -> String {
    let when = if m.when.is_empty() {
        String::new()
    } else {
        format!(" when {}", TEXT.conds(&m.when))
    };
    format!("map({} -> {}{when})", m.var.name, TEXT.index(&m.target))
}

fn pattern(p: &Pattern) -> String {
    TEXT.pattern(p, map, |ps| format!("pairs({ps})"))
}

fn setting(s: &Setting) -> String {
    match s {
        Setting::Tonic { rate, on, row, .. } => {
            let on = on
                .as_ref()
                .map_or(String::new(), |i| format!(" on [{}]", TEXT.index(i)));
            let row = row
                .as_ref()
                .map_or(String::new(), |e| format!(" row {}", expr(e)));
            format!("tonic {}{on}{row};", quantity(rate))
        }
        Setting::Leak { which, .. } => format!("leak {};", which.name),
        Setting::Pins { range: r, .. } => format!("at {};", TEXT.range(r)),
    }
}

fn out_decl(o: &OutDecl) -> String {
    format!("{}[{}]", o.name.name, expr(&o.size))
}

fn gate(g: &Gate) -> String {
    let w = |w: &Option<Weight>| {
        w.as_ref()
            .map(|w| format!(" {}", weight(w)))
            .unwrap_or_default()
    };
    match g {
        Gate::Always(_) => "gate always".into(),
        Gate::Silent {
            pops: ps,
            weight: x,
            ..
        } => format!("gate silent({}){}", TEXT.pops(ps), w(x)),
        Gate::Active {
            pops: ps,
            weight: x,
            ..
        } => format!("gate active({}){}", TEXT.pops(ps), w(x)),
    }
}

struct Printer<'a> {
    src: &'a str,
    comments: &'a [Comment],
    next: usize,
    out: String,
    /// End of the last source text accounted for (for blank-line detection).
    last_end: u32,
    /// True right after a `{` or at the file start (no blank line there).
    fresh_block: bool,
}

impl Printer<'_> {
    /// Emits a blank line if the source had one between `last_end` and `pos`.
    fn blank_before(&mut self, pos: u32) {
        let gap = self
            .src
            .get(self.last_end as usize..(pos as usize).min(self.src.len()))
            .unwrap_or("");
        let blank = gap.split('\n').skip(1).collect::<Vec<_>>();
        let had_blank =
            blank.len() >= 2 && blank[..blank.len() - 1].iter().any(|l| l.trim().is_empty());
        if had_blank && !self.fresh_block && !self.out.is_empty() {
            self.out.push('\n');
        }
    }

    fn put(&mut self, indent: usize, text: &str) {
        for _ in 0..indent {
            self.out.push_str("    ");
        }
        self.out.push_str(text);
        self.out.push('\n');
        self.fresh_block = false;
    }

    /// Emits every pending comment that starts before `pos`, each on its own line.
    fn leading(&mut self, pos: u32, indent: usize) {
        while let Some(c) = self.comments.get(self.next) {
            if c.span.start >= pos {
                break;
            }
            self.blank_before(c.span.start);
            let text = c.text.clone();
            self.put(indent, &text);
            self.last_end = c.span.end;
            self.next += 1;
        }
    }

    /// Emits a line for source text `start..end`, with its leading and trailing comments.
    fn line(&mut self, indent: usize, start: u32, end: u32, text: &str) {
        self.leading(start, indent);
        self.blank_before(start);
        self.put(indent, text);
        self.last_end = end;
        self.trailing(end);
    }

    /// Appends a comment that follows `end` on the same source line with no code in between
    /// (so `pop x[3] { leak tau1; } // c` keeps `// c` after the `}`, not after `leak tau1;`).
    fn trailing(&mut self, end: u32) {
        if let Some(c) = self.comments.get(self.next) {
            let between = self
                .src
                .get(end as usize..c.span.start as usize)
                .unwrap_or("\n");
            let separators_only = between
                .chars()
                .all(|ch| ch == ' ' || ch == '\t' || ch == ';' || ch == ',');
            if c.span.start >= end && separators_only && !c.text.contains('\n') {
                self.out.pop();
                self.out.push(' ');
                self.out.push_str(&c.text);
                self.out.push('\n');
                self.last_end = c.span.end;
                self.next += 1;
            }
        }
    }

    /// Opens a block item: its header line ending in `{`.
    fn open(&mut self, start: u32, header: &str) {
        self.leading(start, 0);
        self.blank_before(start);
        self.put(0, &format!("{header} {{"));
        self.last_end = start;
        self.fresh_block = true;
    }

    /// Closes a block item ending at `end` (the byte after `}`).
    fn close(&mut self, end: u32) {
        self.leading(end.saturating_sub(1), 1);
        self.put(0, "}");
        self.last_end = end;
        self.trailing(end);
    }

    fn block(
        &mut self,
        span: crate::Span,
        header: &str,
        lines: Vec<(crate::Span, String)>,
        is_block: bool,
    ) {
        if !is_block {
            self.line(0, span.start, span.end, &format!("{header};"));
            return;
        }
        if lines.is_empty()
            && !self
                .comments
                .iter()
                .skip(self.next)
                .any(|c| c.span.start < span.end)
        {
            self.line(0, span.start, span.end, &format!("{header} {{}}"));
            return;
        }
        self.open(span.start, header);
        for (s, text) in lines {
            self.line(1, s.start, s.end, &text);
        }
        self.close(span.end);
    }

    fn item(&mut self, item: &Item) {
        let span = item.span();
        let text = match item {
            Item::Params(p) => {
                let lines = p
                    .params
                    .iter()
                    .map(|x| (x.span, format!("{} = {};", x.name.name, quantity(&x.value))))
                    .collect();
                return self.block(span, "params", lines, true);
            }
            Item::Pop(p) => {
                let lines = p.settings.iter().map(|s| (s.span(), setting(s))).collect();
                let header = format!("pop {}[{}]", p.name.name, expr(&p.size));
                return self.block(span, &header, lines, p.block);
            }
            Item::Relation(r) => {
                let header = format!(
                    "relation {}[{}, {}]",
                    r.name.name,
                    expr(&r.rows),
                    expr(&r.cols)
                );
                let lines = r.order.iter().filter_map(|l| rel_line(r, *l)).collect();
                return self.block(span, &header, lines, true);
            }
            Item::Wta(w) => {
                let lines = w.items.iter().map(|i| (i.span(), wta_item(i))).collect();
                let header = format!("wta {}[{}]", w.name.name, expr(&w.size));
                return self.block(span, &header, lines, w.block);
            }
            Item::Const(c) => format!("const {} = {};", c.name.name, expr(&c.value)),
            Item::Connect(c) => format!(
                "connect {} -> {} {} {};",
                TEXT.pop_ref(&c.source),
                TEXT.pop_ref(&c.target),
                pattern(&c.pattern),
                weight(&c.weight)
            ),
            Item::Plastic(p) => plastic_line(p),
            Item::Sensor(s) => sensor_line(s),
            Item::Command(c) => command_line(c),
            Item::Motor(m) => motor_line(m),
        };
        self.line(0, span.start, span.end, &text);
    }
}

/// `plastic a -> b PATTERN [W] [init high|low] [gate ...];`
fn plastic_line(p: &Plastic) -> String {
    let mut t = format!(
        "plastic {} -> {} {}",
        TEXT.pop_ref(&p.source),
        TEXT.pop_ref(&p.target),
        pattern(&p.pattern)
    );
    if let Some(w) = &p.weight {
        t.push(' ');
        t.push_str(&weight(w));
    }
    if let Some((s, _)) = &p.init {
        t.push_str(if *s == InitState::High {
            " init high"
        } else {
            " init low"
        });
    }
    if let Some(g) = &p.gate {
        t.push(' ');
        t.push_str(&gate(g));
    }
    t.push(';');
    t
}

/// `sensor s: channel bins(N, lo .. hi) [-> pop] at RATE [row K];`
fn sensor_line(s: &Sensor) -> String {
    let b = &s.bins;
    let mut t = format!(
        "sensor {}: {} bins({}, {} .. {})",
        s.name.name,
        s.channel.name,
        expr(&b.count),
        number(b.lo.value),
        number(b.hi.value)
    );
    if let Some(p) = &s.target {
        t.push_str(&format!(" -> {}", TEXT.pop_ref(p)));
    }
    t.push_str(&format!(" at {}", quantity(&s.rate)));
    if let Some(r) = &s.row {
        t.push_str(&format!(" row {}", expr(r)));
    }
    t.push(';');
    t
}

/// `command c[N]: excite|inhibit POPS at RATE [row K], ...;`
fn command_line(c: &Command) -> String {
    let size = c
        .size
        .as_ref()
        .map(|e| format!("[{}]", expr(e)))
        .unwrap_or_default();
    let acts: Vec<String> = c
        .actions
        .iter()
        .map(|a| {
            let k = if a.kind == ActionKind::Excite {
                "excite"
            } else {
                "inhibit"
            };
            let row = a
                .row
                .as_ref()
                .map(|r| format!(" row {}", expr(r)))
                .unwrap_or_default();
            format!(
                "{k} {} at {}{row}",
                TEXT.pops(&a.targets),
                quantity(&a.rate)
            )
        })
        .collect();
    format!("command {}{size}: {};", c.name.name, acts.join(", "))
}

/// `motor m = count(pop, WINDOW) [* gain] [± offset] [clamp lo .. hi];`
fn motor_line(m: &Motor) -> String {
    let mut t = format!(
        "motor {} = count({}, {})",
        m.name.name,
        TEXT.pop_ref(&m.source),
        quantity(&m.window)
    );
    if let Some(g) = &m.gain {
        t.push_str(&format!(" * {}", number(g.value)));
    }
    if let Some(c) = &m.offset {
        let sign = if c.value < 0.0 { '-' } else { '+' };
        t.push_str(&format!(" {sign} {}", number(c.value.abs())));
    }
    if let Some((lo, hi)) = &m.clamp {
        t.push_str(&format!(
            " clamp {} .. {}",
            number(lo.value),
            number(hi.value)
        ));
    }
    t.push(';');
    t
}

fn rel_line(r: &RelationDecl, l: RelLine) -> Option<(crate::Span, String)> {
    Some(match l {
        RelLine::Input(k) => {
            let i = r.inputs.get(k)?;
            let m = i
                .map
                .as_ref()
                .map(|m| format!(" {}", map(m)))
                .unwrap_or_default();
            (
                i.span,
                format!(
                    "{} {}{m} {};",
                    i.role.as_str(),
                    TEXT.pop_ref(&i.source),
                    weight(&i.weight)
                ),
            )
        }
        RelLine::Readout(k) => match r.readouts.get(k)? {
            Readout::Preset {
                preset,
                plus,
                minus,
                weight: w,
                span,
            } => (
                *span,
                format!(
                    "readout {} -> {}, {} {};",
                    preset.as_str(),
                    out_decl(plus),
                    out_decl(minus),
                    weight(w)
                ),
            ),
            Readout::General {
                out,
                index: ix,
                weight: w,
                when,
                span,
            } => {
                let c = if when.is_empty() {
                    String::new()
                } else {
                    format!(" when {}", TEXT.conds(when))
                };
                (
                    *span,
                    format!("out {} = [{}] {}{c};", out_decl(out), expr(ix), weight(w)),
                )
            }
        },
        RelLine::Setting(k) => {
            let s = r.settings.get(k)?;
            (s.span(), setting(s))
        }
    })
}

fn wta_item(i: &WtaItem) -> String {
    match i {
        WtaItem::Pool { size, name, .. } => match name {
            Some(n) => format!("pool {} as {};", expr(size), n.name),
            None => format!("pool {};", expr(size)),
        },
        WtaItem::Lateral { weight: w, .. } => format!("lateral {};", weight(w)),
        WtaItem::Excite { weight: w, .. } => format!("excite {};", weight(w)),
        WtaItem::Inhibit { weight: w, .. } => format!("inhibit {};", weight(w)),
        WtaItem::SelfExcite { weight: w, .. } => format!("self {};", weight(w)),
        WtaItem::From {
            sources, weight: w, ..
        } => format!("from {} {};", TEXT.pops(sources), weight(w)),
        WtaItem::Setting(s) => setting(s),
    }
}
