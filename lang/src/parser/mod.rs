//! Parsing: pest grammar (`grammar/snn.pest`) to the owned AST in [`crate::ast`].
//!
//! Steps: (1) a pre-scan rejects nesting deeper than [`MAX_DEPTH`] brackets before pest runs,
//! so no input can overflow the stack of the recursive-descent parser; (2) pest parses with
//! error detail on, and a failure becomes one [`Diagnostic`] at the *furthest* position pest
//! reached, listing what was expected in words (crates.md §1); (3) the pairs are lowered into
//! owned AST nodes, binding index variables (`map(v -> ...)`, `i`/`j` in `out`) as
//! [`ExprKind::Var`]; expression trees deeper than [`MAX_DEPTH`] are rejected the same way.
//! The conversion of pest errors into diagnostics is in `errors.rs`.

use pest::Parser;
use pest::iterators::Pair as PestPair;

use crate::ast::*;
use crate::codes;
use crate::{Diagnostic, Span};

/// Deepest bracket nesting / expression tree accepted (deeper input gets error `E0101`).
pub const MAX_DEPTH: usize = 64;

mod grammar {
    //! The pest-generated parser (private: no pest types leave this crate).
    #[derive(pest_derive::Parser)]
    #[grammar = "grammar/snn.pest"]
    pub(super) struct SnnParser;
}
use grammar::{Rule, SnnParser};

mod errors;
use errors::syntax_error;

type P<'i> = PestPair<'i, Rule>;
type R<T> = Result<T, Box<Diagnostic>>;

/// Parses a `.snn` source text into its syntax tree, or the syntax error (pest has no error
/// recovery, so the vector holds exactly one diagnostic).
pub fn parse(src: &str) -> Result<File, Vec<Diagnostic>> {
    parse_inner(src).map_err(|d| vec![*d])
}

fn parse_inner(src: &str) -> R<File> {
    prescan_depth(src)?;
    pest::set_error_detail(true);
    let mut pairs = SnnParser::parse(Rule::file, src).map_err(|e| syntax_error(src, e))?;
    // `file` always yields exactly one pair on success.
    let file = pairs.next().ok_or_else(|| internal(src.len()))?;
    let mut items = Vec::new();
    for p in file.into_inner() {
        if p.as_rule() == Rule::EOI {
            continue;
        }
        items.push(item(p)?);
    }
    Ok(File {
        items,
        comments: scan_comments(src),
        span: Span::new(0, src.len()),
    })
}

fn internal(at: usize) -> Box<Diagnostic> {
    Box::new(Diagnostic::error(
        codes::E0100,
        "internal parser error",
        Span::new(at, at),
        "here",
    ))
}

// ------------------------------------------------------------------ pre-scan

/// Rejects bracket nesting deeper than [`MAX_DEPTH`] and unterminated block comments.
fn prescan_depth(src: &str) -> R<()> {
    let b = src.as_bytes();
    let (mut k, mut depth) = (0usize, 0usize);
    while k < b.len() {
        match b[k] {
            b'/' if b.get(k + 1) == Some(&b'/') => {
                while k < b.len() && b[k] != b'\n' {
                    k += 1;
                }
            }
            b'/' if b.get(k + 1) == Some(&b'*') => {
                let open = k;
                k += 2;
                while k < b.len() && !(b[k] == b'*' && b.get(k + 1) == Some(&b'/')) {
                    k += 1;
                }
                if k >= b.len() {
                    return Err(Box::new(Diagnostic::error(
                        codes::E0104,
                        "unterminated block comment",
                        Span::new(open, open + 2),
                        "this `/*` has no matching `*/`",
                    )));
                }
                k += 1;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(too_deep(Span::new(k, k + 1)));
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        k += 1;
    }
    Ok(())
}

fn too_deep(span: Span) -> Box<Diagnostic> {
    Box::new(
        Diagnostic::error(
            codes::E0101,
            "expression nested too deeply",
            span,
            format!("nesting exceeds {MAX_DEPTH} levels here"),
        )
        .with_note("split the expression with `const` definitions"),
    )
}

/// Collects every comment (the grammar skips them; the formatter needs them back).
fn scan_comments(src: &str) -> Vec<Comment> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut k = 0usize;
    while k < b.len() {
        if b[k] == b'/' && b.get(k + 1) == Some(&b'/') {
            let s = k;
            while k < b.len() && b[k] != b'\n' {
                k += 1;
            }
            out.push(comment(src, s, k));
        } else if b[k] == b'/' && b.get(k + 1) == Some(&b'*') {
            let s = k;
            k += 2;
            while k < b.len() && !(b[k] == b'*' && b.get(k + 1) == Some(&b'/')) {
                k += 1;
            }
            k = (k + 2).min(b.len());
            out.push(comment(src, s, k));
        } else {
            k += 1;
        }
    }
    out
}

fn comment(src: &str, s: usize, e: usize) -> Comment {
    Comment {
        text: src.get(s..e).unwrap_or("").trim_end().to_string(),
        span: Span::new(s, e),
    }
}

// ------------------------------------------------------------------ pairs -> AST

fn sp(p: &P<'_>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

/// Children that carry meaning (keywords are dropped).
fn kids<'i>(p: P<'i>) -> Vec<P<'i>> {
    p.into_inner()
        .filter(|c| !is_keyword(c.as_rule()))
        .collect()
}

