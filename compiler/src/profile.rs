//! The measured mismatch profile of one chip: the firing rate of every physical neuron under a
//! fixed protocol, plus hot (fires without input) and dead flags. Placement reads it to give each
//! population neurons of similar rate. The TOML format is documented in `docs/placement.md`:
//!
//! ```toml
//! format = 1
//! chip = "rolls-0042"
//! neurons = [                      # one entry per physical neuron, any order
//!   { id = 0, rate_hz = 94.7 },
//!   { id = 1, rate_hz = 0.0, dead = true },
//!   { id = 2, rate_hz = 143.1, hot = true },
//! ]
//!
//! [protocol]
//! input_rate_hz = 200.0            # rate of the test stimulus
//! synapse = "virtual-exc-3"        # which synapse it was delivered on
//! duration_s = 2.0                 # measurement window per neuron
//! bias_hash = "<64 hex digits>"    # blake3 of the bias set used
//! ```
//!
//! Loading reports every problem at once with its byte span in the TOML text (syntax errors,
//! unknown or missing keys, wrong types, non-finite, negative or impossibly high rates, a synapse
//! that is not a virtual excitatory row, all usable rates 0 Hz, duplicate or missing ids, and, with
//! [`MismatchProfile::from_toml_for`], an entry count or a synapse row the target does not have).
//! [`MismatchProfile::to_toml`] writes the canonical form, which loads back to an equal profile.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use snn_lang::codes;
use snn_lang::{Diagnostic, Span};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::target::{Target, TargetSpec};

/// The only format version this compiler reads and writes.
pub const FORMAT_VERSION: i64 = 1;

/// Highest rate a profile may record, Hz: one spike per microsecond, the resolution of the
/// chip's event times (a rate above it cannot have been measured).
pub const MAX_RATE_HZ: f64 = 1e6;

/// Longest measurement window per neuron, s.
pub const MAX_DURATION_S: f64 = 1e9;

/// A number for a message: plain when short, else in exponent form (`1e300`, not 301 digits).
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// How the rates were measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Protocol {
    /// Rate of the test stimulus, Hz.
    pub input_rate_hz: f64,
    /// The synapse the stimulus was delivered on (back-end name, e.g. `virtual-exc-3`).
    pub synapse: String,
    /// Measurement duration per neuron, s.
    pub duration_s: f64,
    /// blake3 hash (64 lower-case hex digits) of the bias set used during the measurement.
    pub bias_hash: String,
}

/// The measurement of one physical neuron.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeuronProfile {
    /// Measured rate, Hz (finite, ≥ 0).
    pub rate_hz: f64,
    /// Fires without input.
    pub hot: bool,
    /// Does not fire with input.
    pub dead: bool,
}

impl NeuronProfile {
    /// Neither hot nor dead: placement may use it.
    pub fn usable(&self) -> bool {
        !self.hot && !self.dead
    }
}

/// The measured profile of one chip.
#[derive(Clone, Debug, PartialEq)]
pub struct MismatchProfile {
    /// Identifier of the measured chip.
    pub chip: String,
    /// The measurement protocol.
    pub protocol: Protocol,
    /// One entry per physical neuron, indexed by physical id.
    pub neurons: Vec<NeuronProfile>,
}

fn err(
    code: codes::Code,
    msg: impl Into<String>,
    span: std::ops::Range<usize>,
    label: &str,
) -> Diagnostic {
    Diagnostic::error(code, msg, Span::new(span.start, span.end), label)
}

/// Parses a TOML float or integer (`inf`, `nan` and `_` separators included).
fn number(v: &Spanned<DeValue<'_>>) -> Option<f64> {
    match v.get_ref() {
        DeValue::Float(f) => {
            let s = f.as_str().replace('_', "");
            match s.trim_start_matches('+') {
                "inf" => Some(f64::INFINITY),
                "-inf" => Some(f64::NEG_INFINITY),
                "nan" | "-nan" => Some(f64::NAN),
                t => t.parse().ok(),
            }
        }
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
            .ok()
            .map(|x| x as f64),
        _ => None,
    }
}

