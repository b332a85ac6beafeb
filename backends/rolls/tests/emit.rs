//! `emit`: a small compiled network to a checked image, and every design rule's error.

use snn_compiler::{
    AuxKind, ChipParam, Command, CommandKind, InputSource, LevelCurrents, MotorOutput, Network,
    PlaceStrategy, Placement, PlasticState, Polarity, PopRole, ProjectionKind, Quantized,
    RateStats, Sensor, Shape, Weight,
};
use snn_compiler::{NetworkInfo, validate};
use snn_lang::{Diagnostic, Span};
use snn_rolls::bias::id;
use snn_rolls::{BiasOrigin, ChipImage, LTP_CONNECT, LTP_HIGH, RouteSource};
use snn_rolls::{EmitMeta, emit};
use snn_rolls::{Rolls, TauSelect};
use snn_rolls::{circuit, text};

struct Compiled {
    net: Network,
    info: NetworkInfo,
    placement: Placement,
    quantized: Quantized,
}

fn sp(a: usize, b: usize) -> Span {
    Span::new(a, b)
}

/// goal[2] -> m[1x2] static (+2, -3), goal[0] -> m[0,1] plastic (high), a WTA pool neuron on
/// τ1, a tonic route, a sensor route, a command route, one motor tap and one param.
fn compiled() -> Compiled {
    let mut net = Network::new();
    let g = net.add_population("goal", Shape::D1(2), sp(0, 10), PopRole::Regular);
    let m = net.add_population("m", Shape::D2(1, 2), sp(11, 20), PopRole::Regular);
    let pool = net.add_population(
        "m.pool",
        Shape::D1(1),
        sp(21, 30),
        PopRole::Auxiliary(AuxKind::WtaPool),
    );
    net.populations[pool].settings.tau = snn_compiler::TauSelect::Alternative;
    let n = |net: &Network, p, i| net.neuron(p, i).unwrap_or_else(|| panic!("neuron {i}"));
    let (g0, g1, m0, m1, p0) = (
        n(&net, g, 0),
        n(&net, g, 1),
        n(&net, m, 0),
        n(&net, m, 1),
        n(&net, pool, 0),
    );
    let proj = net.add_projection("goal -> m", sp(40, 50), ProjectionKind::Pattern);
    net.connect(g0, m0, Weight::Level(2), proj);
    net.connect(g1, m1, Weight::Level(-3), proj);
    let plastic = net.add_projection("goal -> m (plastic)", sp(51, 60), ProjectionKind::Plastic);
    net.connect_plastic(g0, m1, Weight::Level(1), PlasticState::High, plastic);
    net.connect_plastic(g1, m1, Weight::Level(1), PlasticState::Low, plastic);
    let sensor = net.sensors.push(Sensor {
        name: "imu".into(),
        channel: "gyro".into(),
        lo: 0.0,
        hi: 2000.0,
        bins: 2,
        span: sp(61, 70),
    });
    let cmd = net.commands.push(Command {
        name: "goal_cmd".into(),
        kind: CommandKind::Select { size: 2 },
        span: sp(71, 80),
    });
    net.add_input(InputSource::Tonic, g0, Polarity::Exc, 400.0, sp(81, 85));
    net.add_input(
        InputSource::SensorBin { sensor, bin: 1 },
        m1,
        Polarity::Exc,
        800.0,
        sp(86, 90),
    );
    net.add_input(
        InputSource::Command {
            command: cmd,
            value: Some(1),
        },
        g1,
        Polarity::Inh,
        800.0,
        sp(91, 95),
    );
    net.add_input(InputSource::Tonic, p0, Polarity::Exc, 60.0, sp(96, 99));
    net.outputs.push(MotorOutput {
        name: "wheel".into(),
        neurons: vec![m0, m1],
        window_s: 0.1,
        gain: 4.0,
        offset: 0.0,
        clamp: Some((0.0, 100.0)),
        span: sp(100, 110),
    });
    net.params.push(ChipParam {
        name: "tau_mem".into(),
        value: 0.02,
        unit: "s".into(),
        span: sp(111, 125),
    });
    let info = match validate(&net, &Rolls::new()) {
        Ok(i) => i,
        Err(e) => panic!("{e:?}"),
    };
    let placement = Placement {
        phys: vec![5, 6, 100, 101, 255],
        strategy: PlaceStrategy::Mismatch,
        seed: 3,
        pops: Vec::new(),
        objective: 0.0,
        chip: RateStats::default(),
    };
    let quantized = Quantized {
        levels: vec![2, -3, 1, 1],
        exc: LevelCurrents {
            base: 1.0,
            branches: vec![1.0, 2.0],
        },
        inh: LevelCurrents {
            base: 1.5,
            branches: vec![1.0, 2.0],
        },
        reports: Vec::new(),
    };
    Compiled {
        net,
        info,
        placement,
        quantized,
    }
}

