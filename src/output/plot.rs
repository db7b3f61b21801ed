//! PNG figures of the studies: the paper's Fig. 4c-d, Supp. Figs. 5b-c and 6c-d, and the steppers'
//! speed-accuracy trade. Drawn with plotters' bitmap backend and the bundled DejaVu Sans font, so
//! no system fonts are needed.
//!
//! Plotters does not clip series to the plotting area, so every axis range here covers all the
//! data drawn on it (and the marker lines), padded a little.

use crate::error::{Error, Result};
use crate::studies::{ConvergePoint, KappaPoint, SweepPoint, TradeoffRow};
use plotters::coord::Shift;
use plotters::coord::combinators::LogCoord;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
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
/// Dynamic range of the Fig. 4c spectrum inset: powers below max * this are drawn at the floor.
const SPECTRUM_DECADES: f64 = 1e-8;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;
type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Paper Fig. 4c: gap height (`gap` [m], negative when pressed into the plate) against time
/// (`t` [s]), with an inset of the gap's power spectrum (`freqs` [Hz], `power` [m^2 s]) marking
/// its highest peak above 0.2 kHz.
pub fn fig4c(
    path: &Path,
    t: &[f64],
    gap: &[f64],
    freqs: &[f64],
    power: &[f64],
    title: &str,
) -> Result<()> {
    let trace = finite(t.iter().zip(gap).map(|(t, h)| (t * 1e3, h * 1e6)));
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
    let spectrum: Vec<(f64, f64)> = finite(
        freqs
            .iter()
            .zip(power)
            .filter(|&(&f, _)| (0.0..=10e3).contains(&f))
            .map(|(f, p)| (f * 1e-3, p.max(floor))),
    )
    .into_iter()
    .filter(|&(_, p)| p > 0.0)
    .collect();
    render(path, ONE_PANEL, |root| {
        // Headroom above the trace keeps the inset off the data.
        let y = linear_range(trace.iter().map(|p| p.1).chain([0.0]));
        let y = y.start..y.end + 0.75 * (y.end - y.start);
        let mut main = chart(
            root,
            title,
            linear_range(trace.iter().map(|p| p.0)),
            y,
            MAIN,
        )?;
        axes(&mut main, "time t [ms]", "gap height h [μm]", MAIN)?;
        let x = main.x_range();
        main.draw_series(LineSeries::new(
            [(x.start, 0.0), (x.end, 0.0)],
            BLACK.mix(0.4),
        ))?;
        main.draw_series(LineSeries::new(trace.iter().copied(), BLUE.stroke_width(2)))?;

        let (w, h) = root.dim_in_pixel();
        let inset = root
            .clone()
            .shrink((w * 50 / 100, h * 9 / 100), (w * 47 / 100, h * 40 / 100));
        inset.fill(&WHITE)?;
        let (iw, ih) = inset.dim_in_pixel();
        inset.draw(&Rectangle::new(
            [(0, 0), (iw as i32 - 1, ih as i32 - 1)],
            BLACK.stroke_width(1),
        ))?;
        let power_range = log_range(spectrum.iter().map(|p| p.1));
        let mut spec = chart(
            &inset,
            "power spectrum of h",
            0.0..10.0,
            power_range.log_scale(),
            INSET,
        )?;
        axes(&mut spec, "frequency f [kHz]", "power [m² s]", INSET)?;
        spec.draw_series(LineSeries::new(spectrum.iter().copied(), BLACK))?;
        if let Some(f) = peak.filter(|f| *f <= 10.0) {
            mark(
                &mut spec,
                Mark::X(f),
                &format!("f = {f:.2} kHz"),
                RED,
                false,
                INSET,
            )?;
        }
        Ok(())
    })
}

