//! Constant evaluation and the elaborated facts of a checked file ([`Resolved`]).
//!
//! The checker ([`crate::check`]) fills a [`Resolved`]: every constant's value and every
//! population's concrete size, in declaration order. The lowering in `snn-compiler` uses the
//! same evaluator ([`Resolved::eval`], [`Resolved::eval_index`], [`Resolved::pop_range`],
//! [`Resolved::holds`]) with index variables bound, so integer semantics live in one place:
//! `i64` arithmetic, overflow is an error, `/` truncates toward zero, division by zero is an
//! error, `min`/`max` take one or more arguments. Errors are boxed [`Diagnostic`]s (they are
//! large and rare).

use std::collections::BTreeMap;

use crate::ast::{
    CmpOp, Cond, Expr, ExprKind, Func, Index, Map, Pattern, PopRef, Preset, Range, Readout,
};
use crate::codes;
use crate::{Diagnostic, Span};

/// Default size of a WTA group's inhibitory pool when the source gives no `pool` line.
pub const DEFAULT_WTA_POOL: usize = 1;

/// Index of a declared population in [`Resolved::pops`] (declaration order, WTA pools included).
/// Not the compiler's IR population handle: the lowering adds populations the source does not
/// declare (e.g. a learning gate's inverter), so the two numberings differ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DeclaredPopId(pub u32);

/// What declared a population.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PopKind {
    /// `pop name[n]`.
    Plain,
    /// A relation's 2-D array (`rows * cols` neurons, row-major: neuron `i * cols + j`).
    RelationArray {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
    /// An output declared by a relation's read-out (`dplus[N]`).
    RelationOut {
        /// The relation's name.
        relation: String,
    },
    /// The members of a `wta` group. Its pool is the next population, of kind
    /// [`PopKind::WtaPool`].
    Wta {
        /// Size of the auxiliary inhibitory pool (explicit or [`DEFAULT_WTA_POOL`]).
        pool: usize,
    },
    /// The auxiliary inhibitory pool of a `wta` group, declared right after its members:
    /// named by `pool K as NAME;`, else `<group>.pool` (which no source name can spell).
    WtaPool {
        /// The group's (members') name.
        group: String,
    },
}

/// One population with its concrete size.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PopInfo {
    /// The name.
    pub name: String,
    /// Number of neurons.
    pub size: usize,
    /// What declared it.
    pub kind: PopKind,
    /// The declaring name in the source.
    pub span: Span,
}

/// Largest elaboration (index pairs of a `map`, cells of a read-out) the checker walks to
/// check indices: 2^24. Beyond it those per-index checks are skipped, so `snn check` on an
/// absurd size returns at once instead of looping for hours; such a network is far larger than
/// any chip and the compiler refuses it with a located error before elaborating it.
pub const MAX_ELABORATION: usize = 1 << 24;

/// The elaborated facts of a file: constant values and population sizes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Resolved {
    /// Every constant that evaluated, by name.
    pub consts: BTreeMap<String, i64>,
    /// Every population with a valid size, in declaration order.
    pub pops: Vec<PopInfo>,
    /// Name -> index into `pops`.
    pub by_name: BTreeMap<String, DeclaredPopId>,
}

/// The code and message of evaluation errors (`E03xx`).
fn err(code: codes::Code, msg: &str, span: Span, label: impl Into<String>) -> Box<Diagnostic> {
    Box::new(Diagnostic::error(code, msg, span, label))
}

impl Resolved {
    /// The population called `name`, if declared with a valid size.
    pub fn pop(&self, name: &str) -> Option<(DeclaredPopId, &PopInfo)> {
        let id = *self.by_name.get(name)?;
        self.pops.get(id.0 as usize).map(|p| (id, p))
    }

    /// Total neurons: every population, WTA pools included (saturating: sizes come from the
    /// source and may be as large as `i64::MAX` each).
    pub fn neuron_count(&self) -> usize {
        self.pops
            .iter()
            .map(|p| p.size)
            .fold(0, usize::saturating_add)
    }

