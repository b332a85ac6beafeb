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
use crate::interface::MotorUpdate;
use crate::metrics::Summary;
use crate::output::{self, write_atomic, write_atomic_with};
use crate::trace::{OpenColumns, OpenRow, ProbeWindow, Recorder, Trace, TraceRow};

mod data;

pub use data::FigureData;
use data::*;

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

/// The top of a gyro axis for the sensor's bins: 10 % above the last bin's upper edge, within
/// `1..=Y_LIMIT` (2000 if the edges say nothing usable), so that any range draws.
fn y_top(bins: &[(f64, f64)]) -> f64 {
    let v = bins.last().map_or(2000.0, |b| b.1) * 1.1;
    if v.is_nan() || v < 1.0 {
        2000.0
    } else {
        v.min(Y_LIMIT)
    }
}

/// A value clamped into what an axis `0..top` draws (far outside: pinned; NaN: none).
fn clip(v: f64, top: f64) -> Option<f64> {
    (!v.is_nan()).then(|| v.clamp(-10.0 * top, 11.0 * top))
}

/// A band's `lo..hi` with its far-out edges pinned like [`clip`]; none if empty or not a number.
fn band_range(lo: f64, hi: f64, top: f64) -> Option<(f64, f64)> {
    if lo.is_nan() || hi.is_nan() {
        return None;
    }
    let (lo, hi) = (
        lo.clamp(-10.0 * top, 11.0 * top),
        hi.clamp(-10.0 * top, 11.0 * top),
    );
    (lo <= hi).then_some((lo, hi))
}

/// Draws the run figure on any backend.
pub fn draw_run<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    data: &FigureData,
    image: &ImageDescription,
    spec: &FigureSpec,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let groups = resolve(spec, image);
    let t_end = secs(data.duration_us).max(0.1);
    let (title_area, mut rest) = root.split_vertically(40);
    title_area.titled(&spec.title, (FONT, 22))?;
    let panels = run_panels(&groups, data);
    let n_panels = panels.len();
    let titles: Vec<&str> = panels
        .iter()
        .map(|&(kind, _)| match kind {
            usize::MAX => "motor cmd",
            k if k == usize::MAX - 1 => "gyro (units)",
            k if k == usize::MAX - 2 => "commands",
            k => groups[k].0.as_str(),
        })
        .collect();
    let heights: Vec<i32> = panels.iter().map(|p| p.1).collect();
    let rotated = rotated_titles(root, &titles, &heights);
    let marks: Vec<(f64, &str)> = data
        .marks
        .iter()
        .filter(|m| m.0 < data.duration_us)
        .map(|m| (secs(m.0), m.1.as_str()))
        .collect();
    for (i, &(kind, h)) in panels.iter().enumerate() {
        let last = i + 1 == n_panels;
        let h = if last { h + 45 } else { h };
        let (area, below) = rest.split_vertically(h);
        rest = below;
        match kind {
            usize::MAX => draw_motor(&area, data, &motor_source(image), t_end, &marks)?,
            k if k == usize::MAX - 1 => draw_gyro(&area, data, t_end, last)?,
            k if k == usize::MAX - 2 => draw_commands(&area, data, t_end, last)?,
            k => {
                let title = Title {
                    text: &groups[k].0,
                    rotated: rotated[i],
                };
                draw_raster(&area, data, title, &groups[k].1, t_end, last)?
            }
        }
        if !last {
            draw_mark_lines(&area, &marks, t_end)?;
        }
    }
    root.present()
}

/// A raster panel's title: along the y axis (rotated) where it fits, else written across the
/// label area, shortened to its width.
#[derive(Clone, Copy)]
struct Title<'a> {
    text: &'a str,
    rotated: bool,
}

const TITLE_FONT: u32 = 16;
/// Width of the y label area, px.
const Y_AREA: i32 = 80;
/// Right margin (population names), px.
const RIGHT_MARGIN: i32 = 70;