/// Collects typed fields of one TOML table, reporting unknown, missing and mistyped keys.
struct Fields<'a, 'i> {
    table: &'a DeTable<'i>,
    span: std::ops::Range<usize>,
    what: &'static str,
    errs: &'a mut Vec<Diagnostic>,
}

impl<'a, 'i> Fields<'a, 'i> {
    fn check_keys(&mut self, known: &[&str]) {
        for (k, _) in self.table.iter() {
            if !known.contains(&k.get_ref().as_ref()) {
                self.errs.push(
                    err(
                        codes::E1051,
                        format!("unknown key `{}` in {}", k.get_ref(), self.what),
                        k.span(),
                        "unknown key",
                    )
                    .with_note(format!("expected one of: {}", known.join(", "))),
                );
                if self.what == "[protocol]" && k.get_ref() == "neurons" {
                    // The classic TOML slip: keys after a header belong to that table.
                    if let Some(d) = self.errs.last_mut() {
                        d.notes.push("keys after `[protocol]` belong to it: put `neurons = [...]` above the header".into());
                    }
                }
            }
        }
    }

    fn get(&mut self, key: &str, required: bool) -> Option<&'a Spanned<DeValue<'i>>> {
        let v = self.table.get(key);
        if v.is_none() && required {
            self.errs.push(err(
                codes::E1052,
                format!("missing key `{key}` in {}", self.what),
                self.span.clone(),
                "in this table",
            ));
        }
        v
    }

    fn wrong_type(&mut self, key: &str, v: &Spanned<DeValue<'_>>, want: &str) {
        self.errs.push(err(
            codes::E1053,
            format!("`{key}` must be {want}, found {}", v.get_ref().type_str()),
            v.span(),
            "wrong type",
        ));
    }

    fn string(&mut self, key: &str) -> Option<String> {
        let v = self.get(key, true)?;
        match v.get_ref().as_str() {
            Some(s) => Some(s.to_owned()),
            None => {
                self.wrong_type(key, v, "a string");
                None
            }
        }
    }

    /// A finite number ≥ 0 (`positive`: > 0) and at most `max` (`unit` names it in messages).
    fn rate(&mut self, key: &str, positive: bool, max: f64, unit: &str) -> Option<f64> {
        let v = self.get(key, true)?;
        let Some(x) = number(v) else {
            self.wrong_type(key, v, "a number");
            return None;
        };
        if !x.is_finite() || x < 0.0 || (positive && x == 0.0) || x > max {
            let want = if positive { "positive" } else { "non-negative" };
            self.errs.push(err(
                codes::E1054,
                format!(
                    "`{key}` must be finite, {want} and at most {max:e} {unit}, found {}",
                    short(x)
                ),
                v.span(),
                "invalid value",
            ));
            return None;
        }
        Some(x)
    }

    fn flag(&mut self, key: &str) -> bool {
        let Some(v) = self.get(key, false) else {
            return false;
        };
        match v.get_ref().as_bool() {
            Some(b) => b,
            None => {
                self.wrong_type(key, v, "a boolean");
                false
            }
        }
    }
}

impl MismatchProfile {
    /// Loads a profile, reporting every problem with its span in `src`.
    pub fn from_toml(src: &str) -> Result<Self, Vec<Diagnostic>> {
        Self::load(src, None)
    }

    /// Loads a profile for `target`: also checks that it has exactly one entry per neuron.
    pub fn from_toml_for(src: &str, target: &dyn Target) -> Result<Self, Vec<Diagnostic>> {
        Self::load(src, Some(target.spec()))
    }

