//! Figures of a run: the paper's Fig. 3a layout and a settling plot, as PNG and SVG.
//!
//! One generic drawing function per figure, over any plotters `DrawingBackend`, called once with
//! the bitmap backend (PNG) and once with the SVG backend, so both files show the same drawing.
//! Text uses DejaVu Sans, embedded from the `dejavu` crate and registered with plotters' `ab_glyph`
//! renderer: no system fonts are needed (`crates.md` §8).
//!
//! **Run figure** (`figure.png/.svg`), stacked panels on one time axis, as in Glatz et al. Fig. 3a:
//! one spike raster per population group (goal, feedback, delta, results, Ms, Mr, ... given as
//! data in [`FigureSpec`]), the gyro trace with the goal bin shaded (holds in red, probes in
//! orange, learning-enabled periods as a blue strip) after the first group, and the motor command
//! at the bottom. **Settling plot** (`settling.png/.svg`): the gyro (100 ms means) of every goal
//! step, aligned at the goal change, rising steps left and falling steps right, the goal bins as
//! bands and each step's settling time as a dot.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use serde::{Deserialize, Serialize};

use crate::experiment::ImageDescription;
use crate::metrics::Summary;
use crate::trace::{Trace, write_atomic, write_atomic_with};

/// A raster panel: populations stacked top to bottom, each with its colour.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelGroup {
    /// Panel title (y axis).
    pub title: String,
    /// `(population name, RGB colour)`; populations the image lacks are skipped.
    pub populations: Vec<(String, [u8; 3])>,
}

/// What the run figure shows.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Title above the figure.
    pub title: String,
    /// Raster panels, top to bottom (the gyro panel goes after the first).
    pub groups: Vec<PanelGroup>,
    /// Width in pixels.
    pub width: u32,
}