/// Which panel titles can be written along the y axis: a title longer than its panel is
/// centred on it and reaches into its neighbours, so it is rotated only if it stays clear of
/// the titles next to it (those that fit their panels are always rotated).
fn rotated_titles<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    titles: &[&str],
    heights: &[i32],
) -> Vec<bool> {
    let style: TextStyle = (FONT, TITLE_FONT).into();
    let len: Vec<i32> = titles
        .iter()
        .map(|t| {
            root.estimate_text_size(t, &style)
                .map_or(i32::MAX / 4, |s| s.0 as i32)
        })
        .collect();
    let mut top = 0;
    let spans: Vec<(i32, i32)> = heights
        .iter()
        .zip(&len)
        .map(|(&h, &l)| {
            let c = top + h / 2;
            top += h;
            (c - l / 2, c + l / 2)
        })
        .collect();
    let mut rotated: Vec<bool> = len.iter().zip(heights).map(|(l, h)| l <= h).collect();
    for i in 0..titles.len() {
        if rotated[i] {
            continue;
        }
        let (a, b) = spans[i];
        let clear = (0..titles.len()).filter(|&j| j != i).all(|j| {
            let (c, d) = spans[j];
            b + 4 <= c || d + 4 <= a
        });
        rotated[i] = clear && a >= 0 && b <= top;
    }
    rotated
}

/// `text` cut (with an ellipsis) to at most `width` px in `style`.
fn fit_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    width: i32,
) -> String {
    let fits = |t: &str| {
        area.estimate_text_size(t, style)
            .is_ok_and(|s| s.0 as i32 <= width)
    };
    if fits(text) {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for n in (1..chars.len()).rev() {
        let t: String = chars[..n].iter().chain(std::iter::once(&'…')).collect();
        if fits(&t) {
            return t;
        }
    }
    "…".into()
}

/// Faint vertical lines at the marked command events across a panel (not the last one).
fn draw_mark_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    marks: &[(f64, &str)],
    t_end: f64,
) -> DrawResult<DB> {
    if marks.is_empty() {
        return Ok(());
    }
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(RIGHT_MARGIN as u32)
        .margin_top(4)
        .y_label_area_size(Y_AREA as u32)
        .build_cartesian_2d(0f64..t_end, 0f64..1f64)?;
    chart.draw_series(
        marks
            .iter()
            .map(|&(t, _)| PathElement::new(vec![(t, 0.0), (t, 1.0)], MARK_COLOR.mix(0.5))),
    )?;
    Ok(())
}

const MARK_COLOR: RGBColor = RGBColor(90, 90, 90);

fn no_x_labels(_: &f64) -> String {
    String::new()
}

/// A tick label with as many decimals as the tick needs: the axes put ticks at round values
/// (0, 0.5, 1 on a short run; 0, 10, 20 on a long one), so trailing zeros are dropped.
fn tick_label(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s.as_str()
    };
    if s == "-0" { "0".into() } else { s.into() }
}

