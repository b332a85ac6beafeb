//! Interface binning, stimulus trains and spike counting on hand-made inputs.

use snn_runtime::Time;
use snn_runtime::{
    CommandBinding, CommandEncoder, MotorDecoder, MotorSpec, MotorUpdate, RateChip, SensorBinding,
    SensorEncoder, SpikingChip, stimulus_address,
};

fn gyro_spec() -> SensorBinding {
    SensorBinding {
        name: "F".into(),
        channel: 2,
        lo: 0.0,
        hi: 2000.0,
        targets: (0..5)
            .map(|k| vec![stimulus_address(515, 10 + k)])
            .collect(),
        rate_hz: 800.0,
    }
}

#[test]
fn bins_have_documented_edges() {
    let s = gyro_spec();
    let cases = [
        (-50.0, 0),
        (0.0, 0),
        (399.9, 0),
        (400.0, 1),
        (1012.0, 2),
        (1599.0, 3),
        (1600.0, 4),
        (2000.0, 4),
        (9000.0, 4),
        (f64::NAN, 0),
    ];
    for (v, b) in cases {
        assert_eq!(s.bin_of(v), b, "value {v}");
    }
    assert_eq!(s.bin_range(2), (800.0, 1200.0));
    assert_eq!(stimulus_address(515, 10), 515 * 256 + 10);
}

#[test]
fn sensor_train_is_regular_and_phase_continuous_across_samples() {
    let mut enc = SensorEncoder::new(gyro_spec()).unwrap();
    let mut out = Vec::new();
    enc.stimuli(0, 5_000, &mut out);
    assert!(out.is_empty(), "silent before the first sample");
    enc.sample([0, 0, 1012]);
    enc.stimuli(5_000, 10_000, &mut out);
    enc.sample([0, 0, 1700]);
    enc.stimuli(10_000, 15_000, &mut out);
    let times: Vec<u64> = out.iter().map(|s| s.0).collect();
    // 800 Hz = 1250 µs, one phase across the bin change at 10 ms.
    assert_eq!(
        times,
        [5_000, 6_250, 7_500, 8_750, 10_000, 11_250, 12_500, 13_750]
    );
    let n2 = stimulus_address(515, 12);
    let n4 = stimulus_address(515, 14);
    assert!(out[..4].iter().all(|s| s.1 == n2));
    assert!(out[4..].iter().all(|s| s.1 == n4));
    // Over one second the rate is exact.
    let mut out = Vec::new();
    for k in 3..203 {
        enc.stimuli(k * 5_000, (k + 1) * 5_000, &mut out);
    }
    assert_eq!(out.len(), 800);
}

#[test]
fn commands_switch_targets_and_rates() {
    let goal = CommandBinding {
        name: "goal".into(),
        values: (0..5)
            .map(|k| vec![stimulus_address(516, k), stimulus_address(512, 40 + k)])
            .collect(),
        rate_hz: 500.0,
        initial: None,
    };
    let tonic = CommandBinding {
        name: "tonic".into(),
        values: vec![vec![stimulus_address(512, 0)]],
        rate_hz: 100.0,
        initial: Some(0),
    };
    let mut enc = CommandEncoder::new(vec![goal, tonic]).unwrap();
    assert_eq!(enc.index_of("tonic"), Some(1));
    let mut out = Vec::new();
    enc.stimuli(0, 100_000, &mut out);
    assert_eq!(out.len(), 10, "only the tonic drive");
    enc.set(0, Some(3));
    out.clear();
    enc.stimuli(100_000, 200_000, &mut out);
    assert_eq!(out.len(), 10 + 2 * 50);
    assert!(out.windows(2).all(|w| w[0].0 <= w[1].0), "sorted by time");
    assert!(out.iter().any(|s| s.1 == stimulus_address(516, 3)));
    enc.set(0, None);
    enc.set(1, Some(7)); // out of range: off
    out.clear();
    enc.stimuli(200_000, 300_000, &mut out);
    assert!(out.is_empty());
    let bad = CommandBinding {
        name: "x".into(),
        values: vec![vec![520 * 256]],
        rate_hz: 1.0,
        initial: None,
    };
    assert!(CommandEncoder::new(vec![bad]).is_err());
}

#[test]
fn motor_decoder_counts_per_window() {
    let spec = MotorSpec {
        name: "Mr".into(),
        neurons: vec![200, 201],
        window: Time::from_ms(100),
        gain: 1.5,
        offset: 0.0,
        min: 0,
        max: 100,
    };
    let mut dec = MotorDecoder::new(spec).unwrap();
    let mut out = Vec::new();
    // 3 counted spikes and one from another neuron in window 0; 1 in window 1; none in window 2.
    let spikes = [
        (10, 200),
        (20, 7),
        (99_999, 201),
        (50_000, 200),
        (100_000, 201),
    ];
    dec.feed(&spikes, 250_000, &mut out);
    assert_eq!(
        out,
        [
            MotorUpdate {
                t_us: 100_000,
                count: 3,
                command: 5
            },
            MotorUpdate {
                t_us: 200_000,
                count: 1,
                command: 2
            },
        ]
    );
    dec.feed(&[], 300_000, &mut out);
    assert_eq!(
        out[2],
        MotorUpdate {
            t_us: 300_000,
            count: 0,
            command: 0
        }
    );
    assert_eq!(dec.command_for(1000), 100, "clamped");
}

