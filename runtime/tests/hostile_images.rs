//! Mutated images of the examples, through everything that reads an image: the binary reader,
//! validation, `ImageDescription::from_chip_image`, `session::load` and a few simulated
//! milliseconds of a run. Whatever the mutation (bit flips, byte changes, truncations, changed
//! payloads with their checksums recomputed, fields set to extreme values and re-encoded), each
//! step ends in an error or a success, never a panic, and an accepted image implies only sizes
//! the validity rules bound.

mod common;

use std::sync::OnceLock;

use proptest::prelude::*;
use snn_compiler::{MismatchProfile, PlaceStrategy};
use snn_rolls::binary;
use snn_rolls::{ChipImage, CommandKind, PopShape, RouteSource, limits};
use snn_runtime::SimPushbot;
use snn_runtime::emu::ChipConfig;
use snn_runtime::session;
use snn_runtime::{Experiment, ImageDescription, Runner};

/// Sources of the base images: the examples and the shared two-goal fixture.
const SOURCES: [&str; 5] = [
    include_str!("../../examples/controller.snn"),
    include_str!("../../examples/reflex.snn"),
    include_str!("../../examples/adder.snn"),
    include_str!("../../examples/tutorial/04_learn.snn"),
    include_str!("../../tests/fixtures/two_goals.snn"),
];

/// `src` compiled for the ideal chip with naive placement.
fn compile(src: &str) -> ChipImage {
    let ideal = MismatchProfile::ideal("ideal", 256, 100.0);
    common::compile_with(src, &ideal, PlaceStrategy::Naive)
}

/// The base images and their `.rolls` bytes, compiled once.
fn bases() -> &'static [(ChipImage, Vec<u8>)] {
    static BASES: OnceLock<Vec<(ChipImage, Vec<u8>)>> = OnceLock::new();
    BASES.get_or_init(|| {
        SOURCES
            .iter()
            .map(|src| {
                let img = compile(src);
                let bytes = binary::encode(&img).expect("a compiled image encodes");
                (img, bytes)
            })
            .collect()
    })
}

/// A few simulated milliseconds: enough to build every encoder and decoder and step the chip.
/// A 5 ms experiment for `desc`: its goal is the first of the image's commands the experiment
/// accepts as one (a file without `goal` needs a command named `goal`, which few images have).
fn short_run(desc: &ImageDescription) -> Experiment {
    let plain = "duration = \"5 ms\"\n";
    desc.commands
        .iter()
        .map(|c| format!("{plain}goal = \"{}\"\n", c.name))
        .filter_map(|src| Experiment::parse(&src).ok())
        .find(|e| e.check(desc).is_ok())
        .unwrap_or_else(|| Experiment::parse(plain).expect("valid experiment"))
}

/// CRC-32 (ISO-HDLC), the checksum of the `.rolls` format, so that changed payloads get
/// correct checksums and only the payload decoding and the validation can refuse them.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// The six section payloads of well-formed `.rolls` bytes.
fn payloads(bytes: &[u8]) -> Vec<Vec<u8>> {
    let field = |at: usize| {
        u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as usize
    };
    (0..binary::SECTIONS.len())
        .map(|i| {
            let t = binary::HEADER_LEN + binary::ENTRY_LEN * i;
            let (offset, len) = (field(t + 4), field(t + 8));
            bytes[offset..offset + len].to_vec()
        })
        .collect()
}

