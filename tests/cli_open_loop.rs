//! `snn run` of a network without sensor routes: an open-loop run, no robot; the schedule's
//! events drive the commands and the outputs are the same files (no settling plot).

mod common;

use std::path::Path;

use common::{assert_contains_all, names, run, write_file};

const NET: &str = "tests/fixtures/open_loop/tonic_switch.snn";
const EXP: &str = "tests/fixtures/open_loop/tonic_switch.toml";

/// Spikes of `population` in `[from, to)` seconds, from `spikes.csv`.
fn spikes_in(csv: &str, population: &str, from: f64, to: f64) -> usize {
    csv.lines()
        .skip(1)
        .filter(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let t: f64 = f[0].parse().expect("time");
            f[2] == population && t >= from && t < to
        })
        .count()
}

fn summary_without_wall_times(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    for k in ["wall_s", "real_time_factor"] {
        v.as_object_mut().expect("object").remove(k);
    }
    v
}

#[test]
fn a_network_without_sensor_or_motor_runs_open_loop_deterministically() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let (code, stdout, err) = run(Path::new(NET), Path::new(EXP), out, &["--chip", "1"]);
        assert_eq!(code, 0, "{err}");
        assert_contains_all(
            &stdout,
            &[
                "open loop (no robot)",
                "tonic",
                "driven",
                "probe on at 1.0 s",
            ],
        );
    }
    assert_eq!(
        names(&a),
        [
            "figure.png",
            "figure.svg",
            "image.rolls",
            "profile.toml",
            "spikes.csv",
            "summary.json",
            "trace.csv",
            "weights.csv"
        ]
    );
    for f in [
        "trace.csv",
        "spikes.csv",
        "figure.svg",
        "figure.png",
        "image.rolls",
    ] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert_eq!(x.expect("a"), y.expect("b"), "{f} differs between two runs");
    }
    assert_eq!(
        summary_without_wall_times(&a),
        summary_without_wall_times(&b)
    );

    // trace.csv: one row per 5 ms tick, the switch's value while it is on, the tonic drive's
    // command on from the start.
    let trace = std::fs::read_to_string(a.join("trace.csv")).expect("trace");
    let mut lines = trace.lines();
    assert_eq!(lines.next(), Some("time_s,drive_on,tonic"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 400);
    assert_eq!(rows[0], "0.000,,0");
    assert_eq!(rows[99], "0.495,,0");
    assert_eq!(rows[100], "0.500,0,0");
    assert_eq!(rows[299], "1.495,0,0");
    assert_eq!(rows[300], "1.500,,0");

    // spikes.csv: the tonic population fires throughout, the driven one only while switched on.
    let spikes = std::fs::read_to_string(a.join("spikes.csv")).expect("spikes");
    assert!(spikes_in(&spikes, "tonic", 0.0, 0.5) > 20, "{spikes}");
    assert!(spikes_in(&spikes, "tonic", 1.5, 2.0) > 20, "{spikes}");
    assert_eq!(spikes_in(&spikes, "driven", 0.0, 0.5), 0);
    assert!(spikes_in(&spikes, "driven", 0.6, 1.5) > 60);
    // A few spikes may trail the switch-off by a membrane time constant, not more.
    assert_eq!(spikes_in(&spikes, "driven", 1.6, 2.0), 0);

    // summary.json: no steps or holds; per-population counts agree with spikes.csv.
    let s = summary_without_wall_times(&a);
    assert_eq!(s["steps"], serde_json::json!([]));
    assert_eq!(s["holds"], serde_json::json!([]));
    assert_eq!(s["probes"], serde_json::json!([]));
    let pops = &s["open_loop"]["populations"];
    assert_eq!(pops[0]["name"], "tonic");
    assert_eq!(pops[0]["neurons"], 2);
    assert_eq!(
        pops[0]["spikes"],
        spikes_in(&spikes, "tonic", 0.0, 2.0) as u64
    );
    assert_eq!(
        pops[1]["spikes"],
        spikes_in(&spikes, "driven", 0.0, 2.0) as u64
    );
    let total = spikes.lines().count() - 1;
    assert_eq!(s["spikes"], total as u64);
    let probe = &s["open_loop"]["probes"][0];
    assert_eq!(probe["name"], "on");
    assert_eq!(probe["length_s"], 0.5);
    let driven = spikes_in(&spikes, "driven", 1.0, 1.5) as u64;
    assert_eq!(probe["populations"][1]["spikes"], driven);
    let rate = probe["populations"][1]["rate_hz"].as_f64().expect("rate");
    assert!((rate - driven as f64 / 1.5).abs() < 1e-9, "{rate}");

    // The figure: rasters and command states, no gyro panel, no motor panel.
    let svg = std::fs::read_to_string(a.join("figure.svg")).expect("svg");
    assert_contains_all(&svg, &["commands", "drive_on", "driven"]);
    assert!(!svg.contains("gyro"), "no gyro panel in open loop");
    assert!(
        !svg.contains("motor cmd"),
        "no motor panel without a motor tap"
    );
}

#[test]
fn robot_keys_in_an_open_loop_experiment_are_located_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = write_file(
        dir.path().join("robot.toml"),
        "duration = \"2 s\"\nplant_seed = 2\n[plant]\ntau_m = \"100 ms\"\n\n\
         [[event]]\nat = \"1 s\"\nhold = \"500 ms\"\n",
    );
    let out = dir.path().join("out");
    let (code, _, err) = run(Path::new(NET), &exp, &out, &["--chip", "1"]);
    assert_eq!(code, 1, "{err}");
    assert_contains_all(
        &err,
        &[
            "E4002",
            "`plant_seed` seeds the robot's noise, but the image has no sensor route,",
            "so the run is open loop: there is no robot",
            "robot.toml:2:1",
            "`[plant]` sets the simulated robot",
            "robot.toml:3:2",
            "`hold` holds the robot back",
            "robot.toml:8:8",
            "robot.toml: 3 errors",
        ],
    );
    assert!(
        !out.exists(),
        "nothing is written for a run that did not start"
    );
    // `--plant-seed` seeds a robot that an open-loop run does not have.
    let (code, _, err) = run(
        Path::new(NET),
        Path::new(EXP),
        &out,
        &["--chip", "1", "--plant-seed", "3"],
    );
    assert_eq!(code, 1, "{err}");
    assert_contains_all(&err, &["E4002", "`--plant-seed` seeds the robot's noise"]);
    assert!(!out.exists());
}