/// True for the keyword rules (`k_*`), which carry no information once parsed.
fn is_keyword(r: Rule) -> bool {
    matches!(
        r,
        Rule::k_const
            | Rule::k_params
            | Rule::k_pop
            | Rule::k_relation
            | Rule::k_wta
            | Rule::k_connect
            | Rule::k_plastic
            | Rule::k_sensor
            | Rule::k_command
            | Rule::k_motor
            | Rule::k_tonic
            | Rule::k_leak
            | Rule::k_at
            | Rule::k_on
            | Rule::k_rows
            | Rule::k_cols
            | Rule::k_release
            | Rule::k_readout
            | Rule::k_out
            | Rule::k_difference
            | Rule::k_sum
            | Rule::k_when
            | Rule::k_and
            | Rule::k_pool
            | Rule::k_excite
            | Rule::k_inhibit
            | Rule::k_lateral
            | Rule::k_as
            | Rule::k_self
            | Rule::k_from
            | Rule::k_all
            | Rule::k_one_to_one
            | Rule::k_map
            | Rule::k_pairs
            | Rule::k_init
            | Rule::k_low
            | Rule::k_high
            | Rule::k_gate
            | Rule::k_silent
            | Rule::k_active
            | Rule::k_always
            | Rule::k_bins
            | Rule::k_row
            | Rule::k_count
            | Rule::k_clamp
            | Rule::k_min
            | Rule::k_max
    )
}

fn ident(p: P<'_>) -> Ident {
    Ident {
        name: p.as_str().to_string(),
        span: sp(&p),
    }
}

/// Takes the next child, which the grammar guarantees to exist (an internal error at the end of
/// `at` otherwise).
fn next<'i>(it: &mut impl Iterator<Item = P<'i>>, at: Span) -> R<P<'i>> {
    it.next().ok_or_else(|| internal(at.end as usize))
}

/// The first child of `p`, which the grammar guarantees to exist.
fn first_child(p: P<'_>) -> R<P<'_>> {
    let span = sp(&p);
    next(&mut p.into_inner(), span)
}

/// `name size` then an optional `{ ... }` block whose children `each` converts: the common head
/// of `pop` and `wta`. Returns the items and whether the block was written.
fn name_size_block<T>(p: P<'_>, each: fn(P<'_>) -> R<T>) -> R<(Ident, Expr, Vec<T>, bool)> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let name = ident(next(&mut it, span)?);
    let size = expr(next(&mut it, span)?, &[])?;
    let mut items = Vec::new();
    let mut block = false;
    if let Some(b) = it.next() {
        block = true;
        for c in kids(b) {
            items.push(each(c)?);
        }
    }
    Ok((name, size, items, block))
}

/// `source -> target pattern`: the common head of `connect` and `plastic`.
fn projection_head<'i>(
    it: &mut impl Iterator<Item = P<'i>>,
    span: Span,
) -> R<(PopRef, PopRef, Pattern)> {
    let source = pop_ref(next(it, span)?)?;
    let target = pop_ref(next(it, span)?)?;
    let pattern = pattern(next(it, span)?)?;
    Ok((source, target, pattern))
}

