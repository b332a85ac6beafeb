//! The results tables `snn run` and `snn demo` print on standard output: what was measured,
//! next to the paper's numbers for the demo. Pure functions of the summaries, so the tables are
//! tested on hand-made summaries; values that were not measured (a goal never reached) are
//! printed as such, never filled in.

use snn_runtime::PlantConfig;
use snn_runtime::profile::ChipProfile;
use snn_runtime::{HoldMetrics, StepMetrics, Summary};

use snn_runtime::suite::{BAND, median};

/// `1.23` or `—` for a time that was not measured.
fn secs(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |s| format!("{s:.2}"))
}

/// `x` rounded to an integer, without a negative zero.
fn units(x: f64) -> String {
    let r = x.round();
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The per-run table: one line per goal step, then holds, probes and speed.
pub fn run_table(title: &str, s: &Summary) -> String {
    let mut out = format!(
        "{title}: {:.1} s simulated in {:.2} s wall ({:.1}× real time), {} neurons, {} spikes{}\n",
        s.duration_s,
        s.wall_s,
        s.real_time_factor,
        s.neurons_used,
        s.spikes,
        if s.interrupted { " (interrupted)" } else { "" }
    );
    if !s.steps.is_empty() {
        out.push_str(
            "  step  at (s)  goal     reached  settling (s)  overshoot  gyro mean ± std\n",
        );
        for (k, st) in s.steps.iter().enumerate() {
            let from = st.from.map_or_else(|| "-".to_string(), |f| f.to_string());
            out.push_str(&format!(
                "  {:>4}  {:>6.1}  {:>8}  {:<7}  {:>12}  {:>9}  {:>6} ± {}\n",
                k + 1,
                st.t_s,
                format!("{from} -> {}", st.goal),
                yes_no(st.reached),
                secs(st.settling_s),
                units(st.overshoot),
                units(st.mean),
                units(st.std)
            ));
        }
    }
    for h in &s.holds {
        let goal = h.goal.map_or_else(|| "none".to_string(), |g| g.to_string());
        let recovery = match h.recovery_s {
            Some(r) if h.reached => format!("back in the goal bin {r:.2} s after release"),
            _ => "not back in the goal bin".to_string(),
        };
        out.push_str(&format!(
            "  hold {:.1}-{:.1} s (goal {goal}): motor command {} -> peak {}; {recovery}\n",
            h.start_s,
            h.start_s + h.length_s,
            h.command_before,
            h.command_peak
        ));
    }
    if let Some(open) = &s.open_loop {
        out.push_str("  open loop (no robot)\n  population  neurons   spikes  rate (Hz)\n");
        for p in &open.populations {
            out.push_str(&format!(
                "  {:<10}  {:>7}  {:>7}  {:>9.1}\n",
                p.name, p.neurons, p.spikes, p.rate_hz
            ));
        }
        for w in &open.probes {
            let rates: Vec<String> = w
                .populations
                .iter()
                .map(|p| format!("{} {:.1} Hz", p.name, p.rate_hz))
                .collect();
            out.push_str(&format!(
                "  probe {} at {:.1} s for {:.1} s: {}\n",
                w.name,
                w.start_s,
                w.length_s,
                rates.join(", ")
            ));
        }
    }
    for p in &s.probes {
        let result = match p.time_s {
            Some(t) if p.reached => format!("reached in {t:.2} s"),
            _ => "not reached".to_string(),
        };
        out.push_str(&format!(
            "  probe {} ({}) at {:.1} s: {result}\n",
            p.name, p.command, p.start_s
        ));
    }
    out
}

/// What the demo table needs besides the summaries.
pub struct DemoContext<'a> {
    /// The chip seed.
    pub chip: u64,
    /// The controller source path.
    pub source: String,
    /// The chip's profile at its default biases (the paper's figure).
    pub profile: &'a ChipProfile,
    /// The profile the controller was placed with, when it was measured under the controller's
    /// own biases (none: placed with `profile`).
    pub placed_with: Option<&'a ChipProfile>,
    /// Neurons the compiled image uses.
    pub neurons: usize,
    /// Wall time of the whole demo, s.
    pub total_wall_s: f64,
    /// Wall time of the three simulations (run side by side), s.
    pub sim_wall_s: f64,
}