/// Paper Fig. 4d: kinetic energy lost on the cold plate and injected on the hot one against drop
/// height, with the equilibrium height [m] marked if given.
pub fn fig4d(path: &Path, points: &[SweepPoint], equilibrium: Option<f64>) -> Result<()> {
    let lost = finite(
        points
            .iter()
            .map(|p| (p.drop_height * 1e2, p.energy_loss * 1e6)),
    );
    let injected = finite(
        points
            .iter()
            .map(|p| (p.drop_height * 1e2, p.energy_injection * 1e6)),
    );
    let eq_cm = equilibrium.map(|h| h * 1e2);
    render(path, ONE_PANEL, |root| {
        let x = log_range(lost.iter().chain(&injected).map(|p| p.0).chain(eq_cm));
        let y = linear_range(lost.iter().chain(&injected).map(|p| p.1));
        let caption = "Fig. 4d: kinetic energy lost and injected";
        let mut c = chart(root, caption, x.log_scale(), y, MAIN)?;
        axes(&mut c, "drop height H [cm]", "kinetic energy [μJ]", MAIN)?;
        let cold = Style::line(BLUE, false);
        c.draw_series(cold.elements(&lost))?
            .label("lost on the cold plate")
            .legend(cold.legend());
        let hot = Style::line(RED, true);
        c.draw_series(hot.elements(&injected))?
            .label("injected on the hot plate")
            .legend(hot.legend());
        if let Some(h) = eq_cm {
            mark(
                &mut c,
                Mark::X(h),
                &format!("H_eq = {} cm", num(h)),
                BLACK,
                true,
                MAIN,
            )?;
        }
        legend(&mut c, SeriesLabelPosition::UpperLeft, MAIN)
    })
}

/// Paper Supp. Fig. 5b-c. Left: Hertz's mean force (`hertz_mean_force` [N] at `heights` [m])
/// against the chain's for the kappa of least and of largest residual. Right: the residual
/// against kappa, with `best_kappa` [N] marked if given.
pub fn supp_fig5(
    path: &Path,
    points: &[KappaPoint],
    heights: &[f64],
    hertz_mean_force: &[f64],
    best_kappa: Option<f64>,
) -> Result<()> {
    let forces = |p: &KappaPoint| {
        finite(
            heights
                .iter()
                .zip(&p.mean_forces)
                .map(|(h, f)| (h * 1e2, *f)),
        )
    };
    let hertz = finite(
        heights
            .iter()
            .zip(hertz_mean_force)
            .map(|(h, f)| (h * 1e2, *f)),
    );
    let by_residual = |a: &&KappaPoint, b: &&KappaPoint| a.residual.total_cmp(&b.residual);
    let best = points.iter().min_by(by_residual);
    let worst = points
        .iter()
        .max_by(by_residual)
        .filter(|w| best.is_some_and(|b| !std::ptr::eq(*w, b)));
    let best_forces = best.map(forces).unwrap_or_default();
    let worst_forces = worst.map(forces).unwrap_or_default();
    let residuals = finite(points.iter().map(|p| (p.kappa, p.residual)));
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);

        let all = || hertz.iter().chain(&best_forces).chain(&worst_forces);
        let x = log_range(all().map(|p| p.0));
        let y = log_range(all().map(|p| p.1));
        let caption = "Supp. Fig. 5b: mean force against Hertz";
        let mut c = chart(&left, caption, x.log_scale(), y.log_scale(), MAIN)?;
        axes(&mut c, "drop height H [cm]", "mean force F_av [N]", MAIN)?;
        c.draw_series(DashedLineSeries::new(
            hertz.iter().copied(),
            10,
            6,
            BLACK.stroke_width(2),
        ))?
        .label("Hertz")
        .legend(|(x, y)| {
            let dash = |from, to| PathElement::new([(from, 0), (to, 0)], BLACK.stroke_width(2));
            EmptyElement::at((x, y)) + dash(-13, -3) + dash(3, 13)
        });
        for (point, forces, style) in [
            (worst, &worst_forces, Style::points(BEIGE, false)),
            (best, &best_forces, Style::points(PINK, true)),
        ] {
            if let Some(p) = point {
                let which = if style.filled {
                    "least residual"
                } else {
                    "largest residual"
                };
                c.draw_series(style.elements(forces))?
                    .label(format!("chain, κ = {} N ({which})", num(p.kappa)))
                    .legend(style.legend());
            }
        }
        legend(&mut c, SeriesLabelPosition::UpperLeft, MAIN)?;

        let x = linear_range(residuals.iter().map(|p| p.0).chain(best_kappa));
        let y = log_range(residuals.iter().map(|p| p.1));
        let caption = "Supp. Fig. 5c: residual against κ";
        let mut c = chart(&right, caption, x, y.log_scale(), MAIN)?;
        axes(
            &mut c,
            "spring constant κ [N]",
            "sum of squared residuals [N²]",
            MAIN,
        )?;
        c.draw_series(Style::line(BLACK, true).elements(&residuals))?;
        if let Some(k) = best_kappa {
            mark(
                &mut c,
                Mark::X(k),
                &format!("κ = {} N", num(k)),
                PINK,
                false,
                MAIN,
            )?;
        }
        Ok(())
    })
}