fn item(p: P<'_>) -> R<Item> {
    Ok(match p.as_rule() {
        Rule::const_decl => Item::Const(const_decl(p)?),
        Rule::params_decl => Item::Params(params_decl(p)?),
        Rule::pop_decl => Item::Pop(pop_decl(p)?),
        Rule::relation_decl => Item::Relation(relation_decl(p)?),
        Rule::wta_decl => Item::Wta(wta_decl(p)?),
        Rule::connect_decl => Item::Connect(connect_decl(p)?),
        Rule::plastic_decl => Item::Plastic(plastic_decl(p)?),
        Rule::sensor_decl => Item::Sensor(sensor_decl(p)?),
        Rule::command_decl => Item::Command(command_decl(p)?),
        Rule::motor_decl => Item::Motor(motor_decl(p)?),
        _ => return Err(internal(sp(&p).start as usize)),
    })
}

fn const_decl(p: P<'_>) -> R<ConstDecl> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let name = ident(next(&mut it, span)?);
    let value = expr(next(&mut it, span)?, &[])?;
    Ok(ConstDecl { name, value, span })
}

fn params_decl(p: P<'_>) -> R<ParamsBlock> {
    let span = sp(&p);
    let mut params = Vec::new();
    for c in kids(p) {
        let pspan = sp(&c);
        let mut it = kids(c).into_iter();
        let name = ident(next(&mut it, pspan)?);
        let value = quantity(next(&mut it, pspan)?)?;
        params.push(Param {
            name,
            value,
            span: pspan,
        });
    }
    Ok(ParamsBlock { params, span })
}

fn pop_decl(p: P<'_>) -> R<PopDecl> {
    let span = sp(&p);
    let (name, size, settings, block) = name_size_block(p, setting)?;
    Ok(PopDecl {
        name,
        size,
        settings,
        block,
        span,
    })
}

fn setting(p: P<'_>) -> R<Setting> {
    let span = sp(&p);
    let rule = p.as_rule();
    let mut it = kids(p).into_iter();
    Ok(match rule {
        Rule::tonic_set => {
            let rate = quantity(next(&mut it, span)?)?;
            let (mut on, mut row) = (None, None);
            for c in it {
                match c.as_rule() {
                    Rule::index => on = Some(index(c, &[])?),
                    _ => row = Some(expr(c, &[])?),
                }
            }
            Setting::Tonic {
                rate,
                on,
                row,
                span,
            }
        }
        Rule::leak_set => Setting::Leak {
            which: ident(next(&mut it, span)?),
            span,
        },
        Rule::pins_set => Setting::Pins {
            range: range(next(&mut it, span)?, &[])?,
            span,
        },
        _ => return Err(internal(span.start as usize)),
    })
}

fn relation_decl(p: P<'_>) -> R<RelationDecl> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let name = ident(next(&mut it, span)?);
    let rows = expr(next(&mut it, span)?, &[])?;
    let cols = expr(next(&mut it, span)?, &[])?;
    let (mut inputs, mut readouts, mut settings, mut order) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for c in it {
        match c.as_rule() {
            Rule::rel_rows | Rule::rel_cols | Rule::rel_release => {
                order.push(RelLine::Input(inputs.len()));
                inputs.push(rel_input(c)?);
            }
            Rule::rel_readout | Rule::rel_out => {
                order.push(RelLine::Readout(readouts.len()));
                readouts.push(readout(c)?);
            }
            _ => {
                order.push(RelLine::Setting(settings.len()));
                settings.push(setting(c)?);
            }
        }
    }
    Ok(RelationDecl {
        name,
        rows,
        cols,
        inputs,
        readouts,
        settings,
        order,
        span,
    })
}

fn rel_input(p: P<'_>) -> R<RelInput> {
    let span = sp(&p);
    let role = match p.as_rule() {
        Rule::rel_rows => InputRole::Rows,
        Rule::rel_cols => InputRole::Cols,
        _ => InputRole::Release,
    };
    let mut it = kids(p).into_iter().peekable();
    let source = pop_ref(next(&mut it, span)?)?;
    let map = match it.peek() {
        Some(c) if c.as_rule() == Rule::map_pat => it.next().map(map_pat).transpose()?,
        _ => None,
    };
    let weight = weight(next(&mut it, span)?);
    Ok(RelInput {
        role,
        source,
        map,
        weight,
        span,
    })
}