fn draw_raster<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &FigureData,
    title: Title<'_>,
    pops: &[RasterPop],
    t_end: f64,
    last: bool,
) -> DrawResult<DB> {
    let rows: usize = pops.iter().map(|p| p.neurons.len()).sum::<usize>().max(1);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(RIGHT_MARGIN as u32)
        .margin_top(4)
        .y_label_area_size(Y_AREA as u32)
        .x_label_area_size(if last { 45 } else { 0 })
        .build_cartesian_2d(0f64..t_end, 0f64..rows as f64)?;
    let fmt: &dyn Fn(&f64) -> String = if last { &tick_label } else { &no_x_labels };
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .y_labels(0)
        .axis_desc_style((FONT, TITLE_FONT))
        .x_label_formatter(fmt)
        .label_style((FONT, 14));
    if title.rotated {
        mesh.y_desc(title.text);
    }
    // Only an open-loop run without a motor tap ends on a raster.
    if last {
        mesh.x_desc("time (s)");
    }
    mesh.draw()?;
    if !title.rotated {
        // Across the label area, vertically centred on the plot.
        let style: TextStyle = (FONT, 13).into();
        let text = fit_text(area, title.text, &style, Y_AREA - 6);
        let (_, y) = chart.backend_coord(&(0.0, rows as f64 / 2.0));
        area.draw(&Text::new(
            text,
            (12, y - 7 - area.get_base_pixel().1),
            style,
        ))?;
    }
    // Row of each neuron: the first population at the top, and within a population index 0 at
    // the bottom (so higher feedback bins and commands sit higher, like the gyro).
    let mut row_of = vec![None; snn_rolls::NEURONS];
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
    data.spikes.for_each(|t, n| {
        let Some(row) = row_of[usize::from(n)] else {
            return;
        };
        let col = (secs(t) / bucket) as i64;
        match runs[row].last_mut() {
            Some(last) if col <= last.1 + 1 => last.1 = last.1.max(col),
            _ => runs[row].push((col, col)),
        }
    });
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
    // Population names in the right margin (shortened to fit it; a name that would overlap
    // the one above is left out), separators between populations.
    let mut top = rows as f64;
    let mut last_y: Option<i32> = None;
    for pop in pops {
        let bottom = top - pop.neurons.len() as f64;
        let (x, y) = chart.backend_coord(&(t_end, (top + bottom) / 2.0));
        if last_y.is_none_or(|l| y - l >= 15) {
            last_y = Some(y);
            let style = (FONT, 15).into_font().color(&pop.color);
            area.draw(&Text::new(
                fit_text(area, &pop.name, &style, RIGHT_MARGIN - 6),
                (
                    x + 6 - area.get_base_pixel().0,
                    y - 8 - area.get_base_pixel().1,
                ),
                style,
            ))?;
        }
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
    data: &FigureData,
    t_end: f64,
    last: bool,
) -> DrawResult<DB> {
    let y_max = y_top(&data.bins);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(70)
        .margin_top(6)
        .y_label_area_size(80)
        .x_label_area_size(if last { 45 } else { 0 })
        .build_cartesian_2d(0f64..t_end, 0f64..y_max)?;
    let fmt: &dyn Fn(&f64) -> String = if last { &tick_label } else { &no_x_labels };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_labels(6)
        .y_label_formatter(&tick_label)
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
        data.holds
            .iter()
            .map(|&(a, b)| band(secs(a), secs(b), 0.0, y_max, red)),
    )?;
    if !data.holds.is_empty() {
        holds
            .label("hold")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], red.filled()));
    }
    let probes = chart.draw_series(data.probes.iter().map(|p| {
        let a = secs(p.start_us);
        band(a, a + secs(p.length_us), 0.0, y_max, orange)
    }))?;
    if !data.probes.is_empty() {
        probes
            .label("probe")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], orange.filled()));
    }
    let green = RGBColor(44, 160, 44).mix(0.22);
    chart
        .draw_series(data.segments.iter().filter_map(|&(a, b, g)| {
            let (lo, hi) = *data.bins.get(g?)?;
            let (lo, hi) = band_range(lo, hi, y_max)?;
            Some(band(a, b, lo, hi, green))
        }))?
        .label("goal bin")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], green.filled()));
    // Learning-enabled periods: a strip along the top, like the paper's light-blue regions.
    let blue = RGBColor(23, 190, 207).mix(0.5);
    let mut on_since: Option<f64> = None;
    let mut strips = Vec::new();
    for &(t, on) in &data.learning {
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
    let raw = data
        .raw
        .pts
        .iter()
        .filter_map(|&(t, v)| Some((t, clip(v, y_max)?)));
    chart
        .draw_series(LineSeries::new(raw, RGBColor(120, 120, 120).mix(0.45)))?
        .label("gyro (200 Hz)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], RGBColor(120, 120, 120)));
    chart
        .draw_series(LineSeries::new(
            data.smooth
                .pts
                .iter()
                .filter_map(|&(t, v)| Some((t, clip(v, y_max)?))),
            BLACK.stroke_width(data.smooth.stroke(2)),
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

/// The command panel's height: a row per command.
fn command_panel_h(c: &CommandStates) -> i32 {
    (c.names.len() as i32 * 22 + 20).clamp(60, 220)
}

/// An open-loop run's command states: one row per command, a bar while it is on, labelled
/// with the active value when the command has several.
fn draw_commands<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &FigureData,
    t_end: f64,
    last: bool,
) -> DrawResult<DB> {
    let Some(c) = &data.commands else {
        return Ok(());
    };
    let rows = c.names.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(70)
        .margin_top(4)
        .y_label_area_size(80)
        .x_label_area_size(if last { 45 } else { 0 })
        .build_cartesian_2d(0f64..t_end, 0f64..rows as f64)?;
    let fmt: &dyn Fn(&f64) -> String = if last { &tick_label } else { &no_x_labels };
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .y_labels(0)
        .y_desc("commands")
        .axis_desc_style((FONT, 16))
        .x_label_formatter(fmt)
        .label_style((FONT, 14));
    if last {
        mesh.x_desc("time (s)");
    }
    mesh.draw()?;
    let color = RGBColor(31, 119, 180);
    for (k, (name, changes)) in c.names.iter().zip(&c.changes).enumerate() {
        // The first command on top.
        let y = (rows - 1 - k) as f64;
        for (i, &(t, v)) in changes.iter().enumerate() {
            let Some(v) = v else { continue };
            let a = secs(t);
            let b = changes.get(i + 1).map_or(t_end, |n| secs(n.0));
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, y + 0.2), (b, y + 0.8)],
                color.mix(0.6).filled(),
            )))?;
            if c.values.get(k).is_some_and(|&n| n > 1) {
                chart.draw_series(std::iter::once(Text::new(
                    format!("{v}"),
                    (a, y + 0.75),
                    (FONT, 12).into_font().color(&WHITE),
                )))?;
            }
        }
        let (x, py) = chart.backend_coord(&(t_end, y + 0.5));
        area.draw(&Text::new(
            name.clone(),
            (
                x + 6 - area.get_base_pixel().0,
                py - 8 - area.get_base_pixel().1,
            ),
            (FONT, 15).into_font().color(&color),
        ))?;
    }
    Ok(())
}