    /// Evaluates an integer expression; `vars` binds index variables by name.
    pub fn eval(&self, e: &Expr, vars: &[(&str, i64)]) -> Result<i64, Box<Diagnostic>> {
        let overflow = || {
            err(
                codes::E0301,
                "arithmetic overflow",
                e.span,
                "result does not fit in 64 bits",
            )
        };
        match &e.kind {
            ExprKind::Int(v) => Ok(*v),
            ExprKind::Const(id) => self.consts.get(&id.name).copied().ok_or_else(|| {
                err(
                    codes::E0202,
                    &format!("unknown constant `{}`", id.name),
                    id.span,
                    "not defined",
                )
            }),
            ExprKind::Var(id) => vars
                .iter()
                .find(|(n, _)| *n == id.name)
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    err(
                        codes::E0202,
                        &format!("unbound index variable `{}`", id.name),
                        id.span,
                        "not bound here",
                    )
                }),
            ExprKind::Neg(x) => self.eval(x, vars)?.checked_neg().ok_or_else(overflow),
            ExprKind::Binary { op, lhs, rhs } => {
                let (a, b) = (self.eval(lhs, vars)?, self.eval(rhs, vars)?);
                use crate::ast::BinOp::*;
                match op {
                    Add => a.checked_add(b).ok_or_else(overflow),
                    Sub => a.checked_sub(b).ok_or_else(overflow),
                    Mul => a.checked_mul(b).ok_or_else(overflow),
                    Div if b == 0 => {
                        Err(err(codes::E0300, "division by zero", rhs.span, "this is 0"))
                    }
                    Div => a.checked_div(b).ok_or_else(overflow),
                }
            }
            ExprKind::Call { func, args } => {
                let mut acc: Option<i64> = None;
                for a in args {
                    let v = self.eval(a, vars)?;
                    acc = Some(match (acc, func) {
                        (None, _) => v,
                        (Some(x), Func::Min) => x.min(v),
                        (Some(x), Func::Max) => x.max(v),
                    });
                }
                acc.ok_or_else(|| {
                    err(
                        codes::E0305,
                        "min/max needs an argument",
                        e.span,
                        "no arguments",
                    )
                })
            }
        }
    }

    /// Evaluates a range against a population of `len` neurons (open bounds mean 0 and
    /// `len`) to a half-open `lo..hi` (`hi < lo` is returned as is; callers report it).
    pub fn eval_range(
        &self,
        r: &Range,
        len: usize,
        vars: &[(&str, i64)],
    ) -> Result<std::ops::Range<i64>, Box<Diagnostic>> {
        let lo = match &r.lo {
            Some(e) => self.eval(e, vars)?,
            None => 0,
        };
        let hi = match &r.hi {
            Some(e) => {
                let v = self.eval(e, vars)?;
                if r.inclusive {
                    v.checked_add(1).ok_or_else(|| {
                        err(codes::E0301, "arithmetic overflow", e.span, "too large")
                    })?
                } else {
                    v
                }
            }
            None => len as i64,
        };
        Ok(lo..hi)
    }

    /// Evaluates an index or range to a half-open range (a single index `k` is `k..k+1`).
    pub fn eval_index(
        &self,
        ix: &Index,
        len: usize,
        vars: &[(&str, i64)],
    ) -> Result<std::ops::Range<i64>, Box<Diagnostic>> {
        match ix {
            Index::One(e) => {
                let v = self.eval(e, vars)?;
                Ok(v..v.saturating_add(1))
            }
            Index::Range(r) => self.eval_range(r, len, vars),
        }
    }

    /// The neurons selected by a population reference, as a range of indices within the
    /// population (checked to be non-empty and inside it).
    pub fn pop_range(&self, p: &PopRef) -> Result<std::ops::Range<usize>, Box<Diagnostic>> {
        let (_, info) = self.pop(&p.name.name).ok_or_else(|| {
            err(
                codes::E0200,
                &format!("unknown population `{}`", p.name.name),
                p.name.span,
                "not declared",
            )
        })?;
        match &p.slice {
            None => Ok(0..info.size),
            Some(ix) => {
                let r = self.eval_index(ix, info.size, &[])?;
                check_within(r, info.size, ix.span(), &info.name)
            }
        }
    }

    /// True if every condition holds with `vars` bound.
    pub fn holds(&self, conds: &[Cond], vars: &[(&str, i64)]) -> Result<bool, Box<Diagnostic>> {
        for c in conds {
            let (a, b) = (self.eval(&c.lhs, vars)?, self.eval(&c.rhs, vars)?);
            let ok = match c.op {
                CmpOp::Lt => a < b,
                CmpOp::Le => a <= b,
                CmpOp::Gt => a > b,
                CmpOp::Ge => a >= b,
                CmpOp::Eq => a == b,
                CmpOp::Ne => a != b,
            };
            if !ok {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

/// One read-out synapse of a relation array.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadoutSynapse {
    /// The output population.
    pub out: String,
    /// The array neuron, row-major (`i * cols + j`).
    pub from: usize,
    /// The output neuron.
    pub to: usize,
}

impl Resolved {
    /// Every `(source, target)` pair of `map(v -> ...)` from `0..n_src` into `0..n_dst`
    /// (indices relative to the slices), in source order. Out-of-range targets are errors
    /// with a note naming the variable's value.
    pub fn map_pairs(
        &self,
        m: &Map,
        n_src: usize,
        n_dst: usize,
        dst: &str,
    ) -> Result<Vec<(usize, usize)>, Box<Diagnostic>> {
        let v = m.var.name.as_str();
        let mut out = Vec::new();
        for k in 0..n_src {
            let vars = [(v, k as i64)];
            let step = self.holds(&m.when, &vars).and_then(|on| {
                if !on {
                    return Ok(None);
                }
                let r = self.eval_index(&m.target, n_dst, &vars)?;
                check_within(r, n_dst, m.target.span(), dst).map(Some)
            });
            match step {
                Ok(Some(r)) => out.extend(r.map(|t| (k, t))),
                Ok(None) => {}
                Err(d) => return Err(Box::new(d.with_note(format!("for `{v}` = {k}")))),
            }
        }
        Ok(out)
    }

    /// Every `(source, target)` pair of a projection pattern between `n_src` and `n_dst`
    /// neurons (indices relative to the slices), sorted by source then target.
    pub fn pattern_pairs(
        &self,
        p: &Pattern,
        n_src: usize,
        n_dst: usize,
        dst: &str,
    ) -> Result<Vec<(usize, usize)>, Box<Diagnostic>> {
        let mut pairs = match p {
            Pattern::OneToOne(span) => {
                if n_src != n_dst {
                    return Err(err(
                        codes::E0320,
                        "size mismatch in a one-to-one projection",
                        *span,
                        format!("{n_src} source and {n_dst} target neurons"),
                    ));
                }
                (0..n_src).map(|k| (k, k)).collect()
            }
            Pattern::All(_) => (0..n_src)
                .flat_map(|s| (0..n_dst).map(move |t| (s, t)))
                .collect(),
            Pattern::Map(m) => self.map_pairs(m, n_src, n_dst, dst)?,
            Pattern::Pairs { pairs, .. } => {
                let mut out = Vec::new();
                for pair in pairs {
                    let from = self.eval(&pair.from, &[])?;
                    let from = check_within(
                        from..from.saturating_add(1),
                        n_src,
                        pair.from.span,
                        "the source",
                    )?;
                    let to = self.eval_index(&pair.to, n_dst, &[])?;
                    let to = check_within(to, n_dst, pair.to.span(), dst)?;
                    out.extend(to.map(|t| (from.start, t)));
                }
                out
            }
        };
        pairs.sort_unstable();
        pairs.dedup();
        Ok(pairs)
    }

    /// Every read-out synapse of a relation array of `rows x cols` neurons, in array order.
    pub fn readout_synapses(
        &self,
        r: &Readout,
        rows: usize,
        cols: usize,
    ) -> Result<Vec<ReadoutSynapse>, Box<Diagnostic>> {
        let mut out = Vec::new();
        let syn = |o: &str, from: usize, to: usize| ReadoutSynapse {
            out: o.to_string(),
            from,
            to,
        };
        for i in 0..rows {
            for j in 0..cols {
                let from = i * cols + j;
                match r {
                    Readout::Preset {
                        preset: Preset::Difference,
                        plus,
                        minus,
                        ..
                    } => {
                        if j >= i {
                            out.push(syn(&plus.name.name, from, j - i));
                        } else {
                            out.push(syn(&minus.name.name, from, i - j - 1));
                        }
                    }
                    Readout::Preset {
                        preset: Preset::Sum,
                        plus,
                        minus,
                        ..
                    } => {
                        out.push(syn(
                            &plus.name.name,
                            from,
                            (i + j).min(cols.saturating_sub(1)),
                        ));
                        out.push(syn(&minus.name.name, from, j.saturating_sub(i)));
                    }
                    Readout::General {
                        out: o,
                        index,
                        when,
                        ..
                    } => {
                        let vars = [("i", i as i64), ("j", j as i64)];
                        if !self.holds(when, &vars)? {
                            continue;
                        }
                        let n = self.pop(&o.name.name).map_or(0, |(_, p)| p.size);
                        let v = self.eval(index, &vars)?;
                        let t = check_within(v..v.saturating_add(1), n, index.span, &o.name.name)
                            .map_err(|d| {
                            Box::new(d.with_note(format!(
                                "for i = {i}, j = {j}; restrict it with `when`"
                            )))
                        })?;
                        out.push(syn(&o.name.name, from, t.start));
                    }
                }
            }
        }
        Ok(out)
    }
}

/// Checks that `r` is a non-empty sub-range of `0..len` of population `name`.
pub fn check_within(
    r: std::ops::Range<i64>,
    len: usize,
    span: Span,
    name: &str,
) -> Result<std::ops::Range<usize>, Box<Diagnostic>> {
    if r.end <= r.start {
        return Err(Box::new(
            Diagnostic::error(
                codes::E0311,
                "empty range",
                span,
                format!("selects no neuron ({}..{})", r.start, r.end),
            )
            .with_note("a range `a..b` needs a < b; `a..=b` needs a <= b"),
        ));
    }
    if r.start < 0 || r.end > len as i64 {
        let shown = if r.end - r.start == 1 {
            format!("index {}", r.start)
        } else {
            format!("indices {}..{}", r.start, r.end)
        };
        return Err(err(
            codes::E0310,
            "index out of range",
            span,
            format!("{shown} outside `{name}` (0..{len})"),
        ));
    }
    Ok(r.start as usize..r.end as usize)
}
