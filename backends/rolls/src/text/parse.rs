//! The parser of the text form (see the parent module for the grammar): a tokenizer per line,
//! a cursor with typed expectations, one function per line kind, then image validation with
//! errors mapped back to the line of the offending item.

use std::str::FromStr;

use super::{SECTIONS, TextError};
use crate::aer::StpLatch;
use crate::bias::{self, BIAS_COUNT};
use crate::image::{
    self, BiasCode, BiasOrigin, BiasSetting, ChipImage, CommandKind, CommandSpec, FORMAT_VERSION,
    ImageItem, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH, PopShape, PopulationMap, Route, RouteSource,
    SensorSpec, Strategy, Tap,
};
use crate::spec::{NEURONS, TauSelect};

/// One token of a line: its text (unescaped for strings), whether it was quoted, its column.
struct Tok {
    text: String,
    quoted: bool,
    col: usize,
}

fn tokenize(line: &str, line_no: usize) -> Result<Vec<Tok>, TextError> {
    let mut toks = Vec::new();
    let mut chars = line.chars().enumerate().peekable();
    while let Some(&(i, c)) = chars.peek() {
        let col = i + 1;
        if c.is_whitespace() {
            chars.next();
        } else if c == '#' {
            break;
        } else if c == '"' {
            chars.next();
            let mut s = String::new();
            loop {
                let Some((_, c)) = chars.next() else {
                    return Err(TextError {
                        line: line_no,
                        col,
                        message: "unterminated string".into(),
                    });
                };
                match c {
                    '"' => break,
                    '\\' => match chars.next() {
                        Some((_, '"')) => s.push('"'),
                        Some((_, '\\')) => s.push('\\'),
                        Some((_, 'n')) => s.push('\n'),
                        Some((_, 't')) => s.push('\t'),
                        Some((j, other)) => {
                            return Err(TextError {
                                line: line_no,
                                col: j + 1,
                                message: format!("unknown escape `\\{other}`"),
                            });
                        }
                        None => {
                            return Err(TextError {
                                line: line_no,
                                col,
                                message: "unterminated string".into(),
                            });
                        }
                    },
                    c => s.push(c),
                }
            }
            toks.push(Tok {
                text: s,
                quoted: true,
                col,
            });
        } else {
            let mut s = String::new();
            while let Some(&(_, c)) = chars.peek() {
                if c.is_whitespace() || c == '#' || c == '"' {
                    break;
                }
                s.push(c);
                chars.next();
            }
            toks.push(Tok {
                text: s,
                quoted: false,
                col,
            });
        }
    }
    Ok(toks)
}

/// A cursor over the tokens of one line.
struct Line {
    toks: Vec<Tok>,
    pos: usize,
    no: usize,
    end_col: usize,
}

impl Line {
    fn err<T>(&self, col: usize, message: impl Into<String>) -> Result<T, TextError> {
        Err(TextError {
            line: self.no,
            col,
            message: message.into(),
        })
    }

    fn col(&self) -> usize {
        self.toks.get(self.pos).map_or(self.end_col, |t| t.col)
    }

    fn next(&mut self, what: &str) -> Result<&Tok, TextError> {
        match self.toks.get(self.pos) {
            Some(t) => {
                self.pos += 1;
                Ok(t)
            }
            None => self.err(self.end_col, format!("expected {what}, found end of line")),
        }
    }

    fn peek_word(&self) -> Option<&str> {
        self.toks
            .get(self.pos)
            .filter(|t| !t.quoted)
            .map(|t| t.text.as_str())
    }

    fn word(&mut self, what: &str) -> Result<(String, usize), TextError> {
        let (no, t) = (self.no, self.next(what)?);
        if t.quoted {
            return Err(TextError {
                line: no,
                col: t.col,
                message: format!("expected {what}, found a string"),
            });
        }
        Ok((t.text.clone(), t.col))
    }

    fn keyword(&mut self, k: &str) -> Result<(), TextError> {
        let (w, col) = self.word(&format!("`{k}`"))?;
        if w == k {
            Ok(())
        } else {
            self.err(col, format!("expected `{k}`, found `{w}`"))
        }
    }

    fn choice(&mut self, a: &str, b: &str) -> Result<bool, TextError> {
        let (w, col) = self.word(&format!("`{a}` or `{b}`"))?;
        match w.as_str() {
            _ if w == a => Ok(true),
            _ if w == b => Ok(false),
            _ => self.err(col, format!("expected `{a}` or `{b}`, found `{w}`")),
        }
    }