#[test]
fn motor_offset_is_added_before_rounding_and_clamping() {
    let spec = |offset: f64| MotorSpec {
        name: "Mr".into(),
        neurons: vec![200],
        window: Time::from_ms(100),
        gain: 0.893,
        offset,
        min: 0,
        max: 100,
    };
    let dec = MotorDecoder::new(spec(1.43)).unwrap();
    // 0.893 * 16 + 1.43 = 15.718 -> 16 (without the offset: 14.288 -> 14).
    assert_eq!(dec.command_for(16), 16);
    assert_eq!(MotorDecoder::new(spec(0.0)).unwrap().command_for(16), 14);
    // No spikes: the offset alone, 1.43 -> 1; a negative offset is clamped at the minimum.
    assert_eq!(dec.command_for(0), 1);
    assert_eq!(MotorDecoder::new(spec(-3.0)).unwrap().command_for(2), 0);
    assert!(MotorDecoder::new(spec(f64::NAN)).is_err());
}

#[test]
fn rate_chip_fires_in_proportion_to_its_input() {
    let mut chip = RateChip::new(0.25, 0.5);
    let stim: Vec<(u64, u32)> = (0..800)
        .map(|k| (k * 1250, stimulus_address(515, 3)))
        .collect();
    let mut out = Vec::new();
    chip.advance(1_000_000, &stim, &mut out).unwrap();
    assert_eq!(out.len(), 200);
    assert!(out.iter().all(|s| s.1 == 3));
    // Equal excitation and double-weight inhibition: silent.
    let mut mixed = Vec::new();
    for k in 0..400u64 {
        mixed.push((k * 2500, stimulus_address(512, 4)));
        mixed.push((k * 2500 + 1, stimulus_address(517, 4)));
    }
    out.clear();
    chip.advance(2_000_000, &mixed, &mut out).unwrap();
    assert!(out.is_empty());
    chip.set_learning(true);
    assert!(chip.learning());
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Binning is total, in range, monotonic, and agrees with the documented edges.
        #[test]
        fn bins_are_monotonic_and_match_their_ranges(a in -5000.0f64..5000.0, b in -5000.0f64..5000.0, n in 1usize..9) {
            let spec = SensorBinding { targets: vec![vec![]; n], ..gyro_spec() };
            let (lo, hi) = (a.min(b), a.max(b));
            let (ba, bb) = (spec.bin_of(lo), spec.bin_of(hi));
            prop_assert!(ba <= bb && bb < n);
            let (r0, r1) = spec.bin_range(ba);
            prop_assert!(lo < spec.lo || lo > spec.hi || (lo >= r0 - 1e-9 && (lo < r1 || ba == n - 1)));
        }

        /// The decoder counts every tapped spike exactly once, whatever the window.
        #[test]
        fn decoder_conserves_spikes(times in proptest::collection::vec(0u64..2_000_000, 0..300), w_ms in 1u64..500) {
            let mut times = times;
            times.sort_unstable();
            let spikes: Vec<(u64, u8)> = times.iter().map(|&t| (t, (t % 3) as u8)).collect();
            let spec = MotorSpec { name: "m".into(), neurons: vec![0, 1], window: Time::from_ms(w_ms), gain: 1.0, offset: 0.0, min: 0, max: i32::MAX };
            let mut dec = MotorDecoder::new(spec).unwrap();
            let mut out = Vec::new();
            // Feed in two chunks to exercise the window state across calls.
            let half = spikes.len() / 2;
            let cut = spikes.get(half).map_or(0, |s| s.0);
            dec.feed(&spikes[..half], cut, &mut out);
            dec.feed(&spikes[half..], 2_000_000, &mut out);
            let tapped = spikes.iter().filter(|s| s.1 < 2).count() as u32;
            let closed: u32 = out.iter().map(|u| u.count).sum();
            let open = spikes.iter().filter(|s| s.1 < 2 && s.0 >= out.last().map_or(0, |u| u.t_us)).count() as u32;
            prop_assert_eq!(closed + open, tapped);
            prop_assert!(out.windows(2).all(|x| x[1].t_us - x[0].t_us == w_ms * 1000));
        }

        /// A regular train split into arbitrary chunks emits the same stimuli as one call.
        #[test]
        fn trains_do_not_depend_on_chunking(cuts in proptest::collection::vec(1u64..100_000, 1..20), rate in 1.0f64..5000.0) {
            let spec = SensorBinding { rate_hz: rate, ..gyro_spec() };
            let mut one = SensorEncoder::new(spec.clone()).unwrap();
            one.sample([0, 0, 900]);
            let total: u64 = cuts.iter().sum();
            let mut a = Vec::new();
            one.stimuli(0, total, &mut a);
            let mut many = SensorEncoder::new(spec).unwrap();
            many.sample([0, 0, 900]);
            let (mut b, mut t) = (Vec::new(), 0);
            for c in &cuts {
                many.stimuli(t, t + c, &mut b);
                t += c;
            }
            prop_assert_eq!(a, b);
        }
    }
}