fn settling(steps: &[&StepMetrics], rising: bool) -> String {
    let of: Vec<&&StepMetrics> = steps.iter().filter(|s| s.rising == rising).collect();
    let times: Vec<f64> = of.iter().filter_map(|s| s.settling_s).collect();
    match median(&times) {
        Some(m) => format!("{m:.2} s ({} of {} steps settled)", times.len(), of.len()),
        None => format!("none of {} steps settled", of.len()),
    }
}

/// One row of the demo table: the claim, the paper's number, ours.
type Row = (String, String, String);

fn row(what: &str, paper: &str, ours: String) -> Row {
    (what.into(), paper.into(), ours)
}

/// The rows of a run that did not produce a summary.
const FAILED: &str = "did not run (see the error above)";

/// The demo's table: the paper's numbers next to ours, one row per claim.
pub fn demo_table(ctx: &DemoContext<'_>, runs: &[(&str, Option<Summary>)]) -> String {
    let get = |name: &str| {
        runs.iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, s)| s.as_ref())
    };
    let mut rows = chip_rows(ctx);
    match get("sweep") {
        Some(s) => rows.extend(sweep_rows(s)),
        None => rows.push(row("sweep", "Fig. 3a", FAILED.into())),
    }
    match get("stop_and_go").map(|s| s.hold.as_ref()) {
        Some(Some(h)) => rows.extend(hold_rows(h)),
        Some(None) => rows.push(row(
            "stop-and-go",
            "Fig. 3b",
            "no hold in the experiment".into(),
        )),
        None => rows.push(row("stop-and-go", "Fig. 3b", FAILED.into())),
    }
    match get("learning") {
        Some(s) => rows.extend(learning_rows(s)),
        None => rows.push(row("learning", "Fig. 4", FAILED.into())),
    }
    let speeds: Vec<String> = runs
        .iter()
        .filter_map(|(n, s)| {
            s.as_ref()
                .map(|s| format!("{n} {:.0}×", s.real_time_factor))
        })
        .collect();
    rows.push(row(
        "real-time factor (runs side by side)",
        "1× (the chip)",
        if speeds.is_empty() {
            "—".to_string()
        } else {
            speeds.join(", ")
        },
    ));
    let title = format!(
        "snn demo: {} on chip {}, 3 experiments; {:.1} s wall in total ({:.1} s simulating)\n\n",
        ctx.source, ctx.chip, ctx.total_wall_s, ctx.sim_wall_s
    );
    layout(title, &rows)
}

/// The chip's rows: its mismatch, the neurons used and the plant's fluctuation.
fn chip_rows(ctx: &DemoContext<'_>) -> Vec<Row> {
    let rates = |p: &ChipProfile| {
        format!(
            "{:.1} ± {:.1} Hz ({} hot, {} dead)",
            p.mean_hz(),
            p.std_hz(),
            p.hot.len(),
            p.dead.len()
        )
    };
    let mut rows = vec![row(
        "mismatch (200 Hz input, 2 s, 256 neurons)",
        "94.7 ± 11.9 Hz",
        rates(ctx.profile),
    )];
    if let Some(placed) = ctx.placed_with {
        rows.push(row(
            "  the same under the controller's biases (placement)",
            "-",
            rates(placed),
        ));
    }
    rows.extend([
        row("neurons used", "< 100", ctx.neurons.to_string()),
        row(
            "gyro fluctuation, constant command",
            "84 units at 1012",
            format!(
                "{:.1} units at 1012 (plant model)",
                PlantConfig::default().noise_std(1012.0)
            ),
        ),
    ]);
    rows
}