    fn string(&mut self, what: &str) -> Result<String, TextError> {
        let (no, t) = (self.no, self.next(what)?);
        if !t.quoted {
            return Err(TextError {
                line: no,
                col: t.col,
                message: format!("expected {what} as a quoted string, found `{}`", t.text),
            });
        }
        Ok(t.text.clone())
    }

    fn num<T: FromStr>(&mut self, what: &str) -> Result<T, TextError> {
        let (w, col) = self.word(what)?;
        match w.parse() {
            Ok(v) => Ok(v),
            Err(_) => self.err(col, format!("expected {what}, found `{w}`")),
        }
    }

    fn end(&self) -> Result<(), TextError> {
        match self.toks.get(self.pos) {
            None => Ok(()),
            Some(t) => self.err(t.col, format!("unexpected `{}` at end of line", t.text)),
        }
    }
}

/// Where each parsed item came from, to locate validation errors.
#[derive(Default)]
struct Lines {
    pops: Vec<usize>,
    biases: Vec<(u8, usize)>,
    sensors: Vec<usize>,
    commands: Vec<usize>,
    routes: Vec<usize>,
    taps: Vec<usize>,
    meta: usize,
}

impl Lines {
    /// The line of the item `item`; the header line for items no line of their own holds
    /// (counts, latch cells, the format version).
    fn locate(&self, item: &ImageItem) -> usize {
        let at = |v: &[usize], i: usize| v.get(i).copied();
        let line = match item {
            ImageItem::Population { index, .. } => at(&self.pops, *index),
            ImageItem::Bias(i) => self
                .biases
                .iter()
                .find(|(id, _)| usize::from(*id) == *i)
                .map(|x| x.1),
            ImageItem::Sensor { index, .. } => at(&self.sensors, *index),
            ImageItem::Command { index, .. } => at(&self.commands, *index),
            ImageItem::Route(i) => at(&self.routes, *i),
            ImageItem::Tap { index, .. } => at(&self.taps, *index),
            _ => None,
        };
        line.unwrap_or(self.meta)
    }
}

/// Parse the text form; the result is validated (errors point at the offending line).
pub fn from_text(src: &str) -> Result<ChipImage, TextError> {
    let mut img = ChipImage::new();
    let mut lines = Lines::default();
    let mut section: Option<usize> = None;
    let mut seen_header = false;
    let mut seen_bias = [false; BIAS_COUNT];
    let mut seen_neuron = [false; NEURONS];
    for (i, raw) in src.lines().enumerate() {
        let no = i + 1;
        let toks = tokenize(raw, no)?;
        if toks.is_empty() {
            continue;
        }
        let mut l = Line {
            toks,
            pos: 0,
            no,
            end_col: raw.chars().count() + 1,
        };
        if !seen_header {
            l.keyword("rolls-image")?;
            let col = l.col();
            let v: u16 = l.num("a format version")?;
            if v != FORMAT_VERSION {
                return l.err(
                    col,
                    format!("unknown format version {v} (this build reads {FORMAT_VERSION})"),
                );
            }
            l.end()?;
            seen_header = true;
            lines.meta = no;
            continue;
        }
        if let Some(name) = l
            .peek_word()
            .and_then(|w| w.strip_prefix('[')?.strip_suffix(']'))
        {
            let col = l.col();
            let Some(k) = SECTIONS.iter().position(|s| *s == name) else {
                return l.err(col, format!("unknown section `[{name}]`"));
            };
            if section.is_some_and(|s| k <= s) {
                return l.err(
                    col,
                    format!(
                        "section `[{name}]` is out of order or repeated (order: {})",
                        SECTIONS.join(", ")
                    ),
                );
            }
            l.pos += 1;
            l.end()?;
            section = Some(k);
            continue;
        }
        let Some(k) = section else {
            return l.err(1, "expected a section header such as `[meta]`");
        };
        match SECTIONS[k] {
            "meta" => meta_line(&mut l, &mut img)?,
            "populations" => {
                img.meta.populations.push(pop_line(&mut l)?);
                lines.pops.push(no);
            }
            "biases" => {
                let b = bias_line(&mut l)?;
                if std::mem::replace(&mut seen_bias[usize::from(b.id)], true) {
                    return l.err(1, format!("bias {} is listed twice", b.id));
                }
                img.biases[usize::from(b.id)] = b;
                lines.biases.push((b.id, no));
            }
            "neurons" => {
                let n: u8 = neuron_line(&mut l, &mut img)?;
                if std::mem::replace(&mut seen_neuron[usize::from(n)], true) {
                    return l.err(1, format!("neuron {n} is listed twice"));
                }
            }
            "non-plastic" => syn_line(&mut l, &mut img, false)?,
            "plastic" => syn_line(&mut l, &mut img, true)?,
            "sensors" => {
                img.sensors.push(sensor_line(&mut l)?);
                lines.sensors.push(no);
            }
            "commands" => {
                img.commands.push(command_line(&mut l)?);
                lines.commands.push(no);
            }
            "routes" => {
                img.routes.push(route_line(&mut l)?);
                lines.routes.push(no);
            }
            _ => {
                img.taps.push(tap_line(&mut l)?);
                lines.taps.push(no);
            }
        }
        l.end()?;
    }
    if !seen_header {
        return Err(TextError {
            line: 1,
            col: 1,
            message: format!("empty input: expected `rolls-image {FORMAT_VERSION}`"),
        });
    }
    img.validate().map_err(|e| TextError {
        line: lines.locate(&e.item),
        col: 1,
        message: e.to_string(),
    })?;
    Ok(img)
}

