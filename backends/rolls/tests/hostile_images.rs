//! Images whose checksums are right but whose content is not: every count, rate, range and
//! motor number outside the validity rules of `docs/image-format.md` is refused by the binary
//! and the text reader alike, naming the item and the section (binary) or line (text).

mod common;

use snn_rolls::binary;
use snn_rolls::text;
use snn_rolls::{ChipImage, CommandKind, limits};

/// The byte offset of the `io` section in the bytes of `img` (sections are contiguous).
fn io_offset(bytes: &[u8]) -> usize {
    let entry = binary::HEADER_LEN + binary::ENTRY_LEN * 5;
    u32::from_le_bytes([
        bytes[entry + 4],
        bytes[entry + 5],
        bytes[entry + 6],
        bytes[entry + 7],
    ]) as usize
}

/// The binary reader's and the text reader's messages for an invalid image; both must refuse
/// it, the binary one at the `io` section and naming `path`.
fn refused(img: &ChipImage, path: &str) -> (String, String) {
    assert!(
        img.validate().is_err(),
        "{path}: the mutated image validates"
    );
    let bytes = binary::encode_unchecked(img).expect("any image encodes unchecked");
    let bin = match binary::decode(&bytes) {
        Ok(_) => panic!("{path}: the binary reader accepted it"),
        Err(e) => e,
    };
    assert_eq!(bin.offset, io_offset(&bytes), "{bin}");
    let bin = bin.to_string();
    assert!(bin.contains(path), "{bin}");
    let txt = match text::from_text(&text::to_text(img)) {
        Ok(_) => panic!("{path}: the text reader accepted it"),
        Err(e) => e.to_string(),
    };
    assert!(txt.contains(path), "{txt}");
    (bin, txt)
}

#[test]
fn the_sample_is_valid() {
    assert_eq!(common::sample().validate(), Ok(()));
}

#[test]
fn a_sensor_with_2_pow_32_minus_1_bins_is_refused() {
    let mut img = common::sample();
    img.sensors[0].bins = u32::MAX;
    let (bin, txt) = refused(&img, "sensors[0] (gyro)");
    assert!(
        bin.ends_with("sensors[0] (gyro): 4294967295 bins, a sensor has 1..=256"),
        "{bin}"
    );
    // The text form names the sensor's line.
    let line = text::to_text(&img)
        .lines()
        .position(|l| l.starts_with("sensor "))
        .map(|i| i + 1);
    assert!(
        txt.starts_with(&format!("{}:1: ", line.unwrap_or(0))),
        "{txt}"
    );
    img.sensors[0].bins = 0;
    refused(&img, "sensors[0] (gyro)");
    img.sensors[0].bins = limits::MAX_BINS;
    assert_eq!(img.validate(), Ok(()));
}

#[test]
fn a_command_of_2_pow_32_minus_1_values_is_refused() {
    let mut img = common::sample();
    img.commands[0].kind = CommandKind::Select(u32::MAX);
    let (bin, _) = refused(&img, "commands[0] (goal)");
    assert!(
        bin.ends_with("select 4294967295: a select command has 1..=256 values"),
        "{bin}"
    );
    img.commands[0].kind = CommandKind::Select(0);
    refused(&img, "commands[0] (goal)");
    img.commands[0].kind = CommandKind::Select(limits::MAX_VALUES);
    assert_eq!(img.validate(), Ok(()));
}

#[test]
fn tap_windows_outside_1_ms_to_10_s_are_refused() {
    for w in [0.0, 1e-9, 1e300, f64::NAN, -0.1, f64::INFINITY, 10.5] {
        let mut img = common::sample();
        img.taps[0].window_s = w;
        let (bin, _) = refused(&img, "taps[0] (speed)");
        assert!(bin.contains("is outside 0.001 ..= 10 s"), "{bin}");
    }
    let mut img = common::sample();
    for w in [1e-3, 10.0] {
        img.taps[0].window_s = w;
        assert_eq!(img.validate(), Ok(()));
    }
}