/// Paper Supp. Fig. 6c-d. Left: energy lost and injected against the number of masses N.
/// Right: the hot gap's peak frequency (left axis) and maximum gap (right axis) against N.
pub fn supp_fig6(path: &Path, points: &[ConvergePoint]) -> Result<()> {
    let n = |p: &ConvergePoint| p.n as f64;
    let lost = finite(points.iter().map(|p| (n(p), p.energy_loss * 1e6)));
    let injected = finite(points.iter().map(|p| (n(p), p.energy_injection * 1e6)));
    let freq = finite(
        points
            .iter()
            .filter_map(|p| Some((n(p), p.gap_frequency? * 1e-3))),
    );
    let max_gap = finite(points.iter().map(|p| (n(p), p.max_gap * 1e6)));
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);
        let x = log_range(points.iter().map(n));

        let y = linear_range(lost.iter().chain(&injected).map(|p| p.1));
        let caption = "Supp. Fig. 6c: energy against N";
        let mut c = chart(&left, caption, x.clone().log_scale(), y, MAIN)?;
        axes(
            &mut c,
            "number of masses N [-]",
            "kinetic energy [μJ]",
            MAIN,
        )?;
        for (data, style, label) in [
            (&lost, Style::line(BLUE, false), "lost on the cold plate"),
            (
                &injected,
                Style::line(RED, true),
                "injected on the hot plate",
            ),
        ] {
            c.draw_series(style.elements(data))?
                .label(label)
                .legend(style.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)?;

        let look = Look {
            right_area: 70,
            ..MAIN
        };
        let caption = "Supp. Fig. 6d: gap against N";
        let y = linear_range(freq.iter().map(|p| p.1));
        let mut c = chart(&right, caption, x.clone().log_scale(), y, look)?
            .set_secondary_coord(x.log_scale(), linear_range(max_gap.iter().map(|p| p.1)));
        axes(
            &mut c,
            "number of masses N [-]",
            "peak gap frequency [kHz]",
            look,
        )?;
        c.configure_secondary_axes()
            .y_desc("maximum gap [μm]")
            .y_label_formatter(&tick)
            .label_style((FONT, look.label))
            .axis_desc_style((FONT, look.desc))
            .draw()?;
        let pink = Style::line(PINK, true);
        c.draw_series(pink.elements(&freq))?
            .label("peak gap frequency (left axis)")
            .legend(pink.legend());
        let purple = Style::line(PURPLE, true);
        c.draw_secondary_series(purple.elements(&max_gap))?
            .label("maximum gap (right axis)")
            .legend(purple.legend());
        legend(&mut c, SeriesLabelPosition::UpperRight, look)
    })
}