impl FigureSpec {
    /// The paper's panels for the controller's population names
    /// (`G`, `F`, `Dp`/`Dm`, `Rp`/`Rm`, `Ms`, `Mr`, `L`).
    pub fn paper(title: &str) -> FigureSpec {
        let g = |t: &str, p: &[(&str, [u8; 3])]| PanelGroup {
            title: t.into(),
            populations: p.iter().map(|(n, c)| (n.to_string(), *c)).collect(),
        };
        FigureSpec {
            title: title.into(),
            groups: vec![
                g("goal", &[("G", [31, 119, 180])]),
                g("feedback", &[("F", [44, 160, 44])]),
                g("delta", &[("Dp", [214, 39, 40]), ("Dm", [148, 103, 189])]),
                g("result", &[("Rp", [214, 39, 40]), ("Rm", [148, 103, 189])]),
                g("learn", &[("L", [23, 190, 207])]),
                g("Ms", &[("Ms", [255, 127, 14])]),
                g("Mr", &[("Mr", [140, 86, 75])]),
            ],
            width: 1400,
        }
    }
}

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed.
    #[error("drawing {file}: {message}")]
    Draw {
        /// The file being drawn.
        file: String,
        /// The backend's message.
        message: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans once; later calls are free.
fn register_font() {
    static DONE: OnceLock<bool> = OnceLock::new();
    DONE.get_or_init(|| {
        // DejaVu Sans is a valid font; a failure would only leave text unrendered.
        register_font_bytes()
    });
}

fn register_font_bytes() -> bool {
    plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// One resolved raster row block: a population's neurons with its colour.
struct RasterPop {
    name: String,
    color: RGBColor,
    neurons: Vec<u8>,
}

fn resolve(spec: &FigureSpec, image: &ImageDescription) -> Vec<(String, Vec<RasterPop>)> {
    spec.groups
        .iter()
        .filter_map(|g| {
            let pops: Vec<RasterPop> = g
                .populations
                .iter()
                .filter_map(|(name, c)| {
                    image
                        .populations
                        .iter()
                        .find(|p| &p.name == name)
                        .map(|p| RasterPop {
                            name: name.clone(),
                            color: RGBColor(c[0], c[1], c[2]),
                            neurons: p.neurons.clone(),
                        })
                })
                .collect();
            (!pops.is_empty()).then(|| (g.title.clone(), pops))
        })
        .collect()
}

fn secs(us: u64) -> f64 {
    us as f64 * 1e-6
}

/// Time segments `(t0, t1, goal)` of constant goal.
fn goal_segments(trace: &Trace) -> Vec<(f64, f64, Option<usize>)> {
    let mut out: Vec<(f64, f64, Option<usize>)> = Vec::new();
    let mut prev_t = 0.0;
    for r in &trace.rows {
        let t = secs(r.t_us);
        match out.last_mut() {
            Some(last) if last.2 == r.goal => last.1 = t,
            _ => out.push((prev_t, t, r.goal)),
        }
        prev_t = t;
    }
    out
}

/// 100 ms means of the gyro: `(window centre s, mean)`.
fn smoothed(trace: &Trace, window_us: u64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (mut k0, mut sum, mut n) = (u64::MAX, 0.0, 0usize);
    for r in &trace.rows {
        let k = r.t_us.saturating_sub(1) / window_us;
        if k != k0 && n > 0 {
            out.push((secs(k0 * window_us + window_us / 2), sum / n as f64));
            sum = 0.0;
            n = 0;
        }
        k0 = k;
        sum += f64::from(r.gyro);
        n += 1;
    }
    if n > 0 {
        out.push((secs(k0 * window_us + window_us / 2), sum / n as f64));
    }
    out
}

/// Draws the run figure on any backend.
pub fn draw_run<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    trace: &Trace,
    image: &ImageDescription,
    spec: &FigureSpec,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let groups = resolve(spec, image);
    let t_end = secs(trace.duration_us).max(0.1);
    let (title_area, mut rest) = root.split_vertically(40);
    title_area.titled(&spec.title, (FONT, 22))?;
    let raster_h = |g: &[RasterPop]| {
        let rows: usize = g.iter().map(|p| p.neurons.len()).sum();
        (rows as i32 * 6).clamp(60, 150)
    };
    let mut panels: Vec<(usize, i32)> = Vec::new(); // (kind, height): kind < groups.len() = raster
    for (k, g) in groups.iter().enumerate() {
        panels.push((k, raster_h(&g.1)));
        if k == 0 {
            panels.push((usize::MAX - 1, 220));
        }
    }
    if groups.is_empty() {
        panels.push((usize::MAX - 1, 220));
    }
    panels.push((usize::MAX, 150));
    let n_panels = panels.len();
    for (i, &(kind, h)) in panels.iter().enumerate() {
        let last = i + 1 == n_panels;
        let h = if last { h + 45 } else { h };
        let (area, below) = rest.split_vertically(h);
        rest = below;
        match kind {
            usize::MAX => draw_motor(&area, trace, t_end)?,
            k if k == usize::MAX - 1 => draw_gyro(&area, trace, t_end, last)?,
            k => draw_raster(&area, trace, &groups[k].0, &groups[k].1, t_end, last)?,
        }
    }
    root.present()
}

fn no_x_labels(_: &f64) -> String {
    String::new()
}

fn x_secs(v: &f64) -> String {
    format!("{v:.0}")
}

fn int_label(v: &f64) -> String {
    format!("{v:.0}")
}

fn draw_raster<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    trace: &Trace,
    title: &str,
    pops: &[RasterPop],
    t_end: f64,
    last: bool,
) -> DrawResult<DB> {
    let rows: usize = pops.iter().map(|p| p.neurons.len()).sum::<usize>().max(1);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(70)
        .margin_top(4)
        .y_label_area_size(80)
        .x_label_area_size(if last { 45 } else { 0 })
        .build_cartesian_2d(0f64..t_end, 0f64..rows as f64)?;
    let fmt: &dyn Fn(&f64) -> String = if last { &x_secs } else { &no_x_labels };
    chart
        .configure_mesh()
        .disable_mesh()
        .y_labels(0)
        .y_desc(title)
        .axis_desc_style((FONT, 16))
        .x_label_formatter(fmt)
        .label_style((FONT, 14))
        .draw()?;
    // Row of each neuron: the first population at the top, and within a population index 0 at
    // the bottom (so higher feedback bins and commands sit higher, like the gyro).
    let mut row_of = vec![None; 256];
    let mut row_color = vec![None; rows];
    let mut top = rows;
    for pop in pops {
        let bottom = top - pop.neurons.len();
        for (i, &n) in pop.neurons.iter().enumerate() {
            row_of[usize::from(n)].get_or_insert(bottom + i);
            row_color[bottom + i] = Some(pop.color);
        }
        top = bottom;
    }
    // Spikes are drawn per row and pixel column, and adjacent occupied columns merge into one
    // bar: identical at this resolution, and a neuron firing all the time costs one SVG element.
    let bucket = (t_end / f64::from(area.dim_in_pixel().0.max(1))).max(1e-6);
    let mut runs: Vec<Vec<(i64, i64)>> = vec![Vec::new(); rows];
    for &(t, n) in &trace.spikes {
        let Some(row) = row_of[usize::from(n)] else {
            continue;
        };
        let col = (secs(t) / bucket) as i64;
        match runs[row].last_mut() {
            Some(last) if col <= last.1 + 1 => last.1 = last.1.max(col),
            _ => runs[row].push((col, col)),
        }
    }
    for (row, row_runs) in runs.iter().enumerate() {
        let Some(color) = row_color[row] else {
            continue;
        };
        let y = row as f64;
        chart.draw_series(row_runs.iter().map(|&(c0, c1)| {
            let (a, b) = (c0 as f64 * bucket, (c1 + 1) as f64 * bucket);
            Rectangle::new([(a, y + 0.1), (b, y + 0.9)], color.filled())
        }))?;
    }
    // Population names in the right margin, separators between populations.
    let mut top = rows as f64;
    for pop in pops {
        let bottom = top - pop.neurons.len() as f64;
        let (x, y) = chart.backend_coord(&(t_end, (top + bottom) / 2.0));
        area.draw(&Text::new(
            pop.name.clone(),
            (
                x + 6 - area.get_base_pixel().0,
                y - 8 - area.get_base_pixel().1,
            ),
            (FONT, 15).into_font().color(&pop.color),
        ))?;
        if bottom > 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, bottom), (t_end, bottom)],
                BLACK.mix(0.25),
            )))?;
        }
        top = bottom;
    }
    Ok(())
}