#[test]
fn non_finite_or_huge_gains_offsets_and_clamps_are_refused() {
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e10] {
        let mut img = common::sample();
        img.taps[0].gain = x;
        let (bin, _) = refused(&img, "taps[0] (speed)");
        assert!(bin.contains("gain"), "{bin}");
        let mut img = common::sample();
        img.taps[0].offset = x;
        let (bin, _) = refused(&img, "taps[0] (speed)");
        assert!(bin.contains("offset"), "{bin}");
        for clamp in [(x, 100.0), (0.0, x)] {
            let mut img = common::sample();
            img.taps[0].clamp = Some(clamp);
            let (bin, _) = refused(&img, "taps[0] (speed)");
            assert!(bin.contains("clamp"), "{bin}");
        }
    }
    let mut img = common::sample();
    img.taps[0].clamp = Some((10.0, 0.0));
    refused(&img, "taps[0] (speed)");
}

#[test]
fn a_tap_counting_no_neuron_or_one_twice_is_refused() {
    let mut img = common::sample();
    img.taps[0].neurons.clear();
    let (bin, _) = refused(&img, "taps[0] (speed)");
    assert!(bin.ends_with("counts no neuron"), "{bin}");
    img.taps[0].neurons = vec![30, 31, 30];
    let (bin, _) = refused(&img, "taps[0] (speed)");
    assert!(bin.ends_with("neuron 30 is counted twice"), "{bin}");
}

#[test]
fn two_taps_of_one_motor_are_refused() {
    let mut img = common::sample();
    let mut second = img.taps[0].clone();
    second.neurons.truncate(1);
    img.taps.push(second);
    let (bin, _) = refused(&img, "taps[1] (speed)");
    assert!(bin.ends_with("duplicate motor name"), "{bin}");
}

#[test]
fn a_sensor_range_of_plus_minus_1e308_is_refused() {
    // Both ends are finite, but the width overflows to infinity.
    let mut img = common::sample();
    img.sensors[0].lo = -1e308;
    img.sensors[0].hi = 1e308;
    assert!((img.sensors[0].hi - img.sensors[0].lo).is_infinite());
    let (bin, _) = refused(&img, "sensors[0] (gyro)");
    assert!(bin.contains("is not within ±1e6"), "{bin}");
    for (lo, hi) in [
        (f64::NAN, 1.0),
        (0.0, f64::INFINITY),
        (-2e6, 0.0),
        (5.0, 5.0),
    ] {
        img.sensors[0].lo = lo;
        img.sensors[0].hi = hi;
        refused(&img, "sensors[0] (gyro)");
    }
    img.sensors[0].lo = -limits::SENSOR_RANGE_LIMIT;
    img.sensors[0].hi = limits::SENSOR_RANGE_LIMIT;
    assert_eq!(img.validate(), Ok(()));
}

#[test]
fn route_rates_outside_0_to_10_khz_are_refused() {
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300, 10_000.5] {
        let mut img = common::sample();
        img.routes[0].rate_hz = rate;
        let (bin, _) = refused(&img, "routes[0]");
        assert!(bin.contains("is outside (0, 10000] Hz"), "{bin}");
    }
}

#[test]
fn too_many_items_and_empty_populations_are_refused() {
    let mut img = common::sample();
    let r = img.routes[0].clone();
    img.routes = vec![r; limits::MAX_ROUTES + 1];
    let (bin, _) = refused(&img, "routes: 65537 items, at most 65536");
    assert!(bin.contains("section `io`"), "{bin}");
    let mut img = common::sample();
    img.meta.populations[0].shape = snn_rolls::PopShape::D1(0);
    img.meta.populations[0].phys.clear();
    let e = img.validate().map_err(|e| e.to_string());
    assert_eq!(
        e,
        Err("meta.populations[0] (goal): a population needs at least one neuron".into())
    );
}

#[test]
fn routes_and_taps_on_neurons_without_a_population_are_refused() {
    let mut img = common::sample();
    img.routes[0].neuron = 200;
    let (bin, _) = refused(&img, "routes[0]");
    assert!(bin.ends_with("neuron 200 holds no population"), "{bin}");
    let mut img = common::sample();
    img.taps[0].neurons.push(201);
    let (bin, _) = refused(&img, "taps[0] (speed)");
    assert!(bin.ends_with("neuron 201 holds no population"), "{bin}");
}