/// The steppers' speed-accuracy trade: relative error of the rebound height against wall time,
/// one series per stepper, each point labelled with its time step, the automatic (default)
/// settings highlighted, and 1 % marked.
pub fn tradeoff(path: &Path, rows: &[TradeoffRow]) -> Result<()> {
    let at = |r: &TradeoffRow| (r.wall_seconds, r.rebound_error.max(ERROR_FLOOR));
    let mut steppers: Vec<&str> = Vec::new();
    for r in rows {
        if !steppers.contains(&r.stepper) {
            steppers.push(r.stepper);
        }
    }
    let several_n = rows.iter().any(|r| r.n != rows[0].n);
    let shown: Vec<&TradeoffRow> = rows.iter().filter(|r| is_finite(at(r))).collect();
    render(path, ONE_PANEL, |root| {
        let x = log_range(shown.iter().map(|r| r.wall_seconds));
        let y = log_range(shown.iter().map(|r| at(r).1).chain([0.01]));
        let caption = "Speed-accuracy trade of the steppers";
        let mut c = chart(root, caption, x.log_scale(), y.log_scale(), MAIN)?;
        axes(
            &mut c,
            "wall time of one hot impact [s]",
            "relative error of rebound height [-]",
            MAIN,
        )?;
        mark(&mut c, Mark::Y(0.01), "1 %", BLACK, true, MAIN)?;
        for (i, name) in steppers.iter().enumerate() {
            let color = match *name {
                "explicit" => BLUE,
                "implicit" => RED,
                _ => {
                    let (r, g, b) = Palette99::pick(i + 2).rgb();
                    RGBColor(r, g, b)
                }
            };
            let mine: Vec<&&TradeoffRow> = shown.iter().filter(|r| r.stepper == *name).collect();
            let style = Style::points(color, true);
            let pts: Vec<(f64, f64)> = mine.iter().map(|r| at(r)).collect();
            c.draw_series(style.elements(&pts))?
                .label(*name)
                .legend(style.legend());
            let font = (FONT, MAIN.label).into_font().color(&color);
            for r in mine {
                let mut text = sci(r.dt);
                if several_n {
                    text += &format!(", N = {}", r.n);
                }
                c.plotting_area()
                    .draw(&(EmptyElement::at(at(r)) + Text::new(text, (15, 2), font.clone())))?;
                if r.automatic {
                    c.plotting_area().draw(
                        &(EmptyElement::at(at(r))
                            + Circle::new((0, 0), 11, color.stroke_width(2))
                            + Text::new("default", (13, -24), font.clone())),
                    )?;
                }
            }
        }
        legend(&mut c, SeriesLabelPosition::LowerLeft, MAIN)
    })
}

