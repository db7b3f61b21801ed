//! PNG figures of the studies and experiments, by family: [`chain`] (the chain model's Figs.
//! 4c-d, Supp. Figs. 3c-d, 5b-c, 6c-d and the steppers' trade-off), [`bounce`] (Figs. 1d-f, 2c,
//! 2d) and [`world`] (Fig. 1a). Drawn with plotters' bitmap backend and the bundled DejaVu Sans
//! font, so no system fonts are needed. This module holds their shared tooling.
//!
//! Plotters does not clip series to the plotting area, so every axis range here covers all the
//! data drawn on it (and the marker lines), padded a little.

pub mod bounce;
pub mod chain;
pub mod tracks;
pub mod world;

pub use bounce::{bounce_heights, fig2c, mass_loss};
pub use chain::{fig4c, fig4d, supp_fig3, supp_fig5, supp_fig6, tradeoff};
pub use tracks::track_stats;
pub use world::tracks;

use leidenfrost_model::error::{Error, Result};
use plotters::coord::Shift;
use plotters::coord::combinators::LogCoord;
use plotters::coord::ranged1d::{AsRangedCoord, DefaultFormatting, KeyPointHint, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::{ComposedElement, DynElement};
use plotters::prelude::*;
use plotters::style::full_palette::{PINK, PURPLE};
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// Pixel size of one-panel figures.
const ONE_PANEL: (u32, u32) = (1000, 700);
/// Pixel size of two-panel figures.
const TWO_PANELS: (u32, u32) = (1400, 600);
/// Open circles of the worst kappa in Supp. Fig. 5b (darker than true beige to show on white).
const BEIGE: RGBColor = RGBColor(200, 165, 110);
/// Font family name the bundled font is registered under (plotters' sans-serif).
const FONT: &str = "sans-serif";
/// Lowest relative error shown in the trade-off figure [-].
const ERROR_FLOOR: f64 = 1e-6;
/// Light red of the per-bounce energy injections in Fig. 2c.
const LIGHT_RED: RGBColor = RGBColor(255, 150, 150);
/// Colours of the cold-plate sequences in Fig. 1d-f, in turn.
const COLD_SHADES: [RGBColor; 3] = [BLUE, RGBColor(0, 150, 230), RGBColor(0, 0, 120)];
/// Colours of the other sequences in Fig. 1d-f, in turn.
const HOT_SHADES: [RGBColor; 4] = [
    RED,
    RGBColor(255, 140, 0),
    RGBColor(150, 0, 0),
    RGBColor(230, 90, 40),
];
/// Offset of a legend glyph's centre from where plotters places it, the left edge of its 30 px
/// slot [px]; centred, a glyph with a line stays inside the legend box.
const GLYPH_CENTER: i32 = 15;
/// Most ticks plotters labels on an axis by default.
const DEFAULT_LABELS: usize = 11;
/// Dynamic range of the Fig. 4c spectrum inset: powers below max * this are drawn at the floor.
const SPECTRUM_DECADES: f64 = 1e-8;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;
type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Draws one PNG of `size` at `path`: registers the font, fills white, calls `draw` and saves,
/// reporting any failure as [`Error::Output`].
fn render(path: &Path, size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> DrawResult) -> Result<()> {
    let drawn = (|| -> DrawResult {
        register_font()?;
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    drawn.map_err(|e| Error::output(path, e))
}

/// Registers the bundled DejaVu Sans as plotters' sans-serif, once per process.
fn register_font() -> DrawResult {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let bytes = include_bytes!("../../assets/DejaVuSans.ttf");
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font assets/DejaVuSans.ttf could not be loaded".into())
    }
}

/// Font sizes and label areas of a chart [px].
#[derive(Debug, Clone, Copy)]
struct Look {
    caption: u32,
    label: u32,
    desc: u32,
    x_area: u32,
    y_area: u32,
    right_area: u32,
    margin: u32,
}

/// A main panel.
const MAIN: Look = Look {
    caption: 26,
    label: 17,
    desc: 20,
    x_area: 55,
    y_area: 80,
    right_area: 0,
    margin: 15,
};

/// The Fig. 4c inset.
const INSET: Look = Look {
    caption: 16,
    label: 13,
    desc: 14,
    x_area: 40,
    y_area: 62,
    right_area: 0,
    margin: 8,
};

/// A chart on `area` with a caption and label areas as in `look`.
fn chart<'a, 'b, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &'a Area<'b>,
    caption: &str,
    x: X,
    y: Y,
    look: Look,
) -> DrawResult<Chart<'a, 'b, X::CoordDescType, Y::CoordDescType>> {
    Ok(ChartBuilder::on(area)
        .caption(caption, (FONT, look.caption))
        .margin(look.margin)
        .x_label_area_size(look.x_area)
        .y_label_area_size(look.y_area)
        .right_y_label_area_size(look.right_area)
        .build_cartesian_2d(x, y)?)
}

/// Draws the mesh and the primary axes, with their descriptions (units included).
fn axes<X: Axis, Y: Axis>(
    chart: &mut Chart<'_, '_, X, Y>,
    x_desc: &str,
    y_desc: &str,
    look: Look,
) -> DrawResult {
    axes_counted(chart, x_desc, y_desc, look, DEFAULT_LABELS)
}

/// As [`axes`], with at most `x_labels` ticks labelled on the x axis.
fn axes_counted<X: Axis, Y: Axis>(
    chart: &mut Chart<'_, '_, X, Y>,
    x_desc: &str,
    y_desc: &str,
    look: Look,
    x_labels: usize,
) -> DrawResult {
    let (x, y) = (chart.x_range(), chart.y_range());
    chart
        .configure_mesh()
        .x_labels(x_labels)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|v| X::label(&x, *v))
        .y_label_formatter(&|v| Y::label(&y, *v))
        .label_style((FONT, look.label))
        .axis_desc_style((FONT, look.desc))
        .light_line_style(BLACK.mix(0.04))
        .draw()?;
    Ok(())
}

