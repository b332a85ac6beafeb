//! `inspect` library functions: summary and JSON of the sample image, readable diffs.

mod common;

use snn_rolls::StpLevel;
use snn_rolls::bias::id;
use snn_rolls::inspect::{diff, summary, to_json};
use snn_rolls::{BiasOrigin, BiasSetting, LTP_CONNECT, LTP_HIGH, stp_bits};

#[test]
fn summary_of_the_sample() {
    insta::assert_snapshot!("sample_summary", summary(&common::sample()));
}

#[test]
fn json_has_the_documented_fields() {
    let img = common::sample();
    let j = to_json(&img);
    assert_eq!(j["neurons_used"], 11);
    assert_eq!(j["populations"][2]["name"], "m");
    assert_eq!(j["populations"][2]["shape"], serde_json::json!([2, 2]));
    assert_eq!(j["populations"][2]["neurons"][2]["label"], "1,0");
    assert_eq!(j["populations"][2]["neurons"][2]["phys"], 33);
    let syn = j["synapses"].as_array().map_or(0, Vec::len);
    assert_eq!(syn, img.stp.count_set() + img.ltp.count_set());
    assert_eq!(j["synapses"][0]["pre"], 20);
    assert_eq!(j["synapses"][0]["post"], 30);
    assert_eq!(j["synapses"][0]["array"], "non-plastic");
    assert_eq!(j["synapses"][0]["level"], 1);
    assert_eq!(j["synapses"][0]["pre_name"], "fb[0]");
    let plastic = &j["synapses"][12];
    assert_eq!(
        (plastic["array"].as_str(), plastic["state"].as_str()),
        (Some("plastic"), Some("low"))
    );
    assert!(plastic["level"].is_null());
    assert_eq!(j["biases"].as_array().map_or(0, Vec::len), 67);
    assert_eq!(j["biases"][25]["name"], "VA_EXC_N");
    assert_eq!(j["biases"][25]["origin"], "param");
    assert_eq!(j["routes"][6]["source"]["kind"], "sensor");
    assert_eq!(j["taps"][0]["clamp"], serde_json::json!([0.0, 100.0]));
}

#[test]
fn diff_names_what_changed() {
    let a = common::sample();
    assert!(diff(&a, &a).is_empty());
    let mut b = a.clone();
    b.meta.seed = 8;
    b.stp.set(30, 20, 0);
    b.ltp.set(0, 1, LTP_CONNECT);
    b.routes[9].rate_hz = 200.0;
    if let Some(s) = BiasSetting::for_current(id::IF_DC_P, 1e-9, BiasOrigin::Param) {
        b.biases[usize::from(id::IF_DC_P)] = s;
    }
    assert_eq!(
        diff(&a, &b),
        vec![
            "changed bias 07 IF_DC_P: 0e0 A (coarse 7 fine 0 high normal p on, param) -> 1e-9 A \
             (coarse 4 fine 39 high normal p on, param)",
            "changed meta seed: 7 -> 8",
            "removed non-plastic 020 fb[0] -> 030 m[0,0]: level +1 (connect exc)",
            "added plastic 001 -> 000: connect low",
            "changed route command learn -> 40 m.pool[0] row 513: 120.5 Hz -> 200 Hz",
        ]
    );
}

#[test]
fn diff_names_the_populations_of_each_image() {
    let a = common::sample();
    let mut b = a.clone();
    // goal[0] and goal[1] swap physical neurons in `b`; the plastic cell 010 -> 031 changes.
    b.meta.populations[0].phys.swap(0, 1);
    b.ltp.set(31, 10, LTP_CONNECT | LTP_HIGH);
    b.ltp.set(30, 12, 0);
    b.stp.set(
        33,
        12,
        stp_bits(StpLevel::from_level(2).expect("level 2"), false),
    );
    let d = diff(&a, &b);
    assert_eq!(
        d,
        vec![
            "added non-plastic 012 goal[2] -> 033 m[1,0]: level +2 (connect exc w0)",
            "changed plastic 010 goal[0] -> 031 m[0,1] (in b: plastic 010 goal[1] -> 031 m[0,1]): \
             connect low -> connect high",
            "removed plastic 012 goal[2] -> 030 m[0,0]: connect low",
            "changed population goal: [3] on 10 11 12 -> [3] on 11 10 12",
        ]
    );
}