fn draw_gyro<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    trace: &Trace,
    t_end: f64,
    last: bool,
) -> DrawResult<DB> {
    let y_max = trace.bins.last().map_or(2000.0, |b| b.1) * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(70)
        .margin_top(6)
        .y_label_area_size(80)
        .x_label_area_size(if last { 45 } else { 0 })
        .build_cartesian_2d(0f64..t_end, 0f64..y_max)?;
    let fmt: &dyn Fn(&f64) -> String = if last { &x_secs } else { &no_x_labels };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_labels(6)
        .y_label_formatter(&int_label)
        .max_light_lines(1)
        .y_desc("gyro (units)")
        .axis_desc_style((FONT, 16))
        .x_label_formatter(fmt)
        .label_style((FONT, 13))
        .light_line_style(BLACK.mix(0.06))
        .draw()?;
    let band = |a: f64, b: f64, lo: f64, hi: f64, c: RGBAColor| {
        Rectangle::new([(a, lo), (b, hi)], c.filled())
    };
    let red = RGBColor(214, 39, 40).mix(0.15);
    let orange = RGBColor(255, 127, 14).mix(0.18);
    let holds = chart.draw_series(
        trace
            .holds
            .iter()
            .map(|&(a, b)| band(secs(a), secs(b), 0.0, y_max, red)),
    )?;
    if !trace.holds.is_empty() {
        holds
            .label("hold")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], red.filled()));
    }
    let probes = chart.draw_series(trace.probes.iter().map(|p| {
        let a = secs(p.start_us);
        band(a, a + secs(p.length_us), 0.0, y_max, orange)
    }))?;
    if !trace.probes.is_empty() {
        probes
            .label("probe")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], orange.filled()));
    }
    let green = RGBColor(44, 160, 44).mix(0.22);
    chart
        .draw_series(goal_segments(trace).into_iter().filter_map(|(a, b, g)| {
            let (lo, hi) = *trace.bins.get(g?)?;
            Some(band(a, b, lo, hi, green))
        }))?
        .label("goal bin")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], green.filled()));
    // Learning-enabled periods: a strip along the top, like the paper's light-blue regions.
    let blue = RGBColor(23, 190, 207).mix(0.5);
    let mut on_since: Option<f64> = None;
    let mut strips = Vec::new();
    for &(t, on) in &trace.learning {
        match (on, on_since) {
            (true, None) => on_since = Some(secs(t)),
            (false, Some(a)) => {
                strips.push((a, secs(t)));
                on_since = None;
            }
            _ => {}
        }
    }
    if let Some(a) = on_since {
        strips.push((a, t_end));
    }
    let any_strip = !strips.is_empty();
    let learn = chart.draw_series(
        strips
            .into_iter()
            .map(|(a, b)| band(a, b, y_max * 0.96, y_max, blue)),
    )?;
    if any_strip {
        learn
            .label("learning on")
            .legend(move |(x, y)| Rectangle::new([(x, y - 3), (x + 14, y + 3)], blue.filled()));
    }
    let raw = trace.rows.iter().map(|r| (secs(r.t_us), f64::from(r.gyro)));
    chart
        .draw_series(LineSeries::new(raw, RGBColor(120, 120, 120).mix(0.45)))?
        .label("gyro (200 Hz)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], RGBColor(120, 120, 120)));
    chart
        .draw_series(LineSeries::new(
            smoothed(trace, 100_000),
            BLACK.stroke_width(2),
        ))?
        .label("100 ms mean")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 13))
        .draw()
}