/// The sweep's rows: goals reached, median settling, steady fluctuation.
fn sweep_rows(s: &Summary) -> Vec<Row> {
    let steps: Vec<&StepMetrics> = s.steps.iter().collect();
    let reached = steps.iter().filter(|s| s.reached).count();
    vec![
        row(
            "sweep: goals reached",
            "all",
            format!("{reached} of {}", steps.len()),
        ),
        row(
            "sweep: median settling, rising",
            "≈ 5 s",
            settling(&steps, true),
        ),
        row(
            "sweep: median settling, falling",
            "≈ 3 s",
            settling(&steps, false),
        ),
        // The paper's operating point (1012 units) lies in goal 2's bin, 800..1200: the
        // steady fluctuation pooled over every settled step there (the suite's band).
        row(
            "sweep: steady gyro std near 1012 units",
            "84 units",
            s.pooled_fluctuation(BAND.0, BAND.1).map_or_else(
                || "no settled step in 800..1200".to_string(),
                |f| {
                    format!(
                        "{:.0} units at {:.0}, plant alone {:.0}, ×{:.2} ({} step{} pooled)",
                        f.std,
                        f.mean,
                        f.plant_std,
                        f.std / f.plant_std,
                        f.steps,
                        if f.steps == 1 { "" } else { "s" }
                    )
                },
            ),
        ),
    ]
}

/// The stop-and-go rows: the motor during the hold and the recovery after it.
fn hold_rows(h: &HoldMetrics) -> Vec<Row> {
    vec![
        row(
            "stop-and-go: motor during the 8 s hold",
            "driven up",
            format!("{} -> peak {}", h.command_before, h.command_peak),
        ),
        row(
            "stop-and-go: back in the goal bin after",
            "recovers (≤ 5 s)",
            match h.recovery_s {
                Some(r) if h.reached => format!("{r:.2} s"),
                _ => "not recovered".to_string(),
            },
        ),
    ]
}

/// The learning rows: the learned commands' probes.
fn learning_rows(s: &Summary) -> Vec<Row> {
    let reached: Vec<f64> = s
        .probes
        .iter()
        .filter(|p| p.reached)
        .filter_map(|p| p.time_s)
        .collect();
    let in_time = reached.iter().filter(|&&t| t <= 1.0).count();
    vec![
        row(
            "learning: learned commands alone reach",
            "every goal",
            format!(
                "{} of {} goals ({in_time} within 1 s)",
                reached.len(),
                s.probes.len()
            ),
        ),
        row(
            "learning: median time to the goal bin",
            "≤ 1 s",
            median(&reached).map_or_else(|| "—".to_string(), |m| format!("{m:.2} s")),
        ),
    ]
}