fn run(c: &Compiled) -> Result<ChipImage, Vec<Diagnostic>> {
    let meta = EmitMeta {
        source: "pop goal[2];".into(),
        profile_chip_id: "ideal".into(),
    };
    emit(&c.net, &c.info, &c.placement, &c.quantized, &meta)
}

fn errors(c: &Compiled) -> Vec<(String, String, Span)> {
    match run(c) {
        Ok(_) => panic!("emit accepted a broken input"),
        Err(ds) => ds
            .into_iter()
            .map(|d| (d.code.to_string(), d.message, d.primary.span))
            .collect(),
    }
}

#[test]
fn emits_latches_routes_taps_and_biases() {
    let c = compiled();
    let img = match run(&c) {
        Ok(i) => i,
        Err(e) => panic!("{e:?}"),
    };
    assert_eq!(img.stp_level(100, 5), 2);
    assert_eq!(img.stp_level(101, 6), -3);
    assert_eq!(img.stp.count_set(), 2);
    assert_eq!(img.ltp.get(101, 5), LTP_CONNECT | LTP_HIGH);
    assert_eq!(img.ltp.get(101, 6), LTP_CONNECT);
    assert_eq!(img.neurons_used(), 5);
    assert_eq!(img.neurons[255].tau, TauSelect::Alternative);
    assert_eq!(img.routes.len(), 4);
    assert_eq!((img.routes[0].neuron, img.routes[0].row), (5, 512));
    assert_eq!(
        img.routes[2].source,
        RouteSource::Command {
            command: "goal_cmd".into(),
            value: Some(1)
        }
    );
    assert_eq!((img.routes[2].neuron, img.routes[2].row), (6, 516));
    assert_eq!(img.taps[0].neurons, vec![100, 101]);
    let exc = img.biases[usize::from(id::NPA_WEIGHT_EXC1_P)];
    assert_eq!((exc.current, exc.origin), (100e-9, BiasOrigin::Weights));
    let inh = img.biases[usize::from(id::NPA_WEIGHT_INH_N)];
    assert!((inh.current - 75e-9).abs() < 1e-18);
    let tau = img.biases[usize::from(id::IF_TAU2_N)];
    assert_eq!(tau.origin, BiasOrigin::Param);
    assert_eq!(tau.current, circuit::itau_for(circuit::C_MEM, 0.02));
    assert_eq!(
        img.meta.source_hash,
        *blake3::hash(b"pop goal[2];").as_bytes()
    );
    assert_eq!(img.meta.seed, 3);
    // Same inputs, same image, and its text form is stable.
    assert_eq!(run(&c).ok(), Some(img.clone()));
    insta::assert_snapshot!("emitted_small_network", text::to_text(&img));
}

#[test]
fn params_are_checked_at_their_span() {
    let mut c = compiled();
    c.net.params.push(ChipParam {
        name: "tau_men".into(),
        value: 0.02,
        unit: "s".into(),
        span: sp(200, 210),
    });
    c.net.params.push(ChipParam {
        name: "refractory".into(),
        value: 2.0,
        unit: "A".into(),
        span: sp(211, 220),
    });
    c.net.params.push(ChipParam {
        name: "tau_syn_exc".into(),
        value: -1.0,
        unit: "s".into(),
        span: sp(221, 230),
    });
    c.net.params.push(ChipParam {
        name: "NPA_WEIGHT_EXC_P".into(),
        value: 1e-9,
        unit: "A".into(),
        span: sp(231, 240),
    });
    let e = errors(&c);
    let codes: Vec<(&str, Span)> = e.iter().map(|(c, _, s)| (c.as_str(), *s)).collect();
    assert_eq!(
        codes,
        vec![
            ("E2005", sp(200, 210)),
            ("E2006", sp(211, 220)),
            ("E2007", sp(221, 230)),
            ("E2008", sp(231, 240))
        ]
    );
    assert_eq!(e[0].1, "unknown ROLLS param `tau_men`");
}

#[test]
fn raw_bias_params_and_gain_preserving_taus() {
    let mut c = compiled();
    c.net.params.push(ChipParam {
        name: "IF_DC_P".into(),
        value: 1e-10,
        unit: "A".into(),
        span: sp(0, 1),
    });
    c.net.params.push(ChipParam {
        name: "tau_syn_exc".into(),
        value: 0.02,
        unit: "s".into(),
        span: sp(0, 1),
    });
    let img = run(&c).unwrap_or_default();
    assert_eq!(img.biases[usize::from(id::IF_DC_P)].current, 1e-10);
    let tau = img.biases[usize::from(id::NPDPIE_TAU_P)].current;
    let thr = img.biases[usize::from(id::NPDPIE_THR_P)].current;
    assert_eq!(tau, circuit::itau_for(circuit::C_SYN[0], 0.02));
    assert!((thr / tau - 1.0).abs() < 1e-12, "gain 1 kept");
}