/// The axis kinds used here, and how their ticks are labelled.
trait Axis: Ranged<ValueType = f64> + ValueFormatter<f64> {
    /// The label of the tick at `v` on an axis spanning `range`.
    fn label(range: &Range<f64>, v: f64) -> String;
}

impl Axis for RangedCoordf64 {
    fn label(_: &Range<f64>, v: f64) -> String {
        tick(&v)
    }
}

impl Axis for LogScale {
    /// Plotters puts ticks at mantissas 1 to 9; over more than about a decade only 1, 2 and 5
    /// are labelled, so the labels do not run into each other.
    fn label(range: &Range<f64>, v: f64) -> String {
        let mantissa = (v / 10f64.powf(v.log10().floor()) * 1e6).round() / 1e6;
        let sparse = (range.end / range.start).log10() > 0.7;
        if sparse && ![1.0, 2.0, 5.0, 10.0].contains(&mantissa) {
            String::new()
        } else {
            tick(&v)
        }
    }
}

/// A log axis ticked over its whole range. Plotters' own puts ticks only from the first power
/// of ten in the range up, leaving the part below it (or a range holding none) unlabelled.
struct LogScale(LogCoord<f64>);

/// A log axis over `range` (positive).
fn log_axis(range: Range<f64>) -> LogScale {
    LogScale(range.log_scale().into())
}

impl Ranged for LogScale {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.0.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        log_ticks(self.0.range(), hint.max_num_points())
    }

    fn range(&self) -> Range<f64> {
        self.0.range()
    }
}