/// What the motor tap counts, for the motor panel's legend: the population whose neurons it
/// counts (the tap's own name if they are not one population's).
fn motor_source(image: &ImageDescription) -> String {
    let Some(m) = image.motors.first() else {
        return "output".into();
    };
    image
        .populations
        .iter()
        .find(|p| p.neurons == m.neurons)
        .map_or_else(|| m.name.clone(), |p| p.name.clone())
}

fn draw_motor<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &FigureData,
    source: &str,
    t_end: f64,
    marks: &[(f64, &str)],
) -> DrawResult<DB> {
    let u_max = data.u_max.unwrap_or(0);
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
        .y_label_formatter(&tick_label)
        .max_light_lines(1)
        .y_desc("motor cmd")
        .x_desc("time (s)")
        .axis_desc_style((FONT, 16))
        .x_label_formatter(&tick_label)
        .label_style((FONT, 13))
        .light_line_style(BLACK.mix(0.06))
        .draw()?;
    // Step line: each command holds until the next window closes.
    let pts = data.motor.pts.iter().copied();
    let brown = RGBColor(140, 86, 75);
    chart
        .draw_series(LineSeries::new(
            pts,
            brown.stroke_width(data.motor.stroke(2)),
        ))?
        .label(format!("u = gain × {source} spikes / window"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], brown.stroke_width(2)));
    // Command events (sets, offs, switches other than the goal's): a line each, labelled just
    // above the time axis in up to three staggered rows; a label that would overlap its row is
    // left out.
    chart.draw_series(
        marks
            .iter()
            .map(|&(t, _)| PathElement::new(vec![(t, 0.0), (t, y_max)], MARK_COLOR.mix(0.5))),
    )?;
    let style = (FONT, 11).into_font().color(&MARK_COLOR);
    let mut row_end = [i32::MIN; 3];
    for &(t, label) in marks {
        let (x, y0) = chart.backend_coord(&(t, 0.0));
        let w = area
            .estimate_text_size(label, &style)
            .map_or(0, |s| s.0 as i32);
        let Some(r) = row_end.iter().position(|&e| e + 4 <= x) else {
            continue;
        };
        row_end[r] = x + 3 + w;
        area.draw(&Text::new(
            label.to_string(),
            (
                x + 3 - area.get_base_pixel().0,
                y0 - 14 - 12 * r as i32 - area.get_base_pixel().1,
            ),
            style.clone(),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 13))
        .draw()
}

/// Per-step gyro curves aligned at the goal change: `(rising, goal, curve, settling, stroke)`.
type StepCurve = (bool, usize, Vec<(f64, f64)>, Option<f64>, u32);