    fn load(src: &str, target: Option<&TargetSpec>) -> Result<Self, Vec<Diagnostic>> {
        let (doc, syntax) = DeTable::parse_recoverable(src);
        let mut errs: Vec<Diagnostic> = syntax
            .iter()
            .map(|e| {
                let span = e.span().unwrap_or(0..0);
                err(
                    codes::E1050,
                    format!("TOML syntax: {}", e.message().trim()),
                    span,
                    "here",
                )
            })
            .collect();
        if !errs.is_empty() {
            // Recovered trees after a syntax error give misleading follow-up errors.
            return Err(errs);
        }
        let root_span = doc.span();
        let root = doc.get_ref();
        let mut f = Fields {
            table: root,
            span: root_span.clone(),
            what: "the profile",
            errs: &mut errs,
        };
        f.check_keys(&["format", "chip", "protocol", "neurons"]);
        if let Some(v) = f.get("format", true) {
            let ok = matches!(v.get_ref(), DeValue::Integer(i) if i.as_str() == FORMAT_VERSION.to_string());
            if !ok {
                f.errs.push(err(
                    codes::E1055,
                    format!(
                        "unsupported profile format, this compiler reads format = {FORMAT_VERSION}"
                    ),
                    v.span(),
                    "format version",
                ));
            }
        }
        let chip = f.string("chip");
        let protocol = match f.get("protocol", true) {
            Some(v) => match v.get_ref().as_table() {
                Some(t) => protocol(t, v.span(), target, &mut *f.errs),
                None => {
                    f.wrong_type("protocol", v, "a table");
                    None
                }
            },
            None => None,
        };
        let mut f = Fields {
            table: root,
            span: root_span.clone(),
            what: "the profile",
            errs: &mut errs,
        };
        let neurons = match f.get("neurons", true) {
            Some(v) => match v.get_ref().as_array() {
                Some(a) => neurons(
                    a,
                    v.span(),
                    target.map(|t| (t.neurons, t.name.as_str())),
                    &mut *f.errs,
                ),
                None => {
                    f.wrong_type("neurons", v, "an array of tables");
                    None
                }
            },
            None => None,
        };
        match (chip, protocol, neurons, errs.is_empty()) {
            (Some(chip), Some(protocol), Some(neurons), true) => Ok(MismatchProfile {
                chip,
                protocol,
                neurons,
            }),
            _ => Err(errs),
        }
    }

    /// The canonical TOML text (deterministic; `from_toml` loads it back to an equal profile).
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        s.push_str("# snn mismatch profile (format documented in docs/placement.md)\n");
        s.push_str(&format!(
            "format = {FORMAT_VERSION}\nchip = {}\n",
            quote(&self.chip)
        ));
        s.push_str("neurons = [\n");
        for (i, n) in self.neurons.iter().enumerate() {
            s.push_str(&format!("  {{ id = {i}, rate_hz = {}", float(n.rate_hz)));
            if n.hot {
                s.push_str(", hot = true");
            }
            if n.dead {
                s.push_str(", dead = true");
            }
            s.push_str(" },\n");
        }
        s.push_str("]\n");
        let p = &self.protocol;
        s.push_str(&format!(
            "\n[protocol]\ninput_rate_hz = {}\nsynapse = {}\nduration_s = {}\nbias_hash = {}\n",
            float(p.input_rate_hz),
            quote(&p.synapse),
            float(p.duration_s),
            quote(&p.bias_hash)
        ));
        s
    }

    /// An ideal chip: every neuron fires at `rate_hz`, none flagged.
    pub fn ideal(chip: impl Into<String>, neurons: u32, rate_hz: f64) -> Self {
        MismatchProfile {
            chip: chip.into(),
            protocol: Protocol::default_test(),
            neurons: vec![
                NeuronProfile {
                    rate_hz,
                    hot: false,
                    dead: false
                };
                neurons as usize
            ],
        }
    }

    /// A measured-looking synthetic chip: rates `mean_hz · (1 + sigma_rel · z)` with `z`
    /// standard normal (clamped at 0), `hot` neurons flagged hot (rate × 1.8 + 40 Hz) and `dead`
    /// ones at 0 Hz, all drawn from `ChaCha8Rng::seed_from_u64(seed)`. Deterministic.
    pub fn synthetic(
        chip: impl Into<String>,
        neurons: u32,
        mean_hz: f64,
        sigma_rel: f64,
        hot: u32,
        dead: u32,
        seed: u64,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Self::ideal(chip, neurons, mean_hz);
        for n in &mut out.neurons {
            // Round to 0.01 Hz: what a 100 s-equivalent count gives, and short TOML.
            n.rate_hz =
                ((mean_hz * (1.0 + sigma_rel * gauss(&mut rng))).max(0.0) * 100.0).round() / 100.0;
        }
        let mut flag = |count: u32, hot: bool, rng: &mut ChaCha8Rng| {
            let unflagged = out.neurons.iter().filter(|n| n.usable()).count() as u32;
            // Never ask for more than the unflagged neurons left, or the draw loop never ends.
            let mut left = count.min(unflagged);
            while left > 0 {
                let i = (rng.next_u64() % u64::from(neurons)) as usize;
                let n = &mut out.neurons[i];
                if n.hot || n.dead {
                    continue;
                }
                if hot {
                    n.hot = true;
                    n.rate_hz = (n.rate_hz * 1.8 + 40.0).round();
                } else {
                    n.dead = true;
                    n.rate_hz = 0.0;
                }
                left -= 1;
            }
        };
        flag(hot, true, &mut rng);
        flag(dead, false, &mut rng);
        out
    }
}