/// At most `max` tick values on a log axis spanning `range`: the densest of mantissas 1 to 9,
/// then 1, 2 and 5, then powers of ten (every 1, 2, 5, 10, ... decades) that fits; linear ticks
/// if the range holds fewer than two mantissas 1 to 9.
fn log_ticks(range: Range<f64>, max: usize) -> Vec<f64> {
    let (lo, hi) = (range.start.min(range.end), range.start.max(range.end));
    if max == 0 || lo.is_nan() || lo <= 0.0 || !hi.is_finite() {
        return Vec::new();
    }
    // Tolerance for the rounding of logarithms at the ends.
    let (lo_in, hi_in) = (lo * (1.0 - 1e-9), hi * (1.0 + 1e-9));
    let (first, last) = (lo.log10().floor() as i32, hi.log10().floor() as i32);
    let ticks = |mantissas: &[f64], every: i32| -> Vec<f64> {
        (first..=last)
            .filter(|k| k.rem_euclid(every) == 0)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| (lo_in..=hi_in).contains(v))
            .collect()
    };
    let all: Vec<f64> = (1..=9).map(f64::from).collect();
    let dense = ticks(&all, 1);
    if dense.len() < 2 {
        return RangedCoordf64::from(lo..hi).key_points(max);
    }
    if dense.len() <= max {
        return dense;
    }
    let sparse = ticks(&[1.0, 2.0, 5.0], 1);
    if sparse.len() <= max {
        return sparse;
    }
    let mut every = 1;
    for step in [2, 5].iter().cycle() {
        let powers = ticks(&[1.0], every);
        if powers.len() <= max {
            return powers;
        }
        every = every.saturating_mul(*step);
    }
    unreachable!("the cycle ends once a decade step exceeds the span")
}

/// The part of a power spectrum (`freqs` [Hz], `power`) drawn from 0 to 10 kHz, as (f [kHz],
/// power) with powers below the dynamic range raised to its floor, and the frequency [kHz] of
/// the highest peak above 0.2 kHz.
fn spectrum_series(freqs: &[f64], power: &[f64]) -> (Vec<(f64, f64)>, Option<f64>) {
    let peak = freqs
        .iter()
        .zip(power)
        .filter(|&(&f, &p)| f >= 200.0 && p > 0.0 && p.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(f, _)| f * 1e-3);
    let top = power
        .iter()
        .zip(freqs)
        .filter(|&(&p, &f)| (0.0..=10e3).contains(&f) && p.is_finite())
        .map(|(&p, _)| p)
        .fold(0.0, f64::max);
    let floor = top * SPECTRUM_DECADES;
    let points = drawable(
        freqs
            .iter()
            .zip(power)
            .filter(|&(&f, _)| (0.0..=10e3).contains(&f))
            .map(|(f, p)| (f * 1e-3, p.max(floor))),
        LIN,
        LOG,
    );
    (points, peak)
}

/// Draws a spectrum from [`spectrum_series`] on `area`, its peak [kHz] marked if within 10 kHz.
fn draw_spectrum(
    area: &Area<'_>,
    caption: &str,
    spectrum: &[(f64, f64)],
    peak: Option<f64>,
    y_desc: &str,
    look: Look,
) -> DrawResult {
    let power_range = log_range(spectrum.iter().map(|p| p.1));
    let mut spec = chart(area, caption, 0.0..10.0, log_axis(power_range), look)?;
    axes(&mut spec, "frequency f [kHz]", y_desc, look)?;
    spec.draw_series(LineSeries::new(spectrum.iter().copied(), BLACK))?;
    if let Some(f) = peak.filter(|f| *f <= 10.0) {
        mark(
            &mut spec,
            Mark::X(f),
            &format!("f = {f:.2} kHz"),
            RED,
            false,
            look,
        )?;
    }
    Ok(())
}

/// One panel of Supp. Fig. 3: `series` are the cold points, the hot points and Hertz's curve,
/// drawn blue, red and black dashed, on the drop-height and value `ranges`.
fn compare_panel<X, Y>(
    area: &Area<'_>,
    caption: &str,
    ranges: (X, Y),
    y_desc: &str,
    series: &[Vec<(f64, f64)>; 3],
    hertz_label: &str,
    position: SeriesLabelPosition,
) -> DrawResult
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Axis,
    Y::CoordDescType: Axis,
{
    let [cold, hot, hertz] = series;
    let mut c = chart(area, caption, ranges.0, ranges.1, MAIN)?;
    axes(&mut c, "drop height H [cm]", y_desc, MAIN)?;
    c.draw_series(DashedLineSeries::new(
        hertz.iter().copied(),
        10,
        6,
        BLACK.stroke_width(2),
    ))?
    .label(hertz_label)
    .legend(dashed_legend);
    for (data, style, label) in [
        (cold, Style::points(BLUE, false), "cold plate"),
        (hot, Style::points(RED, true), "hot plate"),
    ] {
        c.draw_series(style.elements(data))?
            .label(label)
            .legend(style.legend());
    }
    legend(&mut c, position, MAIN)
}