/// Draws one PNG of `size` at `path`: registers the font, fills white, calls `draw` and saves,
/// reporting any failure as [`Error::Plot`].
fn render(path: &Path, size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> DrawResult) -> Result<()> {
    let drawn = (|| -> DrawResult {
        register_font()?;
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    drawn.map_err(|e| Error::Plot {
        path: path.display().to_string(),
        message: e.to_string(),
    })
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
    let (x, y) = (chart.x_range(), chart.y_range());
    chart
        .configure_mesh()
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

impl Axis for LogCoord<f64> {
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

/// How a data series is drawn: circles, filled or open, optionally joined by a line.
#[derive(Debug, Clone, Copy)]
struct Style {
    color: RGBColor,
    filled: bool,
    line: bool,
}

impl Style {
    /// Circles joined by a line.
    fn line(color: RGBColor, filled: bool) -> Self {
        Style {
            color,
            filled,
            line: true,
        }
    }

    /// Circles only.
    fn points(color: RGBColor, filled: bool) -> Self {
        Style {
            color,
            filled,
            line: false,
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
        let line = self
            .line
            .then(|| PathElement::new(points.to_vec(), self.color.stroke_width(2)).into_dyn());
        let marker = self.marker();
        line.into_iter()
            .chain(points.iter().map(|&p| Circle::new(p, 5, marker).into_dyn()))
            .collect()
    }

    /// The legend entry's glyph.
    fn legend<DB: DrawingBackend>(&self) -> impl Fn((i32, i32)) -> Glyph<DB> + use<DB> {
        let (color, line, marker) = (self.color, self.line, self.marker());
        move |(x, y)| {
            let reach = if line { 12 } else { 0 };
            EmptyElement::at((x, y))
                + PathElement::new([(-reach, 0), (reach, 0)], color.stroke_width(2))
                + Circle::new((0, 0), 5, marker)
        }
    }
}

/// The finite points among `points`.
fn finite(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points.into_iter().filter(|&p| is_finite(p)).collect()
}

fn is_finite((x, y): (f64, f64)) -> bool {
    x.is_finite() && y.is_finite()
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
/// each side (at least a factor 1.1), and reaching down to a power of ten if it holds none
/// (plotters labels log axes from their first power of ten); 1..10 if there are no values.
fn log_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let Some((lo, hi)) = bounds(values.into_iter().filter(|v| v.is_finite() && *v > 0.0)) else {
        return 1.0..10.0;
    };
    let pad = (hi / lo).powf(0.05).max(1.1);
    let (lo, hi) = (lo / pad, hi * pad);
    let decade = 10f64.powf(lo.log10().floor());
    if decade * 10.0 > hi {
        // Just below the power, which plotters' rounding of logarithms could otherwise miss.
        decade / 1.001..hi
    } else {
        lo..hi
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh temporary PNG path for `name`.
    fn temp_png(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!(
            "leidenfrost-plot-{name}-{}.png",
            std::process::id()
        ))
    }

    /// Checks `path` is a PNG, then removes it.
    fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).expect("figure written");
        std::fs::remove_file(path).expect("figure removed");
        assert!(bytes.starts_with(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n']));
    }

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
    fn fig4c_writes_png() {
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 1e-5).collect();
        let gap: Vec<f64> = t
            .iter()
            .map(|&t| 20e-6 * (2.0 * std::f64::consts::PI * 2500.0 * t).sin() - 5e-6)
            .collect();
        let freqs: Vec<f64> = (0..200).map(|i| i as f64 * 100.0).collect();
        let power: Vec<f64> = freqs
            .iter()
            .map(|&f| 1e-12 / (1.0 + ((f - 2500.0) / 200.0).powi(2)))
            .collect();
        let path = temp_png("fig4c");
        fig4c(&path, &t, &gap, &freqs, &power, "Fig. 4c: test").unwrap();
        assert_png(&path);
    }

    #[test]
    fn fig4d_writes_png() {
        let points: Vec<SweepPoint> = [0.005, 0.01, 0.02, 0.05, 0.1]
            .iter()
            .map(|&h| SweepPoint {
                drop_height: h,
                rebound_cold: 0.8 * h,
                rebound_hot: 0.8 * h + 0.004,
                energy_loss: 2e-4 * h,
                energy_injection: 8e-6,
                contact_time_cold: 1e-2,
                contact_time_hot: 1e-2,
                peak_force_cold: 1.0,
                peak_force_hot: 1.0,
                gap_cycles_hot: 5,
            })
            .collect();
        let path = temp_png("fig4d");
        fig4d(&path, &points, Some(0.04)).unwrap();
        assert_png(&path);
    }

    #[test]
    fn supp_fig5_writes_png() {
        let heights = [0.01_f64, 0.03, 0.1];
        let hertz: Vec<f64> = heights.iter().map(|h| 2.0 * h.powf(0.6)).collect();
        let points: Vec<KappaPoint> = [5.0, 10.0, 20.0]
            .iter()
            .map(|&k: &f64| KappaPoint {
                kappa: k,
                residual: 1e-3 * (k / 10.0).ln().powi(2) + 1e-5,
                max_relative_error: 0.1,
                mean_forces: hertz.iter().map(|f| f * (k / 10.0).powf(0.3)).collect(),
                contact_times: vec![1e-2; 3],
            })
            .collect();
        let path = temp_png("supp-fig5");
        supp_fig5(&path, &points, &heights, &hertz, Some(10.5)).unwrap();
        assert_png(&path);
    }

    #[test]
    fn supp_fig6_writes_png() {
        let points: Vec<ConvergePoint> = [11, 21, 51, 101]
            .iter()
            .map(|&n| ConvergePoint {
                n,
                energy_loss: 1e-5 * (1.0 + 1.0 / n as f64),
                energy_injection: 4e-6,
                gap_frequency: (n > 11).then_some(2500.0 + n as f64),
                max_gap: 30e-6,
                rebound_hot: 0.01,
                rebound_cold: 0.008,
            })
            .collect();
        let path = temp_png("supp-fig6");
        supp_fig6(&path, &points).unwrap();
        assert_png(&path);
    }

    #[test]
    fn tradeoff_writes_png() {
        let row = |stepper, dt: f64, automatic, wall, err| TradeoffRow {
            stepper,
            n: 51,
            dt,
            automatic,
            wall_seconds: wall,
            steps: 1000,
            rebound_height: 0.01,
            rebound_error: err,
            energy_injection: 1e-6,
            injection_error: err,
            speedup: 1.0,
        };
        let rows = [
            row("explicit", 1e-8, false, 10.0, 0.0),
            row("explicit", 1e-7, false, 1.0, 3e-4),
            row("implicit", 1e-6, false, 0.2, 2e-3),
            row("implicit", 3.2e-6, true, 0.08, 2e-2),
        ];
        let path = temp_png("tradeoff");
        tradeoff(&path, &rows).unwrap();
        assert_png(&path);
    }
}