const IJ: &[&str] = &["i", "j"];

fn readout(p: P<'_>) -> R<Readout> {
    let span = sp(&p);
    let rule = p.as_rule();
    let mut it = kids(p).into_iter();
    if rule == Rule::rel_readout {
        let pre = next(&mut it, span)?;
        let preset = if pre.as_str() == "sum" {
            Preset::Sum
        } else {
            Preset::Difference
        };
        let plus = out_decl(next(&mut it, span)?)?;
        let minus = out_decl(next(&mut it, span)?)?;
        let weight = weight(next(&mut it, span)?);
        return Ok(Readout::Preset {
            preset,
            plus,
            minus,
            weight,
            span,
        });
    }
    let out = out_decl(next(&mut it, span)?)?;
    let index = expr(next(&mut it, span)?, IJ)?;
    let weight = weight(next(&mut it, span)?);
    let when = match it.next() {
        Some(c) => conds(c, IJ)?,
        None => Vec::new(),
    };
    Ok(Readout::General {
        out,
        index,
        weight,
        when,
        span,
    })
}

fn out_decl(p: P<'_>) -> R<OutDecl> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let name = ident(next(&mut it, span)?);
    let size = expr(next(&mut it, span)?, &[])?;
    Ok(OutDecl { name, size, span })
}

fn wta_decl(p: P<'_>) -> R<WtaDecl> {
    let span = sp(&p);
    let (name, size, items, block) = name_size_block(p, wta_item)?;
    Ok(WtaDecl {
        name,
        size,
        items,
        block,
        span,
    })
}

fn wta_item(p: P<'_>) -> R<WtaItem> {
    let span = sp(&p);
    let rule = p.as_rule();
    if matches!(rule, Rule::tonic_set | Rule::leak_set | Rule::pins_set) {
        return Ok(WtaItem::Setting(setting(p)?));
    }
    let mut cs = kids(p);
    if rule == Rule::wta_pool {
        // `pool K;` or `pool K as NAME;`: the size first, then the optional name.
        let mut it = cs.into_iter();
        let size = expr(next(&mut it, span)?, &[])?;
        let name = it.next().map(ident);
        return Ok(WtaItem::Pool { size, name, span });
    }
    let last = next(&mut cs.pop().into_iter(), span)?;
    Ok(match rule {
        Rule::wta_excite => WtaItem::Excite {
            weight: weight(last),
            span,
        },
        Rule::wta_inhibit => WtaItem::Inhibit {
            weight: weight(last),
            span,
        },
        Rule::wta_lateral => WtaItem::Lateral {
            weight: weight(last),
            span,
        },
        Rule::wta_self => WtaItem::SelfExcite {
            weight: weight(last),
            span,
        },
        _ => WtaItem::From {
            sources: cs.into_iter().map(pop_ref).collect::<R<_>>()?,
            weight: weight(last),
            span,
        },
    })
}

fn pattern(p: P<'_>) -> R<Pattern> {
    let span = sp(&p);
    let inner = first_child(p)?;
    Ok(match inner.as_rule() {
        Rule::one_pat => Pattern::OneToOne(span),
        Rule::all_pat => Pattern::All(span),
        Rule::map_pat => Pattern::Map(map_pat(inner)?),
        _ => {
            let mut pairs = Vec::new();
            for c in kids(inner) {
                let pspan = sp(&c);
                let mut it = kids(c).into_iter();
                let from = expr(next(&mut it, pspan)?, &[])?;
                let to = index(next(&mut it, pspan)?, &[])?;
                pairs.push(Pair {
                    from,
                    to,
                    span: pspan,
                });
            }
            Pattern::Pairs { pairs, span }
        }
    })
}

fn map_pat(p: P<'_>) -> R<Map> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let var = ident(next(&mut it, span)?);
    let vars = [var.name.as_str()];
    let target = index(next(&mut it, span)?, &vars)?;
    let when = match it.next() {
        Some(c) => conds(c, &vars)?,
        None => Vec::new(),
    };
    Ok(Map {
        var,
        target,
        when,
        span,
    })
}

