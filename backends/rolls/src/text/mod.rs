//! The readable text form of a [`ChipImage`]: used in snapshots, reviews and `snn inspect`, and
//! read back by [`from_text`] (text → image → text is the identity for text this module wrote).
//!
//! One line per item, sections in a fixed order, items in a stable order (populations and
//! routes in image order, biases by id, neurons by physical index, synapses by (post, pre)).
//! Strings are double-quoted with `\"`, `\\`, `\n`, `\t` escapes; numbers are printed in Rust's
//! shortest round-trip form, so parsing gives the same bits back. `#` starts a comment; the
//! writer adds comments (logical names, levels) that the parser ignores. Parse errors and
//! invalid images are reported as `line:col: message`.
//!
//! ```text
//! rolls-image 2
//! [meta]          compiler, source (blake3 hex), profile, seed, placement
//! [populations]   pop "NAME" 1d N | 2d R C [aux] phys P0 P1 ...
//! [biases]        bias ID NAME coarse C fine F high|low normal|cascode n|p on|off current I default|param|weights
//! [neurons]       neuron N used|unused tau1|tau2           (neurons that are used or on τ1)
//! [non-plastic]   syn pre J post I connect exc w0 w1 broadcast   (the latches that are set)
//! [plastic]       syn pre J post I connect broadcast high
//! [sensors]       sensor "NAME" channel "CH" lo X hi Y bins B
//! [commands]      command "NAME" select N | switch
//! [routes]        route tonic | sensor "S" BIN | command "C" [VALUE]  neuron N row R rate HZ
//! [taps]          tap "MOTOR" window S gain G [clamp LO HI] neurons N0 N1 ...
//! ```

use std::fmt::Write as _;

use crate::aer::StpLatch;
use crate::image::{
    self, ChipImage, CommandKind, FORMAT_VERSION, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH, PopShape,
    RouteSource,
};

/// Section headers in their required order.
pub const SECTIONS: [&str; 10] = [
    "meta",
    "populations",
    "biases",
    "neurons",
    "non-plastic",
    "plastic",
    "sensors",
    "commands",
    "routes",
    "taps",
];

/// A located text error: 1-based line and column (in characters).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{col}: {message}")]
pub struct TextError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub col: usize,
    /// What is wrong.
    pub message: String,
}

fn quote(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\t' => o.push_str("\\t"),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// Lower-case hex of `bytes` (hashes in the text form and `snn inspect`).
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The text form of an image.
pub fn to_text(img: &ChipImage) -> String {
    let mut o = String::new();
    // `write!` into a String cannot fail; the results are ignored for that reason.
    let _ = writeln!(o, "rolls-image {FORMAT_VERSION}");
    let m = &img.meta;
    let _ = writeln!(o, "[meta]");
    let _ = writeln!(o, "compiler {}", quote(&m.compiler_version));
    let _ = writeln!(o, "source {}", hex(&m.source_hash));
    let _ = writeln!(o, "profile {}", quote(&m.profile_chip_id));
    let _ = writeln!(o, "seed {}", m.seed);
    let _ = writeln!(o, "placement {}", m.placement.name());
    let _ = writeln!(o, "[populations]");
    for p in &m.populations {
        let shape = match p.shape {
            PopShape::D1(n) => format!("1d {n}"),
            PopShape::D2(r, c) => format!("2d {r} {c}"),
        };
        let aux = if p.auxiliary { " aux" } else { "" };
        let phys: Vec<String> = p.phys.iter().map(u8::to_string).collect();
        let _ = writeln!(
            o,
            "pop {} {shape}{aux} phys {}",
            quote(&p.name),
            phys.join(" ")
        );
    }
    let _ = writeln!(o, "[biases]");
    for b in &img.biases {
        let c = b.code;
        let _ = writeln!(
            o,
            "bias {} {} coarse {} fine {} {} current {:e} {}",
            b.id,
            crate::spec::bias_name(b.id),
            c.coarse,
            c.fine,
            c.flag_words().join(" "),
            b.current,
            b.origin.name()
        );
    }
    let rev = img.reverse_map();
    let name = |n: u8| {
        img.logical_name(&rev, n)
            .unwrap_or_else(|| format!("phys{n}"))
    };
    let _ = writeln!(o, "[neurons]");
    for (n, s) in (0u8..=255).zip(&img.neurons) {
        if let Some((used, tau)) = s.listed_words() {
            let _ = writeln!(o, "neuron {n} {used} {tau}  # {}", name(n));
        }
    }
    let _ = writeln!(o, "[non-plastic]");
    for (post, pre, bits) in img.stp.iter_set() {
        let latches: Vec<&str> = StpLatch::ALL
            .iter()
            .filter(|l| bits & (1 << l.index()) != 0)
            .map(|l| l.name())
            .collect();
        let level = image::stp_level(bits).level();
        let _ = writeln!(
            o,
            "syn pre {pre} post {post} {}  # {} -> {} {level:+}",
            latches.join(" "),
            name(pre),
            name(post)
        );
    }
    let _ = writeln!(o, "[plastic]");
    for (post, pre, bits) in img.ltp.iter_set() {
        let mut latches = Vec::new();
        for (bit, word) in [
            (LTP_CONNECT, "connect"),
            (LTP_BROADCAST, "broadcast"),
            (LTP_HIGH, "high"),
        ] {
            if bits & bit != 0 {
                latches.push(word);
            }
        }
        let _ = writeln!(
            o,
            "syn pre {pre} post {post} {}  # {} -> {}",
            latches.join(" "),
            name(pre),
            name(post)
        );
    }
    let _ = writeln!(o, "[sensors]");
    for s in &img.sensors {
        let _ = writeln!(
            o,
            "sensor {} channel {} lo {} hi {} bins {}",
            quote(&s.name),
            quote(&s.channel),
            s.lo,
            s.hi,
            s.bins
        );
    }
    let _ = writeln!(o, "[commands]");
    for c in &img.commands {
        let kind = match c.kind {
            CommandKind::Select(n) => format!("select {n}"),
            CommandKind::Switch => "switch".into(),
        };
        let _ = writeln!(o, "command {} {kind}", quote(&c.name));
    }
    let _ = writeln!(o, "[routes]");
    for r in &img.routes {
        let src = match &r.source {
            RouteSource::Tonic => "tonic".to_string(),
            RouteSource::Sensor { sensor, bin } => format!("sensor {} {bin}", quote(sensor)),
            RouteSource::Command {
                command,
                value: Some(v),
            } => format!("command {} {v}", quote(command)),
            RouteSource::Command {
                command,
                value: None,
            } => format!("command {}", quote(command)),
        };
        let _ = writeln!(
            o,
            "route {src} neuron {} row {} rate {}  # {}",
            r.neuron,
            r.row,
            r.rate_hz,
            name(r.neuron)
        );
    }
    let _ = writeln!(o, "[taps]");
    for t in &img.taps {
        let clamp = t
            .clamp
            .map_or(String::new(), |(lo, hi)| format!(" clamp {lo} {hi}"));
        let ns: Vec<String> = t.neurons.iter().map(u8::to_string).collect();
        // Written only when set, so images without an offset read as before.
        let offset = if t.offset == 0.0 {
            String::new()
        } else {
            format!(" offset {}", t.offset)
        };
        let _ = writeln!(
            o,
            "tap {} window {} gain {}{offset}{clamp} neurons {}",
            quote(&t.motor),
            t.window_s,
            t.gain,
            ns.join(" ")
        );
    }
    o
}

mod parse;

pub use parse::from_text;