/// The legend glyph of a black dashed line.
fn dashed_legend<DB: DrawingBackend>((x, y): (i32, i32)) -> Dashes<DB> {
    let dash = |from, to| PathElement::new([(from, 0), (to, 0)], BLACK.stroke_width(2));
    EmptyElement::at((x + GLYPH_CENTER, y)) + dash(-13, -3) + dash(3, 13)
}

/// Draws the series legend at `position`.
fn legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, CT>,
    position: SeriesLabelPosition,
    look: Look,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, look.label))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A marker line across the whole plotting area.
#[derive(Debug, Clone, Copy)]
enum Mark {
    /// Vertical, at this x.
    X(f64),
    /// Horizontal, at this y.
    Y(f64),
}

/// Draws a marker line and labels it near its top (vertical) or right end (horizontal), on the
/// side that keeps the label inside the plotting area.
fn mark<X, Y>(
    chart: &mut Chart<'_, '_, X, Y>,
    at: Mark,
    text: &str,
    color: RGBColor,
    dashed: bool,
    look: Look,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let ends = match at {
        Mark::X(x) => [(x, yr.start), (x, yr.end)],
        Mark::Y(y) => [(xr.start, y), (xr.end, y)],
    };
    let style = color.stroke_width(2);
    if dashed {
        chart.draw_series(DashedLineSeries::new(ends, 10, 6, style))?;
    } else {
        chart.draw_series(LineSeries::new(ends, style))?;
    }
    let font = (FONT, look.label + 1).into_font().color(&color);
    let area = chart.plotting_area();
    let (w, h) = area.estimate_text_size(text, &font)?;
    let (w, h) = (w as i32, h as i32);
    let (anchor, offset) = match at {
        Mark::X(_) => {
            let right_edge = area.get_pixel_range().0.end;
            let fits_right = chart.backend_coord(&ends[1]).0 + 6 + w < right_edge;
            (ends[1], (if fits_right { 6 } else { -w - 6 }, 6))
        }
        Mark::Y(_) => (ends[1], (-w - 6, -h - 6)),
    };
    area.draw(&(EmptyElement::at(anchor) + Text::new(text.to_string(), offset, font)))?;
    Ok(())
}

/// A legend entry's glyph: a short line (or none) through a circle, in pixels.
type Glyph<DB> = ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, Circle<(i32, i32), i32>>;

/// The legend glyph of a dashed line: two dashes, in pixels.
type Dashes<DB> = ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, PathElement<(i32, i32)>>;

/// How a data series is drawn: circles, filled or open, optionally joined by a line.
#[derive(Debug, Clone, Copy)]
struct Style {
    color: RGBColor,
    filled: bool,
    line: bool,
    /// Width of the joining line [px].
    width: u32,
}

impl Style {
    /// Circles joined by a line.
    fn line(color: RGBColor, filled: bool) -> Self {
        Style {
            color,
            filled,
            line: true,
            width: 2,
        }
    }

    /// Circles joined by a thin line.
    fn thin(color: RGBColor, filled: bool) -> Self {
        Style {
            width: 1,
            ..Style::line(color, filled)
        }
    }

    /// Circles only.
    fn points(color: RGBColor, filled: bool) -> Self {
        Style {
            color,
            filled,
            line: false,
            width: 2,
        }
    }

    fn marker(&self) -> ShapeStyle {
        if self.filled {
            self.color.filled()
        } else {
            self.color.stroke_width(2)
        }
    }

    /// The elements drawing `points`, for `draw_series` or `draw_secondary_series`.
    fn elements<DB: DrawingBackend>(
        &self,
        points: &[(f64, f64)],
    ) -> Vec<DynElement<'static, DB, (f64, f64)>> {
        let line = self.line.then(|| {
            PathElement::new(points.to_vec(), self.color.stroke_width(self.width)).into_dyn()
        });
        let marker = self.marker();
        line.into_iter()
            .chain(points.iter().map(|&p| Circle::new(p, 5, marker).into_dyn()))
            .collect()
    }

    /// The legend entry's glyph.
    fn legend<DB: DrawingBackend>(&self) -> impl Fn((i32, i32)) -> Glyph<DB> + use<DB> {
        let (color, line, marker, width) = (self.color, self.line, self.marker(), self.width);
        move |(x, y)| {
            let reach = if line { 12 } else { 0 };
            EmptyElement::at((x + GLYPH_CENTER, y))
                + PathElement::new([(-reach, 0), (reach, 0)], color.stroke_width(width))
                + Circle::new((0, 0), 5, marker)
        }
    }
}