fn connect_decl(p: P<'_>) -> R<Connect> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let (source, target, pattern) = projection_head(&mut it, span)?;
    let weight = weight(next(&mut it, span)?);
    Ok(Connect {
        source,
        target,
        pattern,
        weight,
        span,
    })
}

fn plastic_decl(p: P<'_>) -> R<Plastic> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let (source, target, pattern) = projection_head(&mut it, span)?;
    let (mut w, mut init, mut g) = (None, None, None);
    for c in it {
        match c.as_rule() {
            Rule::weight => w = Some(weight(c)),
            Rule::init => {
                let s = sp(&c);
                let state = if c.as_str().trim_end().ends_with("high") {
                    InitState::High
                } else {
                    InitState::Low
                };
                init = Some((state, s));
            }
            _ => g = Some(gate(c)?),
        }
    }
    Ok(Plastic {
        source,
        target,
        pattern,
        weight: w,
        init,
        gate: g,
        span,
    })
}

fn gate(p: P<'_>) -> R<Gate> {
    let span = sp(&p);
    let inner = next(
        &mut p.into_inner().filter(|c| c.as_rule() != Rule::k_gate),
        span,
    )?;
    let rule = inner.as_rule();
    if rule == Rule::gate_always {
        return Ok(Gate::Always(span));
    }
    let mut pops = Vec::new();
    let mut w = None;
    for c in kids(inner) {
        if c.as_rule() == Rule::weight {
            w = Some(weight(c));
        } else {
            pops.push(pop_ref(c)?);
        }
    }
    let make = if rule == Rule::gate_silent {
        |pops, weight, span| Gate::Silent { pops, weight, span }
    } else {
        |pops, weight, span| Gate::Active { pops, weight, span }
    };
    Ok(make(pops, w, span))
}

fn sensor_decl(p: P<'_>) -> R<Sensor> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let mut nx = || next(&mut it, span);
    let name = ident(nx()?);
    let channel = ident(nx()?);
    let b = nx()?;
    let bspan = sp(&b);
    let mut bi = kids(b).into_iter();
    let bins = Bins {
        count: expr(next(&mut bi, bspan)?, &[])?,
        lo: number(next(&mut bi, bspan)?),
        hi: number(next(&mut bi, bspan)?),
        span: bspan,
    };
    let mut target = None;
    let mut c = nx()?;
    if c.as_rule() == Rule::pop_ref {
        target = Some(pop_ref(c)?);
        c = nx()?;
    }
    let rate = quantity(c)?;
    let row = match it.next() {
        Some(r) => Some(expr(r, &[])?),
        None => None,
    };
    Ok(Sensor {
        name,
        channel,
        bins,
        target,
        rate,
        row,
        span,
    })
}

fn command_decl(p: P<'_>) -> R<Command> {
    let span = sp(&p);
    let mut it = kids(p).into_iter().peekable();
    let name = ident(next(&mut it, span)?);
    let size = match it.peek() {
        Some(c) if c.as_rule() == Rule::expr => it.next().map(|c| expr(c, &[])).transpose()?,
        _ => None,
    };
    let mut actions = Vec::new();
    for a in it {
        let aspan = sp(&a);
        let mut cs = kids(a);
        let row = match cs.last() {
            Some(c) if c.as_rule() == Rule::expr => cs.pop().map(|c| expr(c, &[])).transpose()?,
            _ => None,
        };
        let rate = quantity(next(&mut cs.pop().into_iter(), aspan)?)?;
        let mut ci = cs.into_iter();
        let kind = if next(&mut ci, aspan)?.as_str() == "excite" {
            ActionKind::Excite
        } else {
            ActionKind::Inhibit
        };
        let targets = ci.map(pop_ref).collect::<R<_>>()?;
        actions.push(Action {
            kind,
            targets,
            rate,
            row,
            span: aspan,
        });
    }
    Ok(Command {
        name,
        size,
        actions,
        span,
    })
}

