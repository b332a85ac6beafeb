//! The learned state a run writes: `weights.csv` lists every plastic synapse of the image with
//! its initial and final state, and `summary.json`'s `"plastic"` counts them. The controller's
//! learning experiment (cut short) potentiates some synapses; with learning off none changes.

mod common;

use std::path::{Path, PathBuf};

use common::{compile_with, read};
use snn_compiler::{MismatchProfile, PlaceStrategy};
use snn_rolls::ChipImage;
use snn_runtime::Experiment;
use snn_runtime::FigureSpec;
use snn_runtime::Time;
use snn_runtime::session;
use snn_runtime::{PlasticCounts, Summary};

fn controller() -> ChipImage {
    let ideal = MismatchProfile::ideal("ideal", 256, 100.0);
    compile_with(
        &read("examples/controller.snn"),
        &ideal,
        PlaceStrategy::Mismatch,
    )
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("learned_state")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// One `weights.csv` row: (pre, pre_neuron, post, post_neuron, initial, final).
type Row = (String, u8, String, u8, String, String);

/// Runs the shipped experiment `file` for `secs` seconds into a folder and returns the
/// summary (read back from `summary.json`) and the rows of `weights.csv`.
fn run(file: &str, secs: u64) -> (Summary, Vec<Row>) {
    let img = controller();
    let mut exp = Experiment::parse(&read(&format!("examples/experiments/{file}"))).unwrap();
    exp.duration = Time::from_ms(secs * 1000);
    let dir = out_dir(file);
    let returned =
        session::run_experiment_to(&dir, &img, 1, &exp, &FigureSpec::paper(file), |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
    let summary: Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.plastic, returned.plastic);
    let csv = std::fs::read_to_string(dir.join("weights.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("pre,pre_neuron,post,post_neuron,initial,final")
    );
    let rows: Vec<Row> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "{l}");
            (
                f[0].to_string(),
                f[1].parse().unwrap(),
                f[2].to_string(),
                f[3].parse().unwrap(),
                f[4].to_string(),
                f[5].to_string(),
            )
        })
        .collect();
    // One row per plastic synapse of the image, both ends named after the neurons placed there.
    assert_eq!(rows.len(), img.ltp.count_set());
    let rev = img.reverse_map();
    for (pre, pre_n, post, post_n, initial, last) in &rows {
        assert_eq!(Some(pre.clone()), img.logical_name(&rev, *pre_n));
        assert_eq!(Some(post.clone()), img.logical_name(&rev, *post_n));
        assert!(
            pre.starts_with("learn[") && post.starts_with("mr["),
            "{pre} -> {post}"
        );
        // The controller's plastic synapses all start low.
        assert_eq!(initial, "low");
        assert!(last == "low" || last == "high", "{last}");
    }
    (summary, rows)
}

fn counts(rows: &[Row]) -> PlasticCounts {
    let high = rows.iter().filter(|r| r.5 == "high").count();
    PlasticCounts {
        high,
        low: rows.len() - high,
        changed: rows.iter().filter(|r| r.4 != r.5).count(),
    }
}

#[test]
fn the_learning_experiment_changes_synapses_and_weights_csv_lists_them() {
    // Learning on from 2 s, goal 0 then goal 1 from 12 s.
    let (summary, rows) = run("learning.toml", 14);
    assert!(summary.plastic.changed > 0, "{:?}", summary.plastic);
    assert_eq!(summary.plastic, counts(&rows));
}

#[test]
fn with_learning_off_no_synapse_changes() {
    let (summary, rows) = run("sweep.toml", 6);
    assert_eq!(
        summary.plastic,
        PlasticCounts {
            high: 0,
            low: rows.len(),
            changed: 0
        }
    );
    assert!(!rows.is_empty());
}
