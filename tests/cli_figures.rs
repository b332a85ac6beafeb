//! The figures of `snn run` for a network that is not the paper's controller, on a short run:
//! time ticks at round values with the decimals they need, the motor legend naming the tap's
//! population, long population names kept inside the label areas, command switches marked on
//! the time axis, and a settling plot without empty legends.

mod common;

use common::{run, write_file};

/// A small closed loop (the two-goal speed setter) with populations that have no place in the
/// paper's layout, one with a long name, and a switch command.
const NET: &str = r#"
const N = 2;
params {
    tau_mem = 20 ms;
}
pop sense[N];
pop sel[N];
pop drive[N] {
    tonic 800 Hz;
}
pop a_rather_long_population_name[3];
pop b[1];
pop extra[2];
sensor imu: gyro bins(N, 0 .. 2000) -> sense at 800 Hz;
command goal[N]: excite sel at 800 Hz;
command boost: excite extra at 800 Hz;
connect sel -> drive pairs(0 -> 1) -4;
motor wheel = count(drive, 100 ms) * 4.5 clamp 0 .. 100;
"#;

const SWITCHES: &str = r#"
[[event]]
at = "0 s"
switch = "boost"
on = true
[[event]]
at = "1.5 s"
switch = "boost"
on = false
"#;

/// The `<text>` elements of an SVG written by plotters: (opening tag, content).
fn texts(svg: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = svg.lines().collect();
    lines
        .windows(2)
        .filter(|w| w[0].starts_with("<text"))
        .map(|w| (w[0].to_string(), w[1].trim().to_string()))
        .collect()
}

/// Runs `NET` for 3 s with the experiment's `events`; returns the two figures' SVG texts.
fn figures(events: &str) -> (String, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("net.snn"), NET);
    let exp = write_file(
        dir.path().join("exp.toml"),
        format!("duration = \"3 s\"\nchip_seed = 1\nplant_seed = 4\n{events}"),
    );
    let out = dir.path().join("out");
    let (code, _, err) = run(&src, &exp, &out, &[]);
    assert_eq!(code, 0, "{err}");
    let read = |f: &str| std::fs::read_to_string(out.join(f)).expect(f);
    (read("figure.svg"), read("settling.svg"))
}

#[test]
fn a_short_run_of_another_network_gets_readable_figures() {
    let (run_svg, settling_svg) = figures(SWITCHES);
    let t = texts(&run_svg);
    let content: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
    // Time ticks of a 3 s run: 0, 0.5, ..., 3 (not "0 0 1 2 2 3").
    for tick in ["0.5", "1", "1.5", "2", "2.5", "3"] {
        assert!(content.contains(&tick), "no tick {tick}: {content:?}");
    }
    // The motor legend names the population the tap counts.
    assert!(
        content.contains(&"u = gain × drive spikes / window"),
        "{content:?}"
    );
    assert!(!run_svg.contains("Mr spikes"));
    // The long title does not fit its 60 px panel: it is written across the label area,
    // shortened, not rotated into its neighbours' titles; short ones stay rotated.
    let long: Vec<&(String, String)> = t.iter().filter(|x| x.1.starts_with("a_rather")).collect();
    assert!(!long.is_empty(), "{content:?}");
    for (tag, text) in &long {
        assert!(text.ends_with('…'), "{text}");
        assert!(!tag.contains("rotate"), "{tag}");
    }
    assert!(
        t.iter()
            .any(|(tag, text)| text == "sel" && tag.contains("rotate")),
        "{content:?}"
    );
    // The switch events are marked, at their times (1.5 s is halfway along the axis).
    // Time ticks are centred on their values; the marks' labels start at theirs.
    let x_of = |label: &str, anchor: &str| -> i32 {
        let (tag, _) = t
            .iter()
            .find(|x| x.1 == label && x.0.contains(&format!("text-anchor=\"{anchor}\"")))
            .unwrap_or_else(|| panic!("no {label}: {content:?}"));
        let x = tag.split("x=\"").nth(1).and_then(|r| r.split('"').next());
        x.and_then(|v| v.parse().ok()).expect("x")
    };
    let (on, off) = (x_of("boost on", "start"), x_of("boost off", "start"));
    let (zero, three) = (x_of("0", "middle"), x_of("3", "middle"));
    assert!((on - zero).abs() <= 5, "{on} vs {zero}");
    assert!(((off - zero) - (three - zero) / 2).abs() <= 5, "{off}");
    // No goal set: the settling plot says so, with neither axes nor an empty legend.
    let s = texts(&settling_svg);
    assert!(
        s.iter()
            .any(|x| x.1.starts_with("no goal steps in this run")),
        "{s:?}"
    );
    assert!(!settling_svg.contains("rising goals"));
    assert!(!settling_svg.contains("opacity=\"0.85\""), "a legend box");
}

#[test]
fn only_rising_steps_leave_the_falling_half_without_a_legend() {
    let (_, settling_svg) = figures("[[event]]\nat = \"0 s\"\nset = \"goal\"\nvalue = 1\n");
    let s = texts(&settling_svg);
    assert!(s.iter().any(|x| x.1 == "no falling goal steps"), "{s:?}");
    assert!(s.iter().any(|x| x.1.starts_with("goal 1 (goal 2")), "{s:?}");
    // One legend box (background and border), the rising half's.
    let boxes = settling_svg
        .lines()
        .filter(|l| l.starts_with("<rect") && l.contains("opacity=\"0.85\""))
        .count();
    assert_eq!(boxes, 1, "{settling_svg}");
    // Short steps (3 s): ticks at half seconds.
    assert!(s.iter().any(|x| x.1 == "0.5"), "{s:?}");
}