/// Axis scales, for [`drawable`].
const LIN: bool = false;
const LOG: bool = true;

/// The points that can be drawn on axes of these scales: finite, and positive on a log axis.
fn drawable(
    points: impl IntoIterator<Item = (f64, f64)>,
    log_x: bool,
    log_y: bool,
) -> Vec<(f64, f64)> {
    points
        .into_iter()
        .filter(|&p| is_drawable(p, log_x, log_y))
        .collect()
}

fn is_drawable((x, y): (f64, f64), log_x: bool, log_y: bool) -> bool {
    x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0)
}

/// A linear axis range covering the finite `values`, padded by 5 % of the span each side;
/// 0..1 if there are none.
fn linear_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let Some((lo, hi)) = bounds(values.into_iter().filter(|v| v.is_finite())) else {
        return 0.0..1.0;
    };
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    lo - pad..hi + pad
}

/// A log axis range covering the positive finite `values`, padded by 5 % of the span in decades
/// each side (at least a factor 1.1); 1..10 if there are no values.
fn log_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let Some((lo, hi)) = bounds(values.into_iter().filter(|v| v.is_finite() && *v > 0.0)) else {
        return 1.0..10.0;
    };
    let pad = (hi / lo).powf(0.05).max(1.1);
    lo / pad..hi * pad
}

fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |b, v| match b {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// An axis tick label: plain decimals from 1e-3 to 1e5, scientific beyond.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        sci(*v)
    }
}

/// A number with three significant digits, for labels.
fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        return sci(v);
    }
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Short scientific notation: "1e-6", "2.5e-7".
fn sci(v: f64) -> String {
    let s = format!("{v:.1e}");
    match s.split_once('e') {
        Some((mantissa, exponent)) => format!("{}e{exponent}", mantissa.trim_end_matches(".0")),
        None => s,
    }
}

/// What the figure families' tests share.
#[cfg(test)]
pub(crate) mod test_support {
    use std::path::{Path, PathBuf};

    /// A fresh temporary PNG path for `name`.
    pub(crate) fn temp_png(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!(
            "leidenfrost-plot-{name}-{}.png",
            std::process::id()
        ))
    }

    /// Checks `path` is a PNG, then removes it.
    pub(crate) fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).expect("figure written");
        std::fs::remove_file(path).expect("figure removed");
        assert!(bytes.starts_with(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n']));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_short() {
        assert_eq!(sci(1e-6), "1e-6");
        assert_eq!(sci(2.5e-7), "2.5e-7");
        assert_eq!(tick(&0.30000000000000004), "0.3");
        assert_eq!(tick(&1e-6), "1e-6");
        assert_eq!(num(12.345), "12.3");
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(250.0), "250");
    }

    #[test]
    fn log_ticks_cover_the_range() {
        let round =
            |v: Vec<f64>| -> Vec<f64> { v.iter().map(|x| (x * 1e6).round() / 1e6).collect() };
        // Below the first power of ten too.
        assert_eq!(
            round(log_ticks(0.18..11.0, 11)),
            [0.2, 0.5, 1.0, 2.0, 5.0, 10.0]
        );
        // Within one decade, holding no power of ten.
        assert_eq!(round(log_ticks(4.5..8.5, 11)), [5.0, 6.0, 7.0, 8.0]);
        // Many decades: every other power.
        assert_eq!(log_ticks(1e-20..1e-1, 11).len(), 10);
        // No mantissa inside: linear ticks.
        assert!(log_ticks(1.2..1.5, 11).len() >= 2);
        assert!(log_ticks(1.0..10.0, 0).is_empty());
    }
}