impl Protocol {
    /// The protocol recorded in synthetic profiles: 200 Hz on a virtual excitatory synapse for
    /// 2 s, bias hash of the empty bias set.
    pub fn default_test() -> Self {
        Protocol {
            input_rate_hz: 200.0,
            synapse: "virtual-exc-3".into(),
            duration_s: 2.0,
            bias_hash: blake3::hash(b"").to_hex().to_string(),
        }
    }
}

/// A standard normal deviate (Box–Muller over two 53-bit uniforms; portable, no libm variance
/// beyond `ln`/`cos`).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u = |rng: &mut ChaCha8Rng| ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

fn quote(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

/// Shortest round-tripping decimal, always with a `.` so TOML reads a float.
fn float(x: f64) -> String {
    let s = format!("{x}");
    if x.is_finite() && !s.contains(['.', 'e', 'E']) {
        format!("{s}.0")
    } else if x.is_nan() {
        "nan".into()
    } else {
        s
    }
}

fn protocol(
    t: &DeTable<'_>,
    span: std::ops::Range<usize>,
    target: Option<&TargetSpec>,
    errs: &mut Vec<Diagnostic>,
) -> Option<Protocol> {
    let mut f = Fields {
        table: t,
        span,
        what: "[protocol]",
        errs,
    };
    f.check_keys(&["input_rate_hz", "synapse", "duration_s", "bias_hash"]);
    let input_rate_hz = f.rate("input_rate_hz", true, MAX_RATE_HZ, "Hz");
    let synapse = f.string("synapse");
    let duration_s = f.rate("duration_s", true, MAX_DURATION_S, "s");
    let bias_hash = f.string("bias_hash");
    if let (Some(name), Some(v)) = (&synapse, t.get("synapse")) {
        // The test input goes to a virtual (external-input) excitatory row: an inhibitory or
        // unknown synapse cannot make a neuron fire, so its rates would mean nothing.
        let row = name
            .strip_prefix("virtual-exc-")
            .filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|k| k.parse::<u32>().ok());
        let rows = target.map(|t| u32::from(t.virtual_exc_rows));
        let fits = match (row, rows) {
            (Some(k), Some(n)) => k < n,
            (Some(_), None) => true,
            (None, _) => false,
        };
        if !fits {
            let names = match rows {
                Some(n) if n > 0 => format!(
                    "`virtual-exc-0` .. `virtual-exc-{}` on {}",
                    n - 1,
                    target.map_or("", |t| t.name.as_str())
                ),
                Some(_) => "none on this target".into(),
                None => "`virtual-exc-<row>`".into(),
            };
            errs.push(
                err(
                    codes::E1060,
                    format!(
                        "`synapse` must name the virtual excitatory synapse the test input used \
                         ({names}), found `{name}`"
                    ),
                    v.span(),
                    "unknown synapse",
                )
                .with_note("`snn profile` writes the row it stimulated, e.g. `virtual-exc-3`"),
            );
            return None;
        }
    }
    if let (Some(h), Some(v)) = (&bias_hash, t.get("bias_hash"))
        && !(h.len() == 64
            && h.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)))
    {
        errs.push(err(
            codes::E1056,
            "`bias_hash` must be a blake3 hash: 64 lower-case hex digits",
            v.span(),
            format!("{} characters", h.len()).as_str(),
        ));
        return None;
    }
    Some(Protocol {
        input_rate_hz: input_rate_hz?,
        synapse: synapse?,
        duration_s: duration_s?,
        bias_hash: bias_hash?,
    })
}