fn motor_decl(p: P<'_>) -> R<Motor> {
    let span = sp(&p);
    let mut it = kids(p).into_iter();
    let name = ident(next(&mut it, span)?);
    let source = pop_ref(next(&mut it, span)?)?;
    let window = quantity(next(&mut it, span)?)?;
    let (mut gain, mut offset, mut clamp) = (None, None, None);
    for c in it {
        if c.as_rule() == Rule::gain {
            gain = c.into_inner().next().map(number);
        } else if c.as_rule() == Rule::offset {
            let ospan = sp(&c);
            let mut parts = c.into_inner();
            let neg = parts.next().is_some_and(|s| s.as_str() == "-");
            offset = parts.next().map(number).map(|n| Number {
                value: if neg { -n.value } else { n.value },
                span: ospan,
            });
        } else {
            let mut ns = c.into_inner().filter(|x| x.as_rule() == Rule::number);
            if let (Some(a), Some(b)) = (ns.next(), ns.next()) {
                clamp = Some((number(a), number(b)));
            }
        }
    }
    Ok(Motor {
        name,
        source,
        window,
        gain,
        offset,
        clamp,
        span,
    })
}

// ------------------------------------------------------------------ leaves

fn number(p: P<'_>) -> Number {
    Number {
        // The grammar only admits `-?digits(.digits)?`, which always parses.
        value: p.as_str().parse().unwrap_or(0.0),
        span: sp(&p),
    }
}

fn quantity(p: P<'_>) -> R<Quantity> {
    let span = sp(&p);
    let mut it = p.into_inner();
    let value = number(next(&mut it, span)?).value;
    let unit = it.next().map(|u| UnitLit {
        unit: Unit::from_text(u.as_str()),
        span: sp(&u),
    });
    Ok(Quantity { value, unit, span })
}

fn weight(p: P<'_>) -> Weight {
    let text = p.as_str();
    let signed = text.starts_with('+') || text.starts_with('-');
    let kind = if text.contains('.') {
        WeightKind::Real(text.parse().unwrap_or(0.0))
    } else {
        let digits = text.trim_start_matches(['+', '-']);
        let mag: i64 = digits.parse().unwrap_or(i64::MAX);
        let mag = mag.min(i64::from(i8::MAX)) as i8;
        WeightKind::Level(if text.starts_with('-') { -mag } else { mag })
    };
    Weight {
        kind,
        signed,
        span: sp(&p),
    }
}

fn pop_ref(p: P<'_>) -> R<PopRef> {
    let span = sp(&p);
    let mut it = p.into_inner();
    let name = ident(next(&mut it, span)?);
    let slice = it.next().map(|c| index(c, &[])).transpose()?;
    Ok(PopRef { name, slice, span })
}

fn index(p: P<'_>, vars: &[&str]) -> R<Index> {
    let inner = first_child(p)?;
    Ok(match inner.as_rule() {
        Rule::range => Index::Range(range(inner, vars)?),
        _ => Index::One(expr(inner, vars)?),
    })
}

fn range(p: P<'_>, vars: &[&str]) -> R<Range> {
    let span = sp(&p);
    let (mut lo, mut hi, mut inclusive) = (None, None, false);
    for c in p.into_inner() {
        match c.as_rule() {
            Rule::range_lo => lo = c.into_inner().next().map(|e| expr(e, vars)).transpose()?,
            Rule::range_hi => hi = c.into_inner().next().map(|e| expr(e, vars)).transpose()?,
            _ => inclusive = c.as_str() == "..=",
        }
    }
    Ok(Range {
        lo,
        hi,
        inclusive,
        span,
    })
}

fn conds(p: P<'_>, vars: &[&str]) -> R<Vec<Cond>> {
    let mut out = Vec::new();
    for c in kids(p) {
        let span = sp(&c);
        let mut it = c.into_inner();
        let mut nx = || next(&mut it, span);
        let lhs = expr(nx()?, vars)?;
        let op = match nx()?.as_str() {
            "<" => CmpOp::Lt,
            "<=" => CmpOp::Le,
            ">" => CmpOp::Gt,
            ">=" => CmpOp::Ge,
            "==" => CmpOp::Eq,
            _ => CmpOp::Ne,
        };
        let rhs = expr(nx()?, vars)?;
        out.push(Cond { lhs, op, rhs, span });
    }
    Ok(out)
}