fn draw_motor<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    trace: &Trace,
    t_end: f64,
) -> DrawResult<DB> {
    let u_max = trace.motor.iter().map(|m| m.command).max().unwrap_or(0);
    let y_max = (f64::from(u_max) * 1.15).max(10.0);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(70)
        .margin_top(6)
        .y_label_area_size(80)
        .x_label_area_size(45)
        .build_cartesian_2d(0f64..t_end, 0f64..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_labels(5)
        .y_label_formatter(&int_label)
        .max_light_lines(1)
        .y_desc("motor cmd")
        .x_desc("time (s)")
        .axis_desc_style((FONT, 16))
        .x_label_formatter(&x_secs)
        .label_style((FONT, 13))
        .light_line_style(BLACK.mix(0.06))
        .draw()?;
    // Step line: each command holds until the next window closes.
    let mut pts = Vec::with_capacity(trace.motor.len() * 2 + 1);
    let mut prev = 0.0;
    pts.push((0.0, 0.0));
    for m in &trace.motor {
        let t = secs(m.t_us);
        pts.push((t, prev));
        prev = f64::from(m.command);
        pts.push((t, prev));
    }
    let brown = RGBColor(140, 86, 75);
    chart
        .draw_series(LineSeries::new(pts, brown.stroke_width(2)))?
        .label("u = gain × Mr spikes / window")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], brown.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 13))
        .draw()
}

/// Per-step gyro curves aligned at the goal change: `(rising, goal, curve, settling)`.
type StepCurve = (bool, usize, Vec<(f64, f64)>, Option<f64>);

fn step_curves(trace: &Trace, summary: &Summary) -> Vec<StepCurve> {
    let sm = smoothed(trace, 100_000);
    summary
        .steps
        .iter()
        .map(|s| {
            let (a, b) = (s.t_s, s.t_s + s.length_s);
            let curve = sm
                .iter()
                .filter(|p| p.0 >= a && p.0 <= b)
                .map(|p| (p.0 - a, p.1))
                .collect();
            (s.rising, s.goal, curve, s.settling_s)
        })
        .collect()
}

/// A distinct colour per goal value.
fn goal_color(g: usize) -> RGBColor {
    const C: [RGBColor; 9] = [
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(23, 190, 207),
    ];
    C[g % C.len()]
}

