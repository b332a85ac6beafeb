//! The resolution beyond the paper (issue 7, item 6): the same `examples/controller.snn` with
//! `const N = 7;` and `const N = 9;`, the motor gain scaled to the bin width and the offset that
//! puts each command on its bin's centre (`docs/results.md`, "Resolution"), compiled for a chip
//! with that chip's profile and run on the resolution sweeps `sweep_n7.toml` / `sweep_n9.toml`.
//!
//! Measured (docs/results.md, chips 1-3): N = 7 settles on every step with the steady speed a
//! median 12 units from the bin centres; N = 9 fits the chip (251 neurons) and settles on 41 of
//! 51 steps (12 of 17 on chip 1), its 222-unit bins being about twice the plant's noise.

mod common;

use common::{compile_source_for, read};
use snn_compiler::PlaceStrategy;
use snn_runtime::Experiment;
use snn_runtime::Summary;
use snn_runtime::session;

/// The controller at resolution `n`: gain W / 640 (two Mr neurons per level at about 80 Hz,
/// W = 2000 / n) and offset (200 - W / 2) / 40, as in docs/results.md.
fn controller_at(n: u32) -> String {
    let src = read("examples/controller.snn");
    let w = 2000.0 / f64::from(n);
    let motor = "count(mr, 100 ms) * 0.625 clamp";
    assert!(src.contains("const N = 5;") && src.contains(motor));
    src.replace("const N = 5;", &format!("const N = {n};"))
        .replace(
            motor,
            &format!(
                "count(mr, 100 ms) * {:.4} + {:.2} clamp",
                w / 640.0,
                (200.0 - w / 2.0) / 40.0
            ),
        )
}

fn sweep(n: u32, chip: u64) -> (Summary, usize) {
    let img = compile_source_for(&controller_at(n), chip, PlaceStrategy::Mismatch);
    let neurons = img.meta.populations.iter().map(|p| p.phys.len()).sum();
    let file = read(&format!("examples/experiments/sweep_n{n}.toml"));
    let exp = Experiment::parse(&file).expect("valid experiment");
    let out = session::run_experiment_quiet(&img, chip, &exp).expect("runs");
    (out.summary(&exp, neurons), neurons)
}

/// |steady mean - bin centre| of the reached steps below the open top bin.
fn errors(s: &Summary, n: u32) -> Vec<f64> {
    let w = 2000.0 / f64::from(n);
    let mut e: Vec<f64> = s
        .steps
        .iter()
        .filter(|st| st.reached && st.goal + 1 < n as usize)
        .map(|st| (st.mean - w * (st.goal as f64 + 0.5)).abs())
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

#[test]
fn at_n_7_every_step_settles_near_its_bin_centre() {
    for chip in [1, 2] {
        let (s, neurons) = sweep(7, chip);
        assert_eq!(neurons, 167);
        assert_eq!(s.steps.len(), 13, "chip {chip}");
        for st in &s.steps {
            assert!(
                st.reached,
                "chip {chip}: goal {} not reached: {st:?}",
                st.goal
            );
            if st.from.is_some() {
                let t = st.settling_s.expect("a reached step has settled");
                assert!(
                    t <= if st.rising { 5.0 } else { 3.0 },
                    "chip {chip}: {st:?}"
                );
            }
        }
        let e = errors(&s, 7);
        let median = e[e.len() / 2];
        // A bin is 286 units wide: the median within a sixth of it from the centre.
        assert!(median <= 48.0, "chip {chip}: steady errors {e:?}");
    }
}

#[test]
fn at_n_9_the_controller_fits_runs_and_settles_on_most_steps() {
    let (s, neurons) = sweep(9, 1);
    assert_eq!(neurons, 251, "fits the 256-neuron chip");
    assert_eq!(s.steps.len(), 17);
    let reached = s.steps.iter().filter(|st| st.reached).count();
    assert!(
        reached >= 11,
        "{reached} of 17 steps reached: {:?}",
        s.steps
    );
    let e = errors(&s, 9);
    let median = e[e.len() / 2];
    // A bin is 222 units wide.
    assert!(median <= 37.0, "steady errors {e:?}");
    // The speed grows with the goal on the way up, each command its own level (nominally one
    // bin, 222 units, apart; measured at least 93).
    let up: Vec<f64> = s.steps[..9].iter().map(|st| st.mean).collect();
    assert!(up.windows(2).all(|w| w[1] > w[0] + 0.3 * 222.0), "{up:?}");
}
