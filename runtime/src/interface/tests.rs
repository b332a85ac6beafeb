//! The encoders' trains against their event streams.

use super::train::RegularTrain;
use super::*;

/// What `CommandEncoder::stimuli` gave before: each command's stream, concatenated in
/// command order and stably sorted by time.
fn stable_sorted(
    specs: &[CommandBinding],
    from: u64,
    to: u64,
    trains: &mut [RegularTrain],
) -> Vec<(u64, u32)> {
    let mut out = Vec::new();
    for (k, spec) in specs.iter().enumerate() {
        let targets = spec.initial.map(|v| &spec.values[v]);
        trains[k].emit(from, to, targets.is_some(), |t| {
            for &a in targets.into_iter().flatten() {
                out.push((t, a));
            }
        });
    }
    out.sort_by_key(|&(t, _)| t);
    out
}

/// A command of four targets `base + 7 i` (value 0) or one, `base + 1` (value 1).
fn spec(name: &str, rate_hz: f64, base: u32, initial: Option<usize>) -> CommandBinding {
    CommandBinding {
        name: name.into(),
        values: vec![(0..4).map(|i| base + 7 * i).collect(), vec![base + 1]],
        rate_hz,
        initial,
    }
}

/// The trains of a sensor and the commands, expanded, are the events the loop sent
/// before: the sensor's stimuli and the commands', stably merged by time.
#[test]
fn the_trains_expand_to_the_stimuli() {
    let specs = vec![
        spec("a", 5000.0, stimulus_address(516, 0), Some(0)),
        spec("b", 800.0, stimulus_address(515, 0), Some(0)),
        spec("c", 1000.0, stimulus_address(512, 0), None),
        spec("d", 3000.0, stimulus_address(519, 3), Some(1)),
        spec("e", 333.0, stimulus_address(513, 9), Some(0)),
    ];
    let sensor = SensorBinding {
        name: "F".into(),
        channel: 2,
        lo: -10.0,
        hi: 10.0,
        targets: vec![
            vec![stimulus_address(512, 40), stimulus_address(512, 41)],
            vec![stimulus_address(513, 3)],
        ],
        rate_hz: 800.0,
    };
    let (mut enc, mut enc2) = (
        CommandEncoder::new(specs.clone()).expect("valid"),
        CommandEncoder::new(specs).expect("valid"),
    );
    let (mut sen, mut sen2) = (
        SensorEncoder::new(sensor.clone()).expect("valid"),
        SensorEncoder::new(sensor).expect("valid"),
    );
    let mut t = 0;
    let mut trains = StimulusTrains::new();
    let (mut regular, mut split) = (0, 0);
    for (i, slice) in [5_000u64, 5_000, 1_234, 10_000, 5_000, 777]
        .into_iter()
        .enumerate()
    {
        if i == 1 {
            enc.set(3, None);
            enc2.set(3, None);
        }
        if i == 2 {
            enc.set(3, Some(0));
            enc2.set(3, Some(0));
        }
        if i > 0 {
            let g = [0, 0, 5 - 10 * (i as i32 % 2)];
            sen.sample(g);
            sen2.sample(g);
        }
        let mut want = Vec::new();
        sen.stimuli(t, t + slice, &mut want);
        let cut = want.len();
        enc.stimuli(t, t + slice, &mut want);
        let (a, b) = want.split_at(cut);
        let mut want = [a, b].concat();
        want.sort_by_key(|e| e.0);
        trains.clear();
        sen2.trains(t, t + slice, &mut trains);
        enc2.trains(t, t + slice, &mut trains);
        let mut got = Vec::new();
        trains.expand(&mut got);
        assert_eq!(got, want);
        assert_eq!(trains.events(), want.len());
        regular += trains.iter().filter(|(x, _)| x.count > 2).count();
        split += trains.iter().filter(|(x, _)| x.count <= 2).count();
        t += slice;
    }
    assert!(regular > 10 && split > 0, "{regular} {split}");
}

#[test]
fn command_stimuli_come_in_the_order_of_a_stable_sort() {
    // Rates with common multiples (equal times across commands), one command off.
    let specs = vec![
        spec("a", 5000.0, stimulus_address(516, 0), Some(0)),
        spec("b", 200.0, stimulus_address(515, 0), Some(0)),
        spec("c", 1000.0, stimulus_address(512, 0), None),
        spec("d", 1000.0, stimulus_address(519, 3), Some(1)),
        spec("e", 333.0, stimulus_address(513, 9), Some(0)),
    ];
    let mut enc = CommandEncoder::new(specs.clone()).expect("valid");
    let mut trains: Vec<RegularTrain> =
        specs.iter().map(|s| RegularTrain::new(s.rate_hz)).collect();
    let mut t = 0;
    let mut ties = 0;
    for slice in [5_000u64, 5_000, 1_234, 10_000, 5_000] {
        let mut got = Vec::new();
        enc.stimuli(t, t + slice, &mut got);
        let want = stable_sorted(&specs, t, t + slice, &mut trains);
        assert_eq!(got, want);
        ties += got
            .windows(2)
            .filter(|w| {
                w[0].0 == w[1].0
                    && w[0].1 / snn_rolls::NEURONS as u32 != w[1].1 / snn_rolls::NEURONS as u32
            })
            .count();
        t += slice;
    }
    assert!(
        ties > 10,
        "the case has equal times across commands ({ties})"
    );
}