/// Draws the settling plot on any backend.
pub fn draw_settling<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    trace: &Trace,
    summary: &Summary,
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(40);
    title_area.titled(title, (FONT, 22))?;
    let curves = step_curves(trace, summary);
    let mut lengths: Vec<f64> = summary.steps.iter().map(|s| s.length_s).collect();
    lengths.sort_by(f64::total_cmp);
    let len = lengths
        .get(lengths.len() / 2)
        .copied()
        .unwrap_or(1.0)
        .max(1.0);
    let y_max = trace.bins.last().map_or(2000.0, |b| b.1) * 1.1;
    let halves = body.split_evenly((1, 2));
    for (half, rising) in halves.iter().zip([true, false]) {
        let mut chart = ChartBuilder::on(half)
            .caption(
                if rising {
                    "rising goals"
                } else {
                    "falling goals"
                },
                (FONT, 17),
            )
            .margin(10)
            .y_label_area_size(65)
            .x_label_area_size(45)
            .build_cartesian_2d(0f64..len, 0f64..y_max)?;
        chart
            .configure_mesh()
            .y_desc("gyro (units, 100 ms mean)")
            .x_label_formatter(&int_label)
            .y_label_formatter(&int_label)
            .max_light_lines(1)
            .x_desc("time since goal change (s)")
            .axis_desc_style((FONT, 15))
            .label_style((FONT, 13))
            .light_line_style(BLACK.mix(0.05))
            .draw()?;
        for (b, &(lo, hi)) in trace.bins.iter().enumerate() {
            let c = goal_color(b).mix(0.10);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(0.0, lo), (len, hi)],
                c.filled(),
            )))?;
        }
        let mut labelled = [false; 64];
        for (_, goal, curve, settle) in curves.iter().filter(|c| c.0 == rising) {
            let c = goal_color(*goal);
            let shown = curve.iter().copied().filter(|p| p.0 <= len);
            let s = chart.draw_series(LineSeries::new(shown, c.stroke_width(2)))?;
            if !labelled[goal % 64] {
                labelled[goal % 64] = true;
                // Keyed by the goal's value, as in the experiment file, trace.csv,
                // summary.json and the run table; the paper numbers its goals from 1.
                let label = format!("goal {goal} (goal {} in the paper)", goal + 1);
                s.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2))
                });
            }
            if let Some(ts) = settle.filter(|&ts| ts <= len) {
                let y = curve
                    .iter()
                    .min_by(|a, b| (a.0 - ts).abs().total_cmp(&(b.0 - ts).abs()))
                    .map_or(0.0, |p| p.1);
                chart.draw_series(std::iter::once(Circle::new((ts, y), 5, c.filled())))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font((FONT, 13))
            .draw()?;
    }
    root.present()
}

fn draw_err<E: std::fmt::Debug>(file: &Path) -> impl FnOnce(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        file: file.display().to_string(),
        message: format!("{e:?}"),
    }
}

/// Writes `<stem>.png` and `<stem>.svg` with `draw` (atomically, like every output).
fn write_both(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    draw_png: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
    draw_svg: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    register_font();
    std::fs::create_dir_all(dir)?;
    let png = dir.join(format!("{stem}.png"));
    write_atomic_with(&png, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw_png(&root).map_err(draw_err(&png))
    })?;
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_svg(&root).map_err(draw_err(&svg_path))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;
    Ok(())
}

/// Height of the run figure for a spec and image (panels stack).
fn run_height(spec: &FigureSpec, image: &ImageDescription) -> u32 {
    let groups = resolve(spec, image);
    let rasters: i32 = groups
        .iter()
        .map(|g| {
            let rows: usize = g.1.iter().map(|p| p.neurons.len()).sum();
            (rows as i32 * 6).clamp(60, 150)
        })
        .sum();
    (40 + rasters + 220 + 150 + 45) as u32
}

/// Writes `figure.png` and `figure.svg` (the run figure) into `dir`.
pub fn write_run_figure(
    dir: &Path,
    trace: &Trace,
    image: &ImageDescription,
    spec: &FigureSpec,
) -> Result<(), PlotError> {
    let size = (spec.width.max(400), run_height(spec, image));
    write_both(
        dir,
        "figure",
        size,
        |root| draw_run(root, trace, image, spec).map_err(|e| format!("{e:?}")),
        |root| draw_run(root, trace, image, spec).map_err(|e| format!("{e:?}")),
    )
}

/// Writes `settling.png` and `settling.svg` into `dir`.
pub fn write_settling_figure(
    dir: &Path,
    trace: &Trace,
    summary: &Summary,
    title: &str,
) -> Result<(), PlotError> {
    write_both(
        dir,
        "settling",
        (1400, 560),
        |root| draw_settling(root, trace, summary, title).map_err(|e| format!("{e:?}")),
        |root| draw_settling(root, trace, summary, title).map_err(|e| format!("{e:?}")),
    )
}