#[test]
fn levels_out_of_range_or_of_the_wrong_sign_are_rejected() {
    let mut c = compiled();
    c.quantized.levels = vec![5, 3, 1, 1];
    let e = errors(&c);
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].0, "E2002");
    assert_eq!(
        e[0].1,
        "synapse goal[0] -> m[0,0] has level 5: it must be + 1..=4"
    );
    assert_eq!(
        e[1].1,
        "synapse goal[1] -> m[0,1] has level 3: it must be - 1..=4"
    );
    assert_eq!(e[0].2, sp(40, 50));
}

#[test]
fn a_cell_written_twice_with_different_values_is_rejected() {
    let mut c = compiled();
    let proj = c
        .net
        .add_projection("again", sp(300, 310), ProjectionKind::Pattern);
    let (g0, m0) = (
        c.net.synapses.as_slice()[0].pre,
        c.net.synapses.as_slice()[0].post,
    );
    c.net.connect(g0, m0, Weight::Level(4), proj);
    c.quantized.levels.push(4);
    let e = match run(&c) {
        Ok(_) => panic!("conflict accepted"),
        Err(e) => e,
    };
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].code, "E2003");
    assert_eq!(e[0].primary.span, sp(300, 310));
    assert_eq!(e[0].secondary[0].span, sp(40, 50));
}

#[test]
fn placement_and_routes_outside_the_chip_are_rejected() {
    let mut c = compiled();
    c.placement.phys[1] = 5;
    c.placement.phys[2] = 300;
    let e = errors(&c);
    assert_eq!(
        e.iter().map(|x| x.0.as_str()).collect::<Vec<_>>(),
        vec!["E2001", "E2001"]
    );
    assert!(
        e[0].1
            .contains("goal[1] and goal[0] are both placed on physical neuron 5"),
        "{}",
        e[0].1
    );
    let mut c = compiled();
    c.info.input_rows[1] = 4;
    let e = errors(&c);
    assert_eq!(e[0].0, "E2004");
    assert_eq!(e[0].2, sp(86, 90));
}

#[test]
fn plastic_projections_must_share_the_one_potentiated_weight() {
    let mut c = compiled();
    let (pre, post) = (
        c.net.synapses.as_slice()[0].pre,
        c.net.synapses.as_slice()[1].pre,
    );
    let proj = c
        .net
        .add_projection("second plastic", sp(320, 330), ProjectionKind::Plastic);
    c.net
        .connect_plastic(pre, post, Weight::Level(3), PlasticState::Low, proj);
    c.quantized.levels.push(3);
    let e = errors(&c);
    assert_eq!(
        e,
        [(
            "E2010".to_string(),
            "plastic projections with different weights".to_string(),
            sp(320, 330)
        )]
    );
    // The same weight on a second projection is fine.
    let mut same = compiled();
    let proj = same
        .net
        .add_projection("second plastic", sp(320, 330), ProjectionKind::Plastic);
    same.net
        .connect_plastic(pre, post, Weight::Level(1), PlasticState::Low, proj);
    same.quantized.levels.push(1);
    assert!(run(&same).is_ok());
}

#[test]
fn a_command_with_two_rates_is_rejected_at_the_second_route() {
    // The sample with a route of value 0 of its command (value 1 runs at 800 Hz) at `rate`.
    let with_value_0_at = |rate: f64| {
        let mut c = compiled();
        let cmd = c
            .net
            .commands
            .iter()
            .map(|(h, _)| h)
            .next()
            .expect("one command");
        let goal = c
            .net
            .populations
            .iter()
            .map(|(h, _)| h)
            .next()
            .expect("goal");
        let g0 = c.net.neuron(goal, 0).expect("goal[0]");
        let source = InputSource::Command {
            command: cmd,
            value: Some(0),
        };
        c.net
            .add_input(source, g0, Polarity::Inh, rate, sp(130, 140));
        c.info = validate(&c.net, &Rolls::new()).expect("still valid");
        c
    };
    // Another rate: the host could not play it.
    let e = errors(&with_value_0_at(1600.0));
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "E2011");
    assert!(e[0].1.contains("800 Hz and at 1600 Hz"), "{}", e[0].1);
    assert_eq!(e[0].2, sp(130, 140));
    // The same rate again is fine.
    assert!(run(&with_value_0_at(800.0)).is_ok());
}