fn meta_line(l: &mut Line, img: &mut ChipImage) -> Result<(), TextError> {
    let (key, col) = l.word("a meta field")?;
    let m = &mut img.meta;
    match key.as_str() {
        "compiler" => m.compiler_version = l.string("the compiler version")?,
        "profile" => m.profile_chip_id = l.string("the profile chip id")?,
        "seed" => m.seed = l.num("a seed")?,
        "placement" => {
            m.placement = if l.choice("mismatch", "naive")? {
                Strategy::Mismatch
            } else {
                Strategy::Naive
            }
        }
        "source" => {
            let (h, col) = l.word("a blake3 hex digest")?;
            let bytes: Option<Vec<u8>> = (h.len() == 64)
                .then(|| {
                    (0..32)
                        .map(|i| {
                            h.get(2 * i..2 * i + 2)
                                .and_then(|x| u8::from_str_radix(x, 16).ok())
                        })
                        .collect()
                })
                .flatten();
            match bytes.and_then(|b| <[u8; 32]>::try_from(b).ok()) {
                Some(b) => m.source_hash = b,
                None => return l.err(col, "expected 64 hex digits (a blake3 digest)"),
            }
        }
        _ => return l.err(col, format!("unknown meta field `{key}`")),
    }
    Ok(())
}

fn pop_line(l: &mut Line) -> Result<PopulationMap, TextError> {
    l.keyword("pop")?;
    let name = l.string("the population name")?;
    let shape = if l.choice("1d", "2d")? {
        PopShape::D1(l.num("a size")?)
    } else {
        PopShape::D2(l.num("a row count")?, l.num("a column count")?)
    };
    let auxiliary = l.peek_word() == Some("aux");
    if auxiliary {
        l.pos += 1;
    }
    l.keyword("phys")?;
    let mut phys = Vec::new();
    while l.pos < l.toks.len() {
        phys.push(l.num("a physical neuron 0..=255")?);
    }
    Ok(PopulationMap {
        name,
        shape,
        phys,
        auxiliary,
    })
}

fn bias_line(l: &mut Line) -> Result<BiasSetting, TextError> {
    l.keyword("bias")?;
    let col = l.col();
    let id: u8 = l.num("a bias id")?;
    if usize::from(id) >= BIAS_COUNT {
        return l.err(col, format!("bias id {id} does not exist (0..=66)"));
    }
    let (name, ncol) = l.word("the bias name")?;
    if name != bias::BIASES[usize::from(id)].name {
        return l.err(
            ncol,
            format!(
                "bias {id} is `{}`, not `{name}`",
                bias::BIASES[usize::from(id)].name
            ),
        );
    }
    l.keyword("coarse")?;
    let coarse = l.num("a coarse index")?;
    l.keyword("fine")?;
    let fine = l.num("a fine value")?;
    let high = l.choice("high", "low")?;
    let cascode = !l.choice("normal", "cascode")?;
    let ntype = l.choice("n", "p")?;
    let enable = l.choice("on", "off")?;
    l.keyword("current")?;
    let current = l.num("a current in A")?;
    let (w, col) = l.word("`default`, `param` or `weights`")?;
    let origin = match w.as_str() {
        "default" => BiasOrigin::Default,
        "param" => BiasOrigin::Param,
        "weights" => BiasOrigin::Weights,
        _ => {
            return l.err(
                col,
                format!("expected `default`, `param` or `weights`, found `{w}`"),
            );
        }
    };
    Ok(BiasSetting {
        id,
        current,
        code: BiasCode {
            coarse,
            fine,
            high,
            ntype,
            cascode,
            enable,
        },
        origin,
    })
}