// ------------------------------------------------------------------ expressions

fn depth(e: &Expr) -> usize {
    match &e.kind {
        ExprKind::Int(_) | ExprKind::Const(_) | ExprKind::Var(_) => 1,
        ExprKind::Neg(x) => 1 + depth(x),
        ExprKind::Binary { lhs, rhs, .. } => 1 + depth(lhs).max(depth(rhs)),
        ExprKind::Call { args, .. } => 1 + args.iter().map(depth).max().unwrap_or(0),
    }
}

/// Builds `lhs op rhs`, refusing trees deeper than [`MAX_DEPTH`] (long operator chains).
fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> R<Expr> {
    let span = lhs.span.join(rhs.span);
    let e = Expr {
        kind: ExprKind::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        },
        span,
    };
    shallow(e)
}

/// Passes `e` on unless its tree is deeper than [`MAX_DEPTH`].
fn shallow(e: Expr) -> R<Expr> {
    if depth(&e) > MAX_DEPTH {
        return Err(too_deep(e.span));
    }
    Ok(e)
}

fn expr(p: P<'_>, vars: &[&str]) -> R<Expr> {
    let op = |s: &str| if s == "+" { BinOp::Add } else { BinOp::Sub };
    left_chain(p, vars, term, op)
}

fn term(p: P<'_>, vars: &[&str]) -> R<Expr> {
    let op = |s: &str| if s == "*" { BinOp::Mul } else { BinOp::Div };
    left_chain(p, vars, unary, op)
}

/// `operand (op operand)*`, folded to the left: one precedence level of the grammar.
fn left_chain(
    p: P<'_>,
    vars: &[&str],
    operand: fn(P<'_>, &[&str]) -> R<Expr>,
    op_of: fn(&str) -> BinOp,
) -> R<Expr> {
    let mut it = p.into_inner();
    let first = it.next().ok_or_else(|| internal(0))?;
    let mut acc = operand(first, vars)?;
    while let (Some(op), Some(rhs)) = (it.next(), it.next()) {
        acc = binary(op_of(op.as_str()), acc, operand(rhs, vars)?)?;
    }
    Ok(acc)
}

fn unary(p: P<'_>, vars: &[&str]) -> R<Expr> {
    let mut negs = Vec::new();
    let mut atom = None;
    for c in p.into_inner() {
        if c.as_rule() == Rule::neg {
            negs.push(sp(&c));
        } else {
            atom = Some(c);
        }
    }
    let atom = atom.ok_or_else(|| internal(0))?;
    let mut e = primary(atom, vars)?;
    for s in negs.into_iter().rev() {
        let span = s.join(e.span);
        e = shallow(Expr {
            kind: ExprKind::Neg(Box::new(e)),
            span,
        })?;
    }
    Ok(e)
}

fn primary(p: P<'_>, vars: &[&str]) -> R<Expr> {
    let span = sp(&p);
    Ok(match p.as_rule() {
        Rule::int => match p.as_str().parse::<i64>() {
            Ok(v) => Expr {
                kind: ExprKind::Int(v),
                span,
            },
            Err(_) => {
                return Err(Box::new(Diagnostic::error(
                    codes::E0102,
                    "integer literal too large",
                    span,
                    "does not fit in 64 bits",
                )));
            }
        },
        Rule::name => {
            let id = ident(first_child(p)?);
            let kind = if vars.contains(&id.name.as_str()) {
                ExprKind::Var(id)
            } else {
                ExprKind::Const(id)
            };
            Expr { kind, span }
        }
        Rule::call => {
            let mut it = p.into_inner();
            let f = next(&mut it, span)?;
            let func = if f.as_str() == "min" {
                Func::Min
            } else {
                Func::Max
            };
            let args = it.map(|a| expr(a, vars)).collect::<R<Vec<_>>>()?;
            shallow(Expr {
                kind: ExprKind::Call { func, args },
                span,
            })?
        }
        // Parenthesised expression: the grouping is in the tree, no node of its own.
        Rule::expr => expr(p, vars)?,
        _ => return Err(internal(span.start as usize)),
    })
}
