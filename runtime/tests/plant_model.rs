//! Plant step response, calibration, noise statistics and hold-back against the formulas.

use snn_runtime::{HoldKind, Plant, PlantConfig, Time};

fn quiet() -> PlantConfig {
    PlantConfig {
        noise_add: 0.0,
        noise_speed: 0.0,
        ..PlantConfig::default()
    }
}

#[test]
fn calibration_puts_commands_on_bin_centres() {
    let cfg = PlantConfig::default();
    assert!(
        (cfg.units_per_step() - 40.0).abs() < 0.01,
        "{}",
        cfg.units_per_step()
    );
    for (u, want) in [
        (10, 200.0),
        (20, 600.0),
        (30, 1000.0),
        (40, 1400.0),
        (50, 1800.0),
    ] {
        assert!(
            (cfg.steady_gyro(u) - want).abs() < 0.2,
            "u={u}: {}",
            cfg.steady_gyro(u)
        );
    }
    // Dead zone and saturation.
    assert_eq!(cfg.steady_gyro(5), 0.0);
    assert_eq!(cfg.steady_gyro(-3), 0.0);
    assert_eq!(cfg.steady_gyro(250), cfg.steady_gyro(100));
    // Paper's operating point: 84 units of std at 1012 units.
    assert!(
        (cfg.noise_std(1012.0) - 84.0).abs() < 0.5,
        "{}",
        cfg.noise_std(1012.0)
    );
}

#[test]
fn step_response_is_first_order_after_the_latency() {
    let cfg = quiet();
    let mut p = Plant::new(&cfg, 1).unwrap();
    p.command(30);
    let final_units = cfg.steady_gyro(30);
    let tau = cfg.tau_m.secs();
    let lat = cfg.latency.secs();
    let mut checked = 0;
    for s in p.advance(2_000_000) {
        let t = s.t_us as f64 * 1e-6;
        let want = if t <= lat {
            0.0
        } else {
            final_units * (1.0 - (-(t - lat) / tau).exp())
        };
        assert!(
            (s.xyz[2] as f64 - want).abs() <= 0.51,
            "t={t}: {} vs {want}",
            s.xyz[2]
        );
        checked += 1;
    }
    assert_eq!(checked, 400, "200 Hz for 2 s");
    // One time constant after the latency: 63.2 %.
    let mut p = Plant::new(&cfg, 1).unwrap();
    p.command(30);
    p.advance(10_000 + 150_000);
    assert!((p.true_gyro() / final_units - 0.632).abs() < 0.002);
}

#[test]
fn commands_wait_for_the_latency() {
    let mut p = Plant::new(&quiet(), 1).unwrap();
    p.command(80);
    p.advance(10_000);
    assert_eq!(p.motor_command(), 0);
    assert_eq!(p.true_gyro(), 0.0);
    p.advance(11_000);
    assert_eq!(p.motor_command(), 80);
    p.command(500);
    p.advance(30_000);
    assert_eq!(p.motor_command(), 100, "clipped to the firmware limit");
}

#[test]
fn noise_matches_the_paper_at_the_operating_point() {
    let cfg = PlantConfig::default();
    let mut p = Plant::new(&cfg, 7).unwrap();
    p.command(30);
    p.advance(2_000_000); // settle
    let xs: Vec<f64> = p
        .advance(62_000_000)
        .iter()
        .map(|s| s.xyz[2] as f64)
        .collect();
    assert_eq!(xs.len(), 12_000, "one minute at 200 Hz");
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let want = cfg.noise_std(1000.0);
    // Low-passed vibration (τ = 20 ms) has ≈ 1/9 as many independent samples; 5 % bounds.
    assert!((mean - 1000.0).abs() < 8.0, "mean {mean}");
    assert!((std / want - 1.0).abs() < 0.05, "std {std} vs {want}");
    // Lag-1 correlation of the vibration part: a·var_v / var_total.
    let a = (-5.0f64 / 20.0).exp();
    let var_v = (cfg.noise_speed * 1000.0).powi(2);
    let rho_want = a * var_v / want.powi(2);
    let c1 = xs
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (n - 1.0);
    let rho = c1 / std.powi(2);
    assert!((rho - rho_want).abs() < 0.05, "rho {rho} vs {rho_want}");
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let cfg = PlantConfig::default();
    let run = |seed| {
        let mut p = Plant::new(&cfg, seed).unwrap();
        p.command(40);
        p.advance(1_000_000)
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn stall_stops_the_robot_and_release_recovers() {
    let mut cfg = quiet();
    cfg.hold.kind = HoldKind::Stall;
    let mut p = Plant::new(&cfg, 1).unwrap();
    p.command(30);
    p.add_hold(2_000_000, 3_000_000);
    p.advance(2_000_000);
    assert!((p.true_gyro() - 1000.0).abs() < 1.0);
    assert_eq!(
        p.perturbation(2_050_000),
        0.5,
        "half way up the 100 ms ramp"
    );
    p.advance(3_000_000);
    assert!(p.true_gyro().abs() < 2.0, "stalled: {}", p.true_gyro());
    assert_eq!(p.perturbation(3_000_000), 1.0);
    p.advance(6_000_000);
    assert_eq!(p.perturbation(5_000_000), 0.0);
    assert!(
        (p.true_gyro() - 1000.0).abs() < 5.0,
        "released: {}",
        p.true_gyro()
    );
}

#[test]
fn drag_divides_the_steady_speed() {
    let mut cfg = quiet();
    cfg.hold.kind = HoldKind::Drag;
    cfg.hold.drag = 1.0;
    let mut p = Plant::new(&cfg, 1).unwrap();
    p.command(50);
    p.add_hold(0, 10_000_000);
    p.advance(3_000_000);
    assert!((p.true_gyro() - 900.0).abs() < 1.0, "{}", p.true_gyro());
}

#[test]
fn bad_config_is_rejected_with_the_field() {
    let cfg = PlantConfig {
        tau_m: Time(0),
        ..PlantConfig::default()
    };
    let err = Plant::new(&cfg, 1).unwrap_err();
    assert_eq!(err.field, "tau_m");
    assert_eq!(Time::parse("500 ms"), Ok(Time(500_000)));
    assert_eq!(Time::parse("1.5s"), Ok(Time(1_500_000)));
    assert!(
        Time::parse("3 hours")
            .unwrap_err()
            .to_string()
            .contains("unknown time unit")
    );
    assert!(
        Time::parse("16")
            .unwrap_err()
            .to_string()
            .contains("no unit")
    );
}

mod properties {
    use proptest::prelude::*;
    use snn_runtime::Time;

    proptest! {
        /// Display and parse agree for every time.
        #[test]
        fn time_display_parses_back(us in 0u64..10_000_000_000) {
            let t = Time(us);
            prop_assert_eq!(Time::parse(&t.to_string()), Ok(t));
        }

        /// The steady gyro is odd, monotonic and saturates at the firmware limit.
        #[test]
        fn steady_gyro_is_monotonic(u in -300i32..300) {
            let cfg = snn_runtime::PlantConfig::default();
            prop_assert!(cfg.steady_gyro(u) <= cfg.steady_gyro(u + 1));
            prop_assert!((cfg.steady_gyro(u) + cfg.steady_gyro(-u)).abs() < 1e-9);
            prop_assert!(cfg.steady_gyro(u).abs() <= cfg.steady_gyro(100) + 1e-9);
        }
    }
}
