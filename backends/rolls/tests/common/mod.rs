//! A small hand-made image shared by the format tests: 4 populations (one 2-D, one auxiliary),
//! a few synapses on both arrays, routes of every source kind, one tap, two param biases.

#![allow(dead_code)]

use snn_rolls::bias::id;
use snn_rolls::{
    BiasOrigin, BiasSetting, ChipImage, CommandKind, CommandSpec, LTP_CONNECT, LTP_HIGH, PopShape,
    PopulationMap, Route, RouteSource, SensorSpec, Strategy, Tap, stp_bits,
};
use snn_rolls::{StpLevel, TauSelect};

fn level(l: i8) -> u8 {
    stp_bits(StpLevel::from_level(l).unwrap_or_default(), false)
}

/// The sample image.
pub fn sample() -> ChipImage {
    let mut img = ChipImage::new();
    img.meta.compiler_version = "0.1.0".into();
    img.meta.source_hash = *blake3::hash(b"net sample").as_bytes();
    img.meta.profile_chip_id = "chip-a".into();
    img.meta.seed = 7;
    img.meta.placement = Strategy::Mismatch;
    let pops: [(&str, PopShape, &[u8], bool); 4] = [
        ("goal", PopShape::D1(3), &[10, 11, 12], false),
        ("fb", PopShape::D1(3), &[20, 22, 21], false),
        ("m", PopShape::D2(2, 2), &[30, 31, 33, 32], false),
        ("m.pool", PopShape::D1(1), &[40], true),
    ];
    for (name, shape, phys, auxiliary) in pops {
        for &n in phys {
            img.neurons[usize::from(n)].used = true;
        }
        img.meta.populations.push(PopulationMap {
            name: name.into(),
            shape,
            phys: phys.to_vec(),
            auxiliary,
        });
    }
    img.neurons[40].tau = TauSelect::Alternative;
    img.neurons[255].tau = TauSelect::Alternative;
    // fb -> m excitatory levels 1..4, m -> pool +2, pool -> m inhibitory -3.
    img.stp.set(30, 20, level(1));
    img.stp.set(31, 22, level(2));
    img.stp.set(33, 21, level(3));
    img.stp.set(32, 20, level(4));
    for m in [30, 31, 32, 33] {
        img.stp.set(40, m, level(2));
        img.stp.set(m, 40, level(-3));
    }
    // goal -> m plastic, all connected, one initially high.
    for g in [10, 11, 12] {
        for m in [30, 31, 32, 33] {
            img.ltp.set(m, g, LTP_CONNECT);
        }
    }
    img.ltp.set(31, 11, LTP_CONNECT | LTP_HIGH);
    for (bias, current) in [(id::VA_EXC_N, 2.2e-9), (id::IF_DC_P, 0.0)] {
        if let Some(b) = BiasSetting::for_current(bias, current, BiasOrigin::Param) {
            img.biases[usize::from(bias)] = b;
        }
    }
    img.sensors.push(SensorSpec {
        name: "gyro".into(),
        channel: "gyro".into(),
        lo: 0.0,
        hi: 2024.0,
        bins: 3,
    });
    img.commands.push(CommandSpec {
        name: "goal".into(),
        kind: CommandKind::Select(3),
    });
    img.commands.push(CommandSpec {
        name: "learn".into(),
        kind: CommandKind::Switch,
    });
    for (g, n) in [10u8, 11, 12].into_iter().enumerate() {
        img.routes.push(Route {
            source: RouteSource::Tonic,
            neuron: n,
            row: 512,
            rate_hz: 800.0,
        });
        img.routes.push(Route {
            source: RouteSource::Command {
                command: "goal".into(),
                value: Some(g as u32),
            },
            neuron: n,
            row: 516,
            rate_hz: 800.0,
        });
    }
    for (b, n) in [20u8, 22, 21].into_iter().enumerate() {
        img.routes.push(Route {
            source: RouteSource::Sensor {
                sensor: "gyro".into(),
                bin: b as u32,
            },
            neuron: n,
            row: 515,
            rate_hz: 800.0,
        });
    }
    img.routes.push(Route {
        source: RouteSource::Command {
            command: "learn".into(),
            value: None,
        },
        neuron: 40,
        row: 513,
        rate_hz: 120.5,
    });
    img.taps.push(Tap {
        motor: "speed".into(),
        neurons: vec![30, 31, 33, 32],
        window_s: 0.1,
        gain: 2.5,
        offset: 0.0,
        clamp: Some((0.0, 100.0)),
    });
    img
}
