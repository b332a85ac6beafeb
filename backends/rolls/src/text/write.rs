//! The writer of the text form (see the parent module for the grammar): one function per
//! group of sections, each appending its lines to the output.

use std::fmt::Write as _;

use crate::aer::StpLatch;
use crate::image::{
    self, ChipImage, CommandKind, FORMAT_VERSION, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH, PopShape,
    RouteSource,
};

// `write!` into a String cannot fail; the results below are ignored for that reason.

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
    let _ = writeln!(o, "rolls-image {FORMAT_VERSION}");
    write_meta(&mut o, img);
    write_biases(&mut o, img);
    let rev = img.reverse_map();
    let name = |n: u8| {
        img.logical_name(&rev, n)
            .unwrap_or_else(|| format!("phys{n}"))
    };
    write_neurons_and_synapses(&mut o, img, &name);
    write_interface(&mut o, img, &name);
    o
}

/// `[meta]` and `[populations]`.
fn write_meta(o: &mut String, img: &ChipImage) {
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
}

/// `[biases]`.
fn write_biases(o: &mut String, img: &ChipImage) {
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
}

/// `[neurons]`, `[non-plastic]` and `[plastic]`; `name` gives the comment's logical name.
fn write_neurons_and_synapses(o: &mut String, img: &ChipImage, name: &dyn Fn(u8) -> String) {
    let _ = writeln!(o, "[neurons]");
    for (n, s) in (0u8..=255).zip(&img.neurons) {
        if let Some((used, tau)) = s.listed_words() {
            let _ = writeln!(o, "neuron {n} {used} {tau}  # {}", name(n));
        }
    }
    let syn = |o: &mut String, pre: u8, post: u8, latches: &[&str], level: &str| {
        let _ = writeln!(
            o,
            "syn pre {pre} post {post} {}  # {} -> {}{level}",
            latches.join(" "),
            name(pre),
            name(post)
        );
    };
    let _ = writeln!(o, "[non-plastic]");
    for (post, pre, bits) in img.stp.iter_set() {
        let latches: Vec<&str> = StpLatch::ALL
            .iter()
            .filter(|l| bits & (1 << l.index()) != 0)
            .map(|l| l.name())
            .collect();
        let level = format!(" {:+}", image::stp_level(bits).level());
        syn(o, pre, post, &latches, &level);
    }
    let _ = writeln!(o, "[plastic]");
    for (post, pre, bits) in img.ltp.iter_set() {
        let latches: Vec<&str> = [
            (LTP_CONNECT, "connect"),
            (LTP_BROADCAST, "broadcast"),
            (LTP_HIGH, "high"),
        ]
        .into_iter()
        .filter(|(bit, _)| bits & bit != 0)
        .map(|(_, word)| word)
        .collect();
        syn(o, pre, post, &latches, "");
    }
}

/// `[sensors]`, `[commands]`, `[routes]` and `[taps]`; `name` gives the comment's logical name.
fn write_interface(o: &mut String, img: &ChipImage, name: &dyn Fn(u8) -> String) {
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
}