fn step_curves(data: &FigureData, summary: &Summary) -> Vec<StepCurve> {
    summary
        .steps
        .iter()
        .map(|s| {
            let (a, b) = (s.t_s, s.t_s + s.length_s);
            let found = data.curves.iter().find(|c| c.a == a);
            let curve = found
                .map(|c| {
                    c.pts
                        .pts
                        .iter()
                        .filter(|p| p.0 >= a && p.0 <= b)
                        .map(|p| (p.0 - a, p.1))
                        .collect()
                })
                .unwrap_or_default();
            let stroke = found.map_or(2, |c| c.pts.stroke(2));
            (s.rising, s.goal, curve, s.settling_s, stroke)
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
    data: &FigureData,
    summary: &Summary,
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(40);
    title_area.titled(title, (FONT, 22))?;
    let curves = step_curves(data, summary);
    let mut lengths: Vec<f64> = summary.steps.iter().map(|s| s.length_s).collect();
    lengths.sort_by(f64::total_cmp);
    let len = lengths
        .get(lengths.len() / 2)
        .copied()
        .unwrap_or(1.0)
        .max(1.0);
    let y_max = y_top(&data.bins);
    if curves.is_empty() {
        // No goal was set: nothing to align, so no axes either.
        body.draw(&Text::new(
            "no goal steps in this run (no goal set outside a probe)",
            (40, 60),
            (FONT, 17),
        ))?;
        return root.present();
    }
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
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .max_light_lines(1)
            .x_desc("time since goal change (s)")
            .axis_desc_style((FONT, 15))
            .label_style((FONT, 13))
            .light_line_style(BLACK.mix(0.05))
            .draw()?;
        for (b, &(lo, hi)) in data.bins.iter().enumerate() {
            let Some((lo, hi)) = band_range(lo, hi, y_max) else {
                continue;
            };
            let c = goal_color(b).mix(0.10);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(0.0, lo), (len, hi)],
                c.filled(),
            )))?;
        }
        let mut labelled = [false; 64];
        if !curves.iter().any(|c| c.0 == rising) {
            let (x, y) = chart.backend_coord(&(len * 0.05, y_max * 0.95));
            half.draw(&Text::new(
                if rising {
                    "no rising goal steps"
                } else {
                    "no falling goal steps"
                },
                (x - half.get_base_pixel().0, y - half.get_base_pixel().1),
                (FONT, 14),
            ))?;
        }
        for (_, goal, curve, settle, stroke) in curves.iter().filter(|c| c.0 == rising) {
            let c = goal_color(*goal);
            let shown = curve
                .iter()
                .filter(|p| p.0 <= len)
                .filter_map(|&(t, v)| Some((t, clip(v, y_max)?)));
            let s = chart.draw_series(LineSeries::new(shown, c.stroke_width(*stroke)))?;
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
                    .map_or(0.0, |p| p.1)
                    .clamp(-y_max, 2.0 * y_max);
                chart.draw_series(std::iter::once(Circle::new((ts, y), 5, c.filled())))?;
            }
        }
        // A half without steps has no legend (an empty box otherwise).
        if labelled.iter().any(|&l| l) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .label_font((FONT, 13))
                .draw()?;
        }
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
    output::create_dir(dir)?;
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