/// A file of these payloads with a correct header, table and checksums.
fn rebuild(parts: &[Vec<u8>]) -> Vec<u8> {
    let table_end = binary::HEADER_LEN + binary::ENTRY_LEN * parts.len();
    let total = table_end + parts.iter().map(Vec::len).sum::<usize>() + binary::TRAILER_LEN;
    let mut out = binary::MAGIC.to_vec();
    out.extend_from_slice(&snn_rolls::FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(parts.len() as u16).to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    let mut offset = table_end;
    for (i, p) in parts.iter().enumerate() {
        out.extend_from_slice(&(i as u16 + 1).to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&(offset as u32).to_le_bytes());
        out.extend_from_slice(&(p.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32(p).to_le_bytes());
        offset += p.len();
    }
    for p in parts {
        out.extend_from_slice(p);
    }
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The extreme numbers a semantic mutation writes.
const EXTREME_F64: [f64; 12] = [
    0.0,
    -1.0,
    1e-9,
    4_294_967_295.0,
    1e300,
    -1e300,
    1e308,
    -1e308,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
];
const EXTREME_U32: [u32; 9] = [0, 1, 255, 256, 257, 65_535, 65_536, u32::MAX - 1, u32::MAX];

/// Sets one field of `img` (chosen by `field`, the item by `item`) to an extreme value.
fn mutate(img: &mut ChipImage, field: usize, item: usize, x: usize) {
    let f = EXTREME_F64[x % EXTREME_F64.len()];
    let u = EXTREME_U32[x % EXTREME_U32.len()];
    fn at<T>(v: &mut [T], i: usize) -> Option<&mut T> {
        let n = v.len();
        (n > 0).then(|| &mut v[i % n])
    }
    match field {
        0 => at(&mut img.sensors, item)
            .into_iter()
            .for_each(|s| s.bins = u),
        1 => at(&mut img.sensors, item)
            .into_iter()
            .for_each(|s| s.lo = f),
        2 => at(&mut img.sensors, item)
            .into_iter()
            .for_each(|s| s.hi = f),
        3 => at(&mut img.sensors, item).into_iter().for_each(|s| {
            s.lo = -f.abs();
            s.hi = f.abs();
        }),
        4 => at(&mut img.commands, item)
            .into_iter()
            .for_each(|c| c.kind = CommandKind::Select(u)),
        5 => at(&mut img.routes, item)
            .into_iter()
            .for_each(|r| r.rate_hz = f),
        6 => at(&mut img.routes, item)
            .into_iter()
            .for_each(|r| r.row = u as u16),
        7 => at(&mut img.routes, item)
            .into_iter()
            .for_each(|r| r.neuron = u as u8),
        8 => at(&mut img.routes, item)
            .into_iter()
            .for_each(|r| match &mut r.source {
                RouteSource::Tonic => {}
                RouteSource::Sensor { bin, .. } => *bin = u,
                RouteSource::Command { value, .. } => *value = Some(u),
            }),
        9 => at(&mut img.taps, item)
            .into_iter()
            .for_each(|t| t.window_s = f),
        10 => at(&mut img.taps, item).into_iter().for_each(|t| t.gain = f),
        11 => at(&mut img.taps, item)
            .into_iter()
            .for_each(|t| t.offset = f),
        12 => at(&mut img.taps, item).into_iter().for_each(|t| {
            t.clamp = Some((f, t.clamp.map_or(100.0, |c| c.1)));
        }),
        13 => at(&mut img.taps, item).into_iter().for_each(|t| {
            t.clamp = Some((t.clamp.map_or(-100.0, |c| c.0), f));
        }),
        14 => at(&mut img.taps, item)
            .into_iter()
            .for_each(|t| t.neurons.clear()),
        15 => at(&mut img.biases, item)
            .into_iter()
            .for_each(|b| b.current = f),
        16 => at(&mut img.biases, item).into_iter().for_each(|b| {
            b.code.coarse = u as u8;
            b.code.fine = (u >> 8) as u8;
        }),
        17 => at(&mut img.meta.populations, item)
            .into_iter()
            .for_each(|p| p.shape = PopShape::D2(u, u)),
        18 => at(&mut img.meta.populations, item)
            .into_iter()
            .for_each(|p| {
                p.phys.clear();
                p.shape = PopShape::D1(0);
            }),
        19 => img.meta.format_version = u as u16,
        20 => {
            // A duplicate name.
            if let Some(s) = img.sensors.first().cloned() {
                img.sensors.push(s);
            }
            if let Some(c) = img.commands.first().cloned() {
                img.commands.push(c);
            }
        }
        21 => at(&mut img.sensors, item)
            .into_iter()
            .for_each(|s| s.channel = "gyro_w".into()),
        22 => at(&mut img.routes, item)
            .into_iter()
            .for_each(|r| r.source = RouteSource::Tonic),
        23 => at(&mut img.neurons, item)
            .into_iter()
            .for_each(|n| n.used = !n.used),
        24 => img.stp.set(item as u8, u as u8, 0xff),
        25 => {
            // Many routes: none, a few thousand (accepted), one above the bound (refused).
            if let Some(r) = img.routes.first().cloned() {
                let n = [0, 4096, limits::MAX_ROUTES + 1][x % 3];
                img.routes.resize(n, r);
            }
        }
        _ => {
            // The smallest and largest valid counts.
            at(&mut img.sensors, item).into_iter().for_each(|s| {
                s.bins = if x.is_multiple_of(2) {
                    1
                } else {
                    limits::MAX_BINS
                }
            });
        }
    }
}

/// An accepted image implies only sizes the validity rules bound.
fn assert_bounded(img: &ChipImage) {
    assert_eq!(img.validate(), Ok(()), "accepted but invalid");
    assert!(img.sensors.len() <= limits::MAX_INTERFACES);
    assert!(img.commands.len() <= limits::MAX_INTERFACES);
    assert!(img.taps.len() <= limits::MAX_INTERFACES);
    assert!(img.routes.len() <= limits::MAX_ROUTES);
    for s in &img.sensors {
        assert!((1..=limits::MAX_BINS).contains(&s.bins));
        assert!((s.hi - s.lo).is_finite() && s.hi > s.lo);
    }
    for c in &img.commands {
        if let CommandKind::Select(n) = c.kind {
            assert!((1..=limits::MAX_VALUES).contains(&n));
        }
    }
    for t in &img.taps {
        let (lo, hi) = limits::WINDOW_RANGE_S;
        assert!((lo..=hi).contains(&t.window_s));
        assert!(t.gain.is_finite() && t.offset.is_finite() && !t.neurons.is_empty());
    }
}

/// The description's sizes: bins and values per item bounded, targets at most one per route
/// and value.
fn assert_description_bounded(img: &ChipImage, desc: &ImageDescription) {
    let targets: usize = desc
        .sensors
        .iter()
        .flat_map(|s| &s.targets)
        .chain(desc.commands.iter().flat_map(|c| &c.values))
        .map(Vec::len)
        .sum();
    assert!(targets <= img.routes.len() * limits::MAX_VALUES as usize);
    assert!(
        desc.sensors
            .iter()
            .all(|s| s.bins() <= limits::MAX_BINS as usize)
    );
    assert!(
        desc.commands
            .iter()
            .all(|c| c.values.len() <= limits::MAX_VALUES as usize)
    );
}

/// Everything that reads an image, on an image that may be invalid: errors, never panics.
fn consume(img: &ChipImage) {
    if let Ok(desc) = ImageDescription::from_chip_image(img) {
        assert_eq!(img.validate_interface(), Ok(()));
        assert_description_bounded(img, &desc);
    }
    if session::load(img, 3, ChipConfig::default()).is_ok() {
        assert_eq!(img.validate(), Ok(()));
    }
}

/// Bytes through the reader; an accepted image goes on to the description, the loader and a
/// short run (the steps of `session::run_experiment`, loading the chip once). Returns whether
/// the reader accepted the bytes.
fn feed(bytes: &[u8]) -> bool {
    let Ok(img) = binary::decode(bytes) else {
        return false;
    };
    assert_bounded(&img);
    let desc = ImageDescription::from_chip_image(&img);
    if let Ok(desc) = &desc {
        assert_description_bounded(&img, desc);
    }
    // Loading builds a chip (the slow step): once per accepted image.
    let Ok(mut chip) = session::load(&img, 3, ChipConfig::default()) else {
        panic!("a valid image loads");
    };
    // An error (the example has no sensor, an unknown channel) or a run: both are fine.
    if let Ok(desc) = desc {
        let exp = short_run(&desc);
        if exp.check(&desc).is_ok() {
            let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).expect("default plant");
            let _ = Runner::new(&exp, &desc).run(&mut chip, &mut robot);
        }
    }
    true
}

#[test]
fn every_base_image_is_accepted_and_runs_briefly() {
    for (img, bytes) in bases() {
        assert_eq!(binary::decode(bytes).as_ref(), Ok(img));
        assert!(feed(bytes));
    }
    // The controller has a sensor and a motor: its short run succeeds.
    let controller = &bases()[0].0;
    let desc = ImageDescription::from_chip_image(controller).expect("the controller's interface");
    let out = session::run_experiment_quiet(controller, 3, &short_run(&desc));
    assert!(out.is_ok(), "{:?}", out.err().map(|e| e.to_string()));
}

proptest! {
    // An accepted image builds a chip (about 0.1 s): 64 cases keep the test fast in debug.
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A field set to an extreme value and re-encoded with correct checksums: only the
    /// semantic validation stands between it and the loader.
    #[test]
    fn semantic_mutations_are_refused_or_run(
        base in 0..SOURCES.len(),
        fields in proptest::collection::vec((0usize..27, any::<usize>(), any::<usize>()), 1..4),
    ) {
        let mut img = bases()[base].0.clone();
        for (field, item, x) in fields {
            mutate(&mut img, field, item, x);
        }
        let bytes = binary::encode_unchecked(&img).expect("any image encodes");
        // An accepted image is the mutated one (decoding is exact) and went through every
        // step; a refused one goes through them as it is, to be refused by each.
        if !feed(&bytes) {
            consume(&img);
        }
    }

    /// Bit flips, byte changes and truncations of the whole file.
    #[test]
    fn byte_mutations_are_refused_or_run(
        base in 0..SOURCES.len(),
        kind in 0..3,
        at in any::<usize>(),
        byte in any::<u8>(),
    ) {
        let mut bytes = bases()[base].1.clone();
        let i = at % bytes.len();
        match kind {
            0 => bytes[i] ^= 1 << (byte % 8),
            1 => bytes[i] = byte,
            _ => bytes.truncate(i),
        }
        let _ = feed(&bytes);
    }

    /// A section payload changed (bytes flipped, set, inserted or removed) and the file
    /// rebuilt with correct lengths and checksums: the payload decoder and the validation
    /// must refuse it or accept a valid image.
    #[test]
    fn payload_mutations_with_correct_checksums_are_refused_or_run(
        base in 0..SOURCES.len(),
        section in prop_oneof![Just(0usize), Just(1), Just(2), Just(5), 0usize..6],
        edits in proptest::collection::vec((0..4, any::<usize>(), any::<u8>()), 1..4),
    ) {
        let mut parts = payloads(&bases()[base].1);
        let p = &mut parts[section];
        for (kind, at, byte) in edits {
            let i = at % (p.len() + 1);
            match kind {
                0 if i < p.len() => p[i] ^= 1 << (byte % 8),
                1 if i < p.len() => p[i] = byte,
                2 => p.insert(i, byte),
                _ if i < p.len() => {
                    p.remove(i);
                }
                _ => {}
            }
        }
        let _ = feed(&rebuild(&parts));
    }
}

#[test]
fn rebuild_of_unchanged_payloads_is_the_file() {
    for (_, bytes) in bases() {
        assert_eq!(&rebuild(&payloads(bytes)), bytes);
    }
}

/// The two regression images of the abort (`memory allocation of 103079215080 bytes failed`):
/// the loader refuses them with the item at fault instead of allocating 2³² − 1 bins.
#[test]
fn huge_bins_and_command_sizes_are_refused_before_allocation() {
    let mut img = bases()[0].0.clone();
    img.sensors[0].bins = u32::MAX;
    let e = ImageDescription::from_chip_image(&img).map_err(|e| e.to_string());
    let want = "image `sensors[0] (imu)`: 4294967295 bins, a sensor has 1..=256";
    assert_eq!(e.err().as_deref(), Some(want));
    assert!(session::load(&img, 3, ChipConfig::default()).is_err());
    let bytes = binary::encode_unchecked(&img).expect("encodes");
    assert!(binary::decode(&bytes).is_err());

    let mut img = bases()[0].0.clone();
    let k = img
        .commands
        .iter()
        .position(|c| matches!(c.kind, CommandKind::Select(_)))
        .expect("the controller has a select command");
    img.commands[k].kind = CommandKind::Select(u32::MAX);
    let e = ImageDescription::from_chip_image(&img).map_err(|e| e.to_string());
    assert!(
        e.as_ref()
            .is_err_and(|m| m.ends_with("select 4294967295: a select command has 1..=256 values")),
        "{e:?}"
    );
    assert!(session::load(&img, 3, ChipConfig::default()).is_err());
}

/// The encoders and the decoder apply the image's bounds to descriptions from anywhere.
#[test]
fn encoders_and_decoders_refuse_what_an_image_may_not_hold() {
    use snn_runtime::Time;
    use snn_runtime::{
        CommandBinding, CommandEncoder, MotorDecoder, MotorSpec, SensorBinding, SensorEncoder,
    };
    let sensor = |lo: f64, hi: f64, bins: usize| SensorBinding {
        name: "imu".into(),
        channel: 2,
        lo,
        hi,
        targets: vec![vec![512 * 256]; bins],
        rate_hz: 800.0,
    };
    assert!(SensorEncoder::new(sensor(0.0, 2000.0, 5)).is_ok());
    for (lo, hi, bins) in [
        (-1e308, 1e308, 1),
        (0.0, 2e6, 1),
        (0.0, 1.0, 0),
        (0.0, 1.0, 257),
    ] {
        let e = SensorEncoder::new(sensor(lo, hi, bins)).err();
        assert!(e.is_some(), "{lo} .. {hi}, {bins} bins accepted");
    }
    let command = |values: usize| CommandBinding {
        name: "goal".into(),
        values: vec![vec![516 * 256]; values],
        rate_hz: 200.0,
        initial: None,
    };
    assert!(CommandEncoder::new(vec![command(256)]).is_ok());
    assert!(CommandEncoder::new(vec![command(257)]).is_err());
    let motor = |window: Time, neurons: Vec<u8>| MotorSpec {
        name: "m".into(),
        neurons,
        window,
        gain: 1.0,
        offset: 0.0,
        min: -100,
        max: 100,
    };
    assert!(MotorDecoder::new(motor(Time::from_ms(100), vec![1])).is_ok());
    for w in [0.0, 1e-9, 1e-6, 10.5, 1e300, f64::NAN] {
        let e = MotorDecoder::new(motor(Time::from_secs(w), vec![1])).err();
        assert!(e.is_some(), "window {w} s accepted");
    }
    let e = MotorDecoder::new(motor(Time::from_ms(100), vec![])).map(|_| ());
    assert_eq!(
        e.map_err(|e| e.to_string()),
        Err("motor `m`: counts no neuron".into())
    );
}