fn neuron_line(l: &mut Line, img: &mut ChipImage) -> Result<u8, TextError> {
    l.keyword("neuron")?;
    let n: u8 = l.num("a neuron 0..=255")?;
    let used = l.choice("used", "unused")?;
    let tau = if l.choice("tau1", "tau2")? {
        TauSelect::Alternative
    } else {
        TauSelect::Default
    };
    img.neurons[usize::from(n)] = image::NeuronSetting { tau, used };
    Ok(n)
}

fn syn_line(l: &mut Line, img: &mut ChipImage, plastic: bool) -> Result<(), TextError> {
    l.keyword("syn")?;
    l.keyword("pre")?;
    let pre: u8 = l.num("a pre neuron 0..=255")?;
    l.keyword("post")?;
    let post: u8 = l.num("a post neuron 0..=255")?;
    let mut bits = 0u8;
    while l.pos < l.toks.len() {
        let (w, col) = l.word("a latch name")?;
        let bit = if plastic {
            match w.as_str() {
                "connect" => Some(LTP_CONNECT),
                "broadcast" => Some(LTP_BROADCAST),
                "high" => Some(LTP_HIGH),
                _ => None,
            }
        } else {
            StpLatch::ALL
                .iter()
                .find(|x| x.name() == w)
                .map(|x| 1 << x.index())
        };
        let Some(bit) = bit else {
            return l.err(col, format!("unknown latch `{w}`"));
        };
        bits |= bit;
    }
    let m = if plastic { &mut img.ltp } else { &mut img.stp };
    if m.get(post, pre) != 0 {
        return l.err(1, format!("synapse pre {pre} post {post} is listed twice"));
    }
    if bits == 0 {
        return l.err(l.end_col, "a synapse line needs at least one latch");
    }
    m.set(post, pre, bits);
    Ok(())
}

fn sensor_line(l: &mut Line) -> Result<SensorSpec, TextError> {
    l.keyword("sensor")?;
    let name = l.string("the sensor name")?;
    l.keyword("channel")?;
    let channel = l.string("the channel name")?;
    l.keyword("lo")?;
    let lo = l.num("a number")?;
    l.keyword("hi")?;
    let hi = l.num("a number")?;
    l.keyword("bins")?;
    let bins = l.num("a bin count")?;
    Ok(SensorSpec {
        name,
        channel,
        lo,
        hi,
        bins,
    })
}

fn command_line(l: &mut Line) -> Result<CommandSpec, TextError> {
    l.keyword("command")?;
    let name = l.string("the command name")?;
    let kind = if l.choice("select", "switch")? {
        CommandKind::Select(l.num("a value count")?)
    } else {
        CommandKind::Switch
    };
    Ok(CommandSpec { name, kind })
}

fn route_line(l: &mut Line) -> Result<Route, TextError> {
    l.keyword("route")?;
    let (w, col) = l.word("`tonic`, `sensor` or `command`")?;
    let source = match w.as_str() {
        "tonic" => RouteSource::Tonic,
        "sensor" => RouteSource::Sensor {
            sensor: l.string("the sensor name")?,
            bin: l.num("a bin index")?,
        },
        "command" => {
            let command = l.string("the command name")?;
            let value = match l.peek_word() {
                Some("neuron") | None => None,
                Some(_) => Some(l.num("a command value")?),
            };
            RouteSource::Command { command, value }
        }
        _ => {
            return l.err(
                col,
                format!("expected `tonic`, `sensor` or `command`, found `{w}`"),
            );
        }
    };
    l.keyword("neuron")?;
    let neuron = l.num("a neuron 0..=255")?;
    l.keyword("row")?;
    let row = l.num("a virtual row 512..520")?;
    l.keyword("rate")?;
    let rate_hz = l.num("a rate in Hz")?;
    Ok(Route {
        source,
        neuron,
        row,
        rate_hz,
    })
}

fn tap_line(l: &mut Line) -> Result<Tap, TextError> {
    l.keyword("tap")?;
    let motor = l.string("the motor name")?;
    l.keyword("window")?;
    let window_s = l.num("a window in s")?;
    l.keyword("gain")?;
    let gain = l.num("a gain")?;
    let offset = if l.peek_word() == Some("offset") {
        l.pos += 1;
        l.num("an offset")?
    } else {
        0.0
    };
    let clamp = if l.peek_word() == Some("clamp") {
        l.pos += 1;
        Some((l.num("a lower clamp")?, l.num("an upper clamp")?))
    } else {
        None
    };
    l.keyword("neurons")?;
    let mut neurons = Vec::new();
    while l.pos < l.toks.len() {
        neurons.push(l.num("a neuron 0..=255")?);
    }
    Ok(Tap {
        motor,
        neurons,
        window_s,
        gain,
        offset,
        clamp,
    })
}
