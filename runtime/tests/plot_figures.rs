//! The run figure and the settling plot are produced, decode, and carry the expected labels.

use snn_runtime::SimPushbot;
use snn_runtime::summarize;
use snn_runtime::{ChipError, SpikingChip};
use snn_runtime::{Experiment, ImageDescription, PopulationDesc, Runner};
use snn_runtime::{FigureSpec, write_run_figure, write_settling_figure};

#[path = "common/fake_law.rs"]
mod fake_law;
use fake_law::Law;

/// Populations: G 0..5, F 5..10, Dp 10..15, Dm 15..19, Ms 20..25, Mr 30..35.
const G: u8 = 0;
const F: u8 = 5;
const DP: u8 = 10;
const DM: u8 = 15;
const MS: u8 = 20;
const MR: u8 = 30;

/// A fake controller that fires like the paper's populations: tonic goal neurons except the
/// inhibited one, the stimulated feedback neuron, the delta neuron for the difference, the Ms
/// neuron of the command level and Mr[0..=m]; the level steps towards the goal every 400 ms.
struct FakeController(Law);

impl SpikingChip for FakeController {
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        let law = &mut self.0;
        law.read(stimuli, F, G);
        while law.t < until_us {
            let t = law.t;
            if t.is_multiple_of(10_000) {
                for k in 0..5 {
                    if Some(k) != law.g {
                        out.push((t + 300 * k as u64, G + k as u8));
                    }
                }
                if let Some(f) = law.f {
                    out.push((t + 1_000, F + f as u8));
                }
                if let (Some(f), Some(g)) = (law.f, law.g) {
                    let d = if g >= f {
                        DP + (g - f) as u8
                    } else {
                        DM + (f - g - 1) as u8
                    };
                    out.push((t + 2_000, d));
                }
                out.push((t + 3_000, MS + law.m as u8));
                for j in 0..=law.m {
                    out.push((t + 4_000 + 500 * j as u64, MR + j as u8));
                }
            }
            law.tick();
        }
        out.sort_by_key(|s| s.0);
        Ok(())
    }
    fn set_learning(&mut self, _: bool) {}
}

fn image() -> ImageDescription {
    let pop = |name: &str, a: u8, n: u8| PopulationDesc {
        name: name.into(),
        neurons: (a..a + n).collect(),
    };
    fake_law::image(
        vec![
            pop("G", G, 5),
            pop("F", F, 5),
            pop("Dp", DP, 5),
            pop("Dm", DM, 4),
            pop("Ms", MS, 5),
            pop("Mr", MR, 5),
        ],
        F,
        G,
        MR,
    )
}

const EXP: &str = r#"
duration = "48 s"
plant_seed = 9
[[event]]
at = 0
learning = true
[[event]]
at = 0
set = "goal"
value = 0
[[event]]
at = 8
set = "goal"
value = 2
[[event]]
at = 16
set = "goal"
value = 4
[[event]]
at = 24
set = "goal"
value = 1
[[event]]
at = 30
hold = "5 s"
[[event]]
at = 40
probe = "p"
length = "8 s"
"#;

#[test]
fn figures_are_written_as_png_and_svg() {
    let exp = Experiment::parse(EXP).unwrap();
    let img = image();
    let mut chip = FakeController(Law::default());
    let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).unwrap();
    let out = Runner::new(&exp, &img).run(&mut chip, &mut robot).unwrap();
    let summary = summarize(
        &out.trace,
        &exp.metrics,
        img.neurons_used(),
        out.wall_s,
        false,
    );
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plot_figures");
    let _ = std::fs::remove_dir_all(&dir);
    let spec = FigureSpec::paper("fake controller: goal steps, hold, probe");
    write_run_figure(&dir, &out.trace, &img, &spec).unwrap();
    write_settling_figure(&dir, &out.trace, &summary, "settling per goal step").unwrap();
    for stem in ["figure", "settling"] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert!(png.len() > 20_000, "{stem}.png is {} bytes", png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
        // IHDR: width and height.
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert!(w >= 1000 && h >= 500, "{stem}: {w}x{h}");
    }
    // Each SVG names its labels in text.
    let svg_with = |file: &str, labels: &[&str]| {
        let svg = std::fs::read_to_string(dir.join(file)).unwrap();
        for label in labels {
            assert!(svg.contains(label), "{file} lacks {label}");
        }
        svg
    };
    let svg = svg_with(
        "figure.svg",
        &[
            "gyro (units)",
            "goal",
            "feedback",
            "delta",
            "Ms",
            "Mr",
            "motor cmd",
            "time (s)",
            "goal bin",
            "Dm",
        ],
    );
    assert!(
        !svg.contains(">result<"),
        "groups whose populations are absent are skipped"
    );
    svg_with(
        "settling.svg",
        &[
            "rising goals",
            "falling goals",
            "goal 3",
            "goal 5",
            "time since goal change (s)",
        ],
    );
    // No temporary files left behind.
    let n = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(n, 4);
}
