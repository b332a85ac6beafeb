//! Hand-derivable golden cases of the emulated neuron and synapse (rolls-chip.md §3.1-3.2).

use snn_rolls::circuit::{self, I_0, Q_REF};
use snn_runtime::emu::{
    Chip, ChipConfig, MismatchSpec, OutEvent, Stimulus, bias_id, regular_train,
};

fn ideal(reference: bool) -> ChipConfig {
    let base = if reference {
        ChipConfig::reference()
    } else {
        ChipConfig::default()
    };
    ChipConfig {
        mismatch: MismatchSpec::none(),
        ..base
    }
}

fn run(chip: &mut Chip, t_us: u64) -> Vec<OutEvent> {
    let mut out = Vec::new();
    chip.run_until(t_us, &mut out);
    out
}

#[test]
fn no_input_stays_at_rest() {
    for reference in [false, true] {
        let mut chip = Chip::new(1, ideal(reference));
        assert!(run(&mut chip, 1_000_000).is_empty());
        for n in [0u8, 17, 255] {
            assert_eq!(chip.membrane(n), I_0);
            assert_eq!(chip.dpi_current(n, 3).expect("DPI class 3"), I_0);
        }
    }
}

#[test]
fn one_spike_gives_the_dpi_jump_and_exponential_decay() {
    let mut chip = Chip::new(1, ideal(false));
    let p = *chip.params();
    let d = p.dpi[3];
    let tau = circuit::tau_for(circuit::C_SYN[3], d.i_tau);
    let i_inf = d.i_th / d.i_tau * p.virt.exc; // row 515 has gain 1
    chip.push_stimulus(Stimulus {
        t_us: 1_000,
        addr: 515 * 256 + 9,
    })
    .expect("valid");
    // During the 1 ms pulse the current relaxes towards (I_th/I_τ) I_w from I_0.
    run(&mut chip, 1_500);
    let half = i_inf + (I_0 - i_inf) * (-0.5e-3 / tau).exp();
    assert!((chip.dpi_current(9, 3).expect("DPI class 3") / half - 1.0).abs() < 1e-9);
    run(&mut chip, 2_000);
    let peak = i_inf + (I_0 - i_inf) * (-1e-3 / tau).exp();
    let got = chip.dpi_current(9, 3).expect("DPI class 3");
    assert!((got / peak - 1.0).abs() < 1e-9, "{got} vs {peak}");
    // ≈ (I_th/I_τ) I_w t_pulse/τ: about 0.21 nA for the defaults (rolls-chip.md §4).
    assert!((0.19e-9..0.23e-9).contains(&peak), "{peak}");
    // Then it decays with τ: after one τ it is peak/e.
    let t_tau = 2_000 + (tau * 1e5).round() as u64 * 10;
    run(&mut chip, t_tau);
    let expect = peak * (-((t_tau - 2_000) as f64 * 1e-6) / tau).exp();
    assert!((chip.dpi_current(9, 3).expect("DPI class 3") / expect - 1.0).abs() < 1e-9);
    assert!(
        (chip.dpi_current(9, 3).expect("DPI class 3") / (peak / std::f64::consts::E) - 1.0).abs()
            < 0.01
    );
    // One spike alone does not make the neuron fire.
    assert!(run(&mut chip, 200_000).is_empty());

    // The reference (forward Euler at 10 µs) agrees to the Euler error, ≈ dt/(2τ) ≈ 0.05 %.
    let mut r = Chip::new(1, ideal(true));
    r.push_stimulus(Stimulus {
        t_us: 1_000,
        addr: 515 * 256 + 9,
    })
    .expect("valid");
    run(&mut r, 2_000);
    assert!((r.dpi_current(9, 3).expect("DPI class 3") / peak - 1.0).abs() < 2e-3);
}

#[test]
fn refractory_period_bounds_the_rate() {
    for reference in [false, true] {
        let mut chip = Chip::new(1, ideal(reference));
        // t_ref = 10 ms through IF_RFR1_N, and a drive far above threshold (3 rows at 800 Hz).
        chip.set_bias(bias_id::IF_RFR1_N, Q_REF / 10e-3)
            .expect("valid bias");
        for row in [513u32, 514, 515] {
            chip.push_stimuli(regular_train(row * 256, 800.0, 0.1, 0, 1_000_000))
                .expect("valid");
        }
        let out = run(&mut chip, 1_000_000);
        let n = out.len();
        assert!(n <= 100, "rate {n} Hz above 1/t_ref");
        assert!(n >= 60, "rate {n} Hz: the drive should nearly saturate");
        for w in out.windows(2) {
            assert!(w[1].t_us - w[0].t_us >= 10_000, "{w:?}");
        }
    }
}

#[test]
fn inhibition_silences() {
    for reference in [false, true] {
        let mut chip = Chip::new(1, ideal(reference));
        chip.push_stimuli(regular_train(515 * 256 + 4, 200.0, 0.0, 0, 1_000_000))
            .expect("valid");
        let alone = run(&mut chip, 1_000_000).len();
        assert!((85..=105).contains(&alone), "{alone}");
        chip.push_stimuli(regular_train(
            515 * 256 + 4,
            200.0,
            0.0,
            1_000_000,
            2_000_000,
        ))
        .expect("valid");
        chip.push_stimuli(regular_train(
            519 * 256 + 4,
            800.0,
            0.5,
            1_000_000,
            2_000_000,
        ))
        .expect("valid");
        let inhibited = run(&mut chip, 2_000_000).len();
        assert_eq!(inhibited, 0);
    }
}

#[test]
fn stimuli_are_validated() {
    let mut chip = Chip::new(1, ideal(false));
    assert!(
        chip.push_stimulus(Stimulus {
            t_us: 0,
            addr: 520 * 256
        })
        .is_err()
    );
    run(&mut chip, 1_000);
    let e = chip
        .push_stimulus(Stimulus { t_us: 500, addr: 0 })
        .expect_err("in the past");
    assert!(e.to_string().contains("before"), "{e}");
}