fn neurons(
    a: &toml::de::DeArray<'_>,
    span: std::ops::Range<usize>,
    target: Option<(u32, &str)>,
    errs: &mut Vec<Diagnostic>,
) -> Option<Vec<NeuronProfile>> {
    let n = a.len();
    let mut out: Vec<Option<(NeuronProfile, std::ops::Range<usize>)>> = vec![None; n];
    let mut id_spans: Vec<Option<std::ops::Range<usize>>> = vec![None; n];
    let mut ok = true;
    for item in a.iter() {
        let Some(t) = item.get_ref().as_table() else {
            errs.push(err(
                codes::E1053,
                "each neuron entry must be a table `{ id = .., rate_hz = .. }`",
                item.span(),
                "not a table",
            ));
            ok = false;
            continue;
        };
        let mut f = Fields {
            table: t,
            span: item.span(),
            what: "a neuron entry",
            errs,
        };
        f.check_keys(&["id", "rate_hz", "hot", "dead"]);
        let id = match f.get("id", true) {
            Some(v) => match number(v) {
                Some(x)
                    if matches!(v.get_ref(), DeValue::Integer(_))
                        && x >= 0.0
                        && (x as usize) < n =>
                {
                    Some((x as usize, v.span()))
                }
                _ => {
                    f.errs.push(err(
                        codes::E1057,
                        format!("neuron id must be an integer in 0..{n} (one entry per neuron)"),
                        v.span(),
                        "bad id",
                    ));
                    None
                }
            },
            None => None,
        };
        let rate = f.rate("rate_hz", false, MAX_RATE_HZ, "Hz");
        let (hot, dead) = (f.flag("hot"), f.flag("dead"));
        let Some((id, id_span)) = id else {
            ok = false;
            continue;
        };
        if let Some(first) = &id_spans[id] {
            errs.push(
                err(
                    codes::E1058,
                    format!("duplicate neuron id {id}"),
                    id_span,
                    "second entry",
                )
                .with_secondary(Span::new(first.start, first.end), "first entry"),
            );
            ok = false;
            continue;
        }
        id_spans[id] = Some(id_span.clone());
        let Some(rate_hz) = rate else {
            ok = false;
            continue;
        };
        out[id] = Some((NeuronProfile { rate_hz, hot, dead }, id_span));
    }
    if let Some((want, name)) = target
        && n != want as usize
    {
        errs.push(err(
            codes::E1059,
            format!("the profile has {n} neuron entries but {name} has {want} neurons"),
            span.clone(),
            "entries",
        ));
        ok = false;
    }
    if ok {
        let missing: Vec<String> = out
            .iter()
            .enumerate()
            .filter(|(_, e)| e.is_none())
            .map(|(i, _)| i.to_string())
            .collect();
        if !missing.is_empty() {
            // Unreachable with ids checked to be in 0..n and unique, kept as a guard.
            errs.push(err(
                codes::E1057,
                format!("missing neuron ids: {}", missing.join(", ")),
                span,
                "entries",
            ));
            return None;
        }
    }
    if !ok {
        return None;
    }
    let out: Vec<NeuronProfile> = out.into_iter().flatten().map(|(p, _)| p).collect();
    let mut usable = out.iter().filter(|p| p.usable()).peekable();
    if usable.peek().is_some() && usable.all(|p| p.rate_hz == 0.0) {
        // Placement orders neurons by rate: with every rate 0 it cannot tell them apart.
        errs.push(
            err(
                codes::E1061,
                "every usable neuron's rate is 0 Hz: the measurement saw no spikes",
                span,
                "entries",
            )
            .with_note("a neuron that does not fire under the test input is `dead = true`; measure the chip again (`snn profile`)"),
        );
        return None;
    }
    Some(out)
}