/// `title`, then the rows in three aligned columns under `paper` and `ours`.
fn layout(title: String, rows: &[Row]) -> String {
    let w0 = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    let w1 = rows
        .iter()
        .map(|r| r.1.chars().count())
        .max()
        .unwrap_or(0)
        .max(5);
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
    let mut out = title;
    out.push_str(&format!("{}  {}  ours\n", pad("", w0), pad("paper", w1)));
    for (what, paper, ours) in rows {
        out.push_str(&format!("{}  {}  {ours}\n", pad(what, w0), pad(paper, w1)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn_runtime::{HoldMetrics, ProbeMetrics};

    fn step(t_s: f64, from: Option<usize>, goal: usize, settling: Option<f64>) -> StepMetrics {
        StepMetrics {
            t_s,
            from,
            goal,
            rising: from.is_none_or(|f| goal > f),
            reached: settling.is_some(),
            settling_s: settling,
            overshoot: 0.0,
            overshoot_bins: 0,
            mean: 200.0 + 400.0 * goal as f64,
            std: 60.0,
            length_s: 10.0,
            plant_std: Some(50.0),
        }
    }

    fn summary(steps: Vec<StepMetrics>) -> Summary {
        Summary {
            duration_s: 30.0,
            steps,
            hold: None,
            holds: vec![],
            probes: vec![],
            neurons_used: 96,
            spikes: 1000,
            wall_s: 1.0,
            real_time_factor: 30.0,
            interrupted: false,
            open_loop: None,
            plastic: Default::default(),
        }
    }

    #[test]
    fn the_run_table_shows_unreached_goals_as_such() {
        let mut s = summary(vec![
            step(0.0, None, 0, Some(0.5)),
            step(10.0, Some(0), 2, None),
        ]);
        s.holds.push(HoldMetrics {
            start_s: 16.0,
            length_s: 8.0,
            goal: Some(1),
            command_before: 20,
            command_peak: 100,
            reached: true,
            recovery_s: Some(2.25),
        });
        s.probes.push(ProbeMetrics {
            name: "learned_0".into(),
            command: "goal=0".into(),
            goal: Some(0),
            start_s: 60.0,
            reached: false,
            time_s: None,
        });
        let t = run_table("t", &s);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(
            lines[0],
            "t: 30.0 s simulated in 1.00 s wall (30.0× real time), 96 neurons, 1000 spikes"
        );
        assert!(lines[2].contains("-> 0") && lines[2].contains("yes") && lines[2].contains("0.50"));
        assert!(lines[3].contains("0 -> 2") && lines[3].contains("no") && lines[3].contains('—'));
        assert_eq!(
            lines[4],
            "  hold 16.0-24.0 s (goal 1): motor command 20 -> peak 100; back in the goal bin 2.25 s after release"
        );
        assert_eq!(
            lines[5],
            "  probe learned_0 (goal=0) at 60.0 s: not reached"
        );
    }

    #[test]
    fn the_demo_table_reports_measured_values_and_failures() {
        let profile = ChipProfile {
            chip_seed: 1,
            protocol: Default::default(),
            phase_seed: 1,
            bias_hash: String::new(),
            rates_hz: vec![90.0, 110.0],
            hot: vec![],
            dead: vec![],
        };
        let under = ChipProfile {
            rates_hz: vec![55.0, 65.0],
            ..profile.clone()
        };
        let ctx = DemoContext {
            chip: 1,
            source: "c.snn".into(),
            profile: &profile,
            placed_with: Some(&under),
            neurons: 96,
            total_wall_s: 10.0,
            sim_wall_s: 8.0,
        };
        let sweep = summary(vec![
            step(0.0, None, 1, Some(1.0)),
            step(10.0, Some(1), 2, Some(3.0)),
            step(20.0, Some(2), 1, None),
        ]);
        let t = demo_table(
            &ctx,
            &[
                ("sweep", Some(sweep)),
                ("stop_and_go", None),
                ("learning", None),
            ],
        );
        let row = |what: &str| {
            t.lines()
                .find(|l| l.starts_with(what))
                .unwrap_or_else(|| panic!("no row {what} in\n{t}"))
                .to_string()
        };
        assert!(
            row("mismatch").ends_with("100.0 ± 10.0 Hz (0 hot, 0 dead)"),
            "{t}"
        );
        assert!(
            row("  the same under the controller's biases")
                .ends_with("60.0 ± 5.0 Hz (0 hot, 0 dead)"),
            "{t}"
        );
        assert!(row("sweep: goals reached").ends_with("2 of 3"), "{t}");
        assert!(row("sweep: median settling, rising").ends_with("2.00 s (2 of 2 steps settled)"));
        assert!(row("sweep: median settling, falling").ends_with("none of 1 steps settled"));
        // Goal 2's step (mean 1000) is the one settled step in 800..1200.
        assert!(
            row("sweep: steady gyro std")
                .ends_with("60 units at 1000, plant alone 50, ×1.20 (1 step pooled)"),
            "{t}"
        );
        assert!(row("stop-and-go").ends_with("did not run (see the error above)"));
        assert!(row("real-time factor").ends_with("sweep 30×"));
    }
}