/// The run figure's panels top to bottom, as `(kind, height)`: a raster per group (`kind` its
/// index), the gyro (`usize::MAX - 1`) or an open-loop run's commands (`usize::MAX - 2`)
/// after the first, the motor (`usize::MAX`) at the bottom unless an open-loop run has no tap.
fn run_panels(groups: &[(String, Vec<RasterPop>)], data: &FigureData) -> Vec<(usize, i32)> {
    let raster_h = |g: &[RasterPop]| {
        let rows: usize = g.iter().map(|p| p.neurons.len()).sum();
        (rows as i32 * 6).clamp(60, 150)
    };
    let mut panels: Vec<(usize, i32)> = Vec::new();
    let (second, second_h, motor) = match &data.commands {
        Some(c) => (usize::MAX - 2, command_panel_h(c), c.motors),
        None => (usize::MAX - 1, 220, true),
    };
    for (k, g) in groups.iter().enumerate() {
        panels.push((k, raster_h(&g.1)));
        if k == 0 {
            panels.push((second, second_h));
        }
    }
    if groups.is_empty() {
        panels.push((second, second_h));
    }
    if motor {
        panels.push((usize::MAX, 150));
    }
    panels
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

/// Writes `figure.png` and `figure.svg` (the run figure) of a recorded trace into `dir`.
pub fn write_run_figure(
    dir: &Path,
    trace: &Trace,
    image: &ImageDescription,
    spec: &FigureSpec,
) -> Result<(), PlotError> {
    write_run_figure_data(dir, &FigureData::from_trace(trace), image, spec)
}

/// Writes `figure.png` and `figure.svg` (the run figure) into `dir`.
pub fn write_run_figure_data(
    dir: &Path,
    data: &FigureData,
    image: &ImageDescription,
    spec: &FigureSpec,
) -> Result<(), PlotError> {
    let height = match data.commands {
        // Open loop: the panels it has (the closed-loop height is kept as it always was).
        Some(_) => {
            let panels = run_panels(&resolve(spec, image), data);
            (40 + panels.iter().map(|p| p.1).sum::<i32>() + 45) as u32
        }
        None => run_height(spec, image),
    };
    let size = (spec.width.max(400), height);
    write_both(
        dir,
        "figure",
        size,
        |root| draw_run(root, data, image, spec).map_err(|e| format!("{e:?}")),
        |root| draw_run(root, data, image, spec).map_err(|e| format!("{e:?}")),
    )
}

/// Writes `settling.png` and `settling.svg` of a recorded trace into `dir`.
pub fn write_settling_figure(
    dir: &Path,
    trace: &Trace,
    summary: &Summary,
    title: &str,
) -> Result<(), PlotError> {
    write_settling_figure_data(dir, &FigureData::from_trace(trace), summary, title)
}

/// Writes `settling.png` and `settling.svg` into `dir`.
pub fn write_settling_figure_data(
    dir: &Path,
    data: &FigureData,
    summary: &Summary,
    title: &str,
) -> Result<(), PlotError> {
    write_both(
        dir,
        "settling",
        (1400, 560),
        |root| draw_settling(root, data, summary, title).map_err(|e| format!("{e:?}")),
        |root| draw_settling(root, data, summary, title).map_err(|e| format!("{e:?}")),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::PopulationDesc;
    use crate::metrics::{MetricsConfig, MetricsStream};

    fn image() -> ImageDescription {
        ImageDescription {
            populations: vec![
                PopulationDesc {
                    name: "G".into(),
                    neurons: vec![1, 2, 3],
                },
                PopulationDesc {
                    name: "Mr".into(),
                    neurons: vec![7, 8],
                },
            ],
            ..ImageDescription::default()
        }
    }

    #[test]
    fn tick_labels_carry_the_decimals_their_values_need() {
        let l = |v: f64| tick_label(&v);
        assert_eq!(
            [l(0.0), l(0.5), l(1.0), l(1.5), l(10.0), l(2000.0)],
            ["0", "0.5", "1", "1.5", "10", "2000"]
        );
        assert_eq!([l(0.1 + 0.2), l(-0.0), l(0.25)], ["0.3", "0", "0.25"]);
    }

    /// Records `rows` samples (gyro from `gyro(i)`) with goal steps every 10 s and a spike per
    /// sample, and returns the figure data and the summary.
    fn record(bins: &[(f64, f64)], rows: u64, gyro: impl Fn(u64) -> i32) -> (FigureData, Summary) {
        let mut d = FigureData::new();
        let mut m = MetricsStream::new(&MetricsConfig::default(), bins);
        d.start(bins).unwrap();
        d.hold(2_000_000, 3_000_000).unwrap();
        d.learning(0, true).unwrap();
        for i in 0..rows {
            let t = (i + 1) * 5_000;
            let r = TraceRow {
                t_us: t,
                gyro: gyro(i),
                bin: 0,
                goal: Some((t / 10_000_000) as usize % 3),
                command: 3,
                perturbation: 0.0,
            };
            d.row(&r).unwrap();
            m.row(&r);
            d.spikes(&[(t, (i % 9) as u8)]).unwrap();
            if i % 20 == 0 {
                d.motor(&[MotorUpdate {
                    t_us: t,
                    count: 0,
                    command: (i % 50) as i32,
                }])
                .unwrap();
            }
        }
        let end = rows * 5_000;
        d.reached(end).unwrap();
        m.reached(end);
        d.finish();
        (d, m.finish(5, 1.0, false))
    }

    fn draw_both(d: &FigureData, s: &Summary) -> (String, String) {
        register_font();
        let spec = FigureSpec::paper("test");
        let img = image();
        let mut run = String::new();
        {
            let root = SVGBackend::with_string(&mut run, (1400, run_height(&spec, &img)))
                .into_drawing_area();
            draw_run(&root, d, &img, &spec).unwrap();
        }
        let mut settling = String::new();
        {
            let root = SVGBackend::with_string(&mut settling, (1400, 560)).into_drawing_area();
            draw_settling(&root, d, s, "settling").unwrap();
        }
        // The bitmap backend too (it fills what the SVG only describes).
        let size = (1400, run_height(&spec, &img));
        let mut px = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut px, size).into_drawing_area();
            draw_run(&root, d, &img, &spec).unwrap();
        }
        let mut px = vec![0u8; 1400 * 560 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut px, (1400, 560)).into_drawing_area();
            draw_settling(&root, d, s, "settling").unwrap();
        }
        (run, settling)
    }

    /// Bins of ±1e308, infinite and NaN edges, and gyro values at i32's ends draw (a range of
    /// ±1e308 once made the axis infinite and drawing never ended).
    #[test]
    fn huge_and_non_finite_values_draw() {
        let wild = [
            vec![(-1e308, 0.0), (0.0, 1e308)],
            vec![(f64::NEG_INFINITY, 400.0), (400.0, f64::INFINITY)],
            vec![(f64::NAN, f64::NAN), (1.0, f64::NAN)],
            vec![(-5.0, -1.0)],
            vec![],
        ];
        for bins in wild {
            let (d, s) = record(&bins, 5_000, |i| match i % 3 {
                0 => i32::MAX,
                1 => i32::MIN,
                _ => 0,
            });
            let (run, settling) = draw_both(&d, &s);
            assert!(run.contains("gyro (units)") && settling.contains("rising goals"));
        }
    }

    /// A long run keeps bounded figure data and still draws.
    #[test]
    fn figure_data_stays_bounded() {
        let rows = 1_500_000; // 2 h 5 min of 5 ms samples
        let (d, s) = record(
            &[(0.0, 400.0), (400.0, 800.0), (800.0, 1200.0)],
            rows,
            |i| (600 + (i % 400)) as i32,
        );
        assert!(d.raw.pts.len() < SERIES_POINTS);
        assert!(d.smooth.pts.len() < SERIES_POINTS);
        assert!(d.motor.pts.len() < SERIES_POINTS);
        assert!(matches!(d.spikes, Raster::Grid { .. }));
        assert!(d.curves.len() <= MAX_CURVES);
        assert!(d.curves.iter().all(|c| c.pts.pts.len() < CURVE_POINTS));
        // The decimated gyro keeps its extremes.
        let (lo, hi) = d
            .raw
            .pts
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        assert_eq!((lo, hi), (600.0, 999.0));
        // Every neuron's spikes still reach the raster's last columns.
        let mut last = [0u64; 9];
        d.spikes
            .for_each(|t, n| last[usize::from(n)] = last[usize::from(n)].max(t));
        assert!(last.iter().all(|&t| t > (rows - 2_000) * 5_000));
        let (run, _) = draw_both(&d, &s);
        assert!(run.len() < 4_000_000, "{} bytes of SVG", run.len());
    }

    #[test]
    fn a_short_series_is_exact_and_a_long_one_keeps_its_shape() {
        let mut s = Series::new(64);
        for i in 0..40 {
            s.push((f64::from(i), f64::from(i % 5)));
        }
        assert_eq!(s.pts.len(), 40);
        for i in 40..10_000 {
            s.push((
                f64::from(i),
                if i == 5_000 { 1e6 } else { f64::from(i % 5) },
            ));
        }
        assert!(s.pts.len() < 64);
        assert!(s.pts.windows(2).all(|w| w[0].0 <= w[1].0));
        assert!(s.pts.iter().any(|p| p.1 == 1e6));
        assert_eq!(s.pts.first().map(|p| p.0), Some(0.0));
    }
}
