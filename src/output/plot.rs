//! PNG figures of the studies and experiments: the paper's Figs. 1a, 1d-f, 2a-d and 4c-d, Supp. Figs.
//! 3c-d, 5b-c and 6c-d, power spectra, and the steppers' speed-accuracy trade. Drawn with plotters' bitmap backend and the bundled DejaVu Sans font, so
//! no system fonts are needed.
//!
//! Plotters does not clip series to the plotting area, so every axis range here covers all the
//! data drawn on it (and the marker lines), padded a little.

use crate::error::{Error, Result};
use crate::studies::{ConvergePoint, KappaPoint, SweepPoint, TradeoffRow};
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
    let trace = drawable(t.iter().zip(gap).map(|(t, h)| (t * 1e3, h * 1e6)), LIN, LIN);
    let (spectrum, peak) = spectrum_series(freqs, power);
    render(path, ONE_PANEL, |root| {
        // Headroom above the trace keeps the inset off the data.
        let y = linear_range(trace.iter().map(|p| p.1).chain([0.0]));
        let y = y.start..y.end + (y.end - y.start);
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
            .shrink((w * 50 / 100, h * 9 / 100), (w * 47 / 100, h * 36 / 100));
        inset.fill(&WHITE)?;
        let (iw, ih) = inset.dim_in_pixel();
        inset.draw(&Rectangle::new(
            [(0, 0), (iw as i32 - 1, ih as i32 - 1)],
            BLACK.stroke_width(1),
        ))?;
        draw_spectrum(
            &inset,
            "power spectrum of h",
            &spectrum,
            peak,
            "power [m² s]",
            INSET,
        )
    })
}

/// Paper Fig. 4d: kinetic energy lost on the cold plate and injected on the hot one against drop
/// height, with the equilibrium height [m] marked if given.
pub fn fig4d(path: &Path, points: &[SweepPoint], equilibrium: Option<f64>) -> Result<()> {
    let energies = |energy: fn(&SweepPoint) -> f64| {
        let cm_uj = points
            .iter()
            .map(|p| (p.drop_height * 1e2, energy(p) * 1e6));
        drawable(cm_uj, LOG, LIN)
    };
    let lost = energies(|p| p.energy_loss);
    let injected = energies(|p| p.energy_injection);
    let eq_cm = equilibrium.map(|h| h * 1e2);
    render(path, ONE_PANEL, |root| {
        let x = log_range(lost.iter().chain(&injected).map(|p| p.0).chain(eq_cm));
        let y = linear_range(lost.iter().chain(&injected).map(|p| p.1));
        let caption = "Fig. 4d: kinetic energy lost and injected";
        let mut c = chart(root, caption, log_axis(x), y, MAIN)?;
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
    let against_height = |forces: &[f64]| {
        drawable(
            heights.iter().zip(forces).map(|(h, f)| (h * 1e2, *f)),
            LOG,
            LOG,
        )
    };
    let forces = |p: &KappaPoint| against_height(&p.mean_forces);
    let hertz = against_height(hertz_mean_force);
    let by_residual = |a: &&KappaPoint, b: &&KappaPoint| a.residual.total_cmp(&b.residual);
    let best = points.iter().min_by(by_residual);
    let worst = points
        .iter()
        .max_by(by_residual)
        .filter(|w| best.is_some_and(|b| !std::ptr::eq(*w, b)));
    let best_forces = best.map(forces).unwrap_or_default();
    let worst_forces = worst.map(forces).unwrap_or_default();
    let residuals = drawable(points.iter().map(|p| (p.kappa, p.residual)), LIN, LOG);
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);

        let all = || hertz.iter().chain(&best_forces).chain(&worst_forces);
        let x = log_range(all().map(|p| p.0));
        let y = log_range(all().map(|p| p.1));
        let caption = "Supp. Fig. 5b: mean force against Hertz";
        let mut c = chart(&left, caption, log_axis(x), log_axis(y), MAIN)?;
        axes(&mut c, "drop height H [cm]", "mean force F_av [N]", MAIN)?;
        c.draw_series(DashedLineSeries::new(
            hertz.iter().copied(),
            10,
            6,
            BLACK.stroke_width(2),
        ))?
        .label("Hertz")
        .legend(dashed_legend);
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
        let mut c = chart(&right, caption, x, log_axis(y), MAIN)?;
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
    let against_n = |values: &dyn Fn(&ConvergePoint) -> Option<f64>| {
        drawable(
            points.iter().filter_map(|p| Some((n(p), values(p)?))),
            LOG,
            LIN,
        )
    };
    let lost = against_n(&|p| Some(p.energy_loss * 1e6));
    let injected = against_n(&|p| Some(p.energy_injection * 1e6));
    let freq = against_n(&|p| Some(p.gap_frequency? * 1e-3));
    let max_gap = against_n(&|p| Some(p.max_gap * 1e6));
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);
        let x = log_range(points.iter().map(n));

        let y = linear_range(lost.iter().chain(&injected).map(|p| p.1));
        let caption = "Supp. Fig. 6c: energy against N";
        let mut c = chart(&left, caption, log_axis(x.clone()), y, MAIN)?;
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
        let mut c = chart(&right, caption, log_axis(x.clone()), y, look)?
            .set_secondary_coord(log_axis(x), linear_range(max_gap.iter().map(|p| p.1)));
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
    let shown: Vec<&TradeoffRow> = rows
        .iter()
        .filter(|r| is_drawable(at(r), LOG, LOG))
        .collect();
    render(path, ONE_PANEL, |root| {
        let x = log_range(shown.iter().map(|r| r.wall_seconds));
        let y = log_range(shown.iter().map(|r| at(r).1).chain([0.01]));
        let caption = "Speed-accuracy trade of the steppers";
        let mut c = chart(root, caption, log_axis(x), log_axis(y), MAIN)?;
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

/// Paper Fig. 1d-f: rebound height against bounce number for labelled sequences of heights [m]
/// (bounce n_b is the index), points joined by thin lines. Labels containing "cold" are drawn in
/// blues with open circles, the others in reds and oranges with filled ones.
pub fn bounce_heights(path: &Path, series: &[(&str, Vec<f64>)], title: &str) -> Result<()> {
    let (mut cold, mut hot) = (0, 0);
    let drawn: Vec<_> = series
        .iter()
        .map(|(label, heights)| {
            let style = if label.contains("cold") {
                cold += 1;
                Style::thin(COLD_SHADES[(cold - 1) % COLD_SHADES.len()], false)
            } else {
                hot += 1;
                Style::thin(HOT_SHADES[(hot - 1) % HOT_SHADES.len()], true)
            };
            let cm = heights.iter().enumerate().map(|(n, h)| (n as f64, h * 1e2));
            (*label, style, drawable(cm, LIN, LIN))
        })
        .collect();
    let bounces = series.iter().map(|s| s.1.len()).max().unwrap_or(0).max(1);
    render(path, ONE_PANEL, |root| {
        let x = -0.5..bounces as f64 - 0.5;
        let all = || drawn.iter().flat_map(|d| &d.2);
        // Headroom above the data keeps the legend off it.
        let y = linear_range(all().map(|p| p.1).chain([0.0]));
        let y = y.start..y.end + 0.2 * (y.end - y.start);
        let mut c = chart(root, title, x, y, MAIN)?;
        // No more labels than bounces, so the ticks fall on whole bounce numbers.
        let labels = bounces.min(11);
        axes_counted(
            &mut c,
            "bounce number n_b [-]",
            "rebound height [cm]",
            MAIN,
            labels,
        )?;
        for (label, style, points) in &drawn {
            c.draw_series(style.elements(points))?
                .label(*label)
                .legend(style.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)
    })
}

/// Paper Fig. 2a-b (top): height of the sphere's bottom (`height` [m]) against time (`t` [s]),
/// with the plate at zero.
pub fn trajectory(path: &Path, t: &[f64], height: &[f64], title: &str) -> Result<()> {
    let trace = drawable(t.iter().zip(height).map(|(t, h)| (*t, h * 1e2)), LIN, LIN);
    render(path, ONE_PANEL, |root| {
        let x = linear_range(trace.iter().map(|p| p.0));
        let y = linear_range(trace.iter().map(|p| p.1).chain([0.0]));
        let mut c = chart(root, title, x.clone(), y, MAIN)?;
        axes(
            &mut c,
            "time t [s]",
            "height of the sphere's bottom [cm]",
            MAIN,
        )?;
        c.draw_series(LineSeries::new(
            [(x.start, 0.0), (x.end, 0.0)],
            BLACK.mix(0.4),
        ))?;
        c.draw_series(LineSeries::new(trace.iter().copied(), BLUE.stroke_width(2)))?;
        Ok(())
    })
}

/// Paper Fig. 2c: kinetic energy lost on the cold plate (`loss`), injected on the hot one per
/// bounce (`injection`) and binned by drop height (`injection_binned`), all as (drop height [m],
/// energy [J]); the intersection height [m] is marked if given.
pub fn fig2c(
    path: &Path,
    loss: &[(f64, f64)],
    injection: &[(f64, f64)],
    injection_binned: &[(f64, f64)],
    intersection: Option<f64>,
) -> Result<()> {
    let cm_uj =
        |points: &[(f64, f64)]| drawable(points.iter().map(|(h, e)| (h * 1e2, e * 1e6)), LOG, LIN);
    let (lost, injected, binned) = (cm_uj(loss), cm_uj(injection), cm_uj(injection_binned));
    let star_cm = intersection.map(|h| h * 1e2).filter(|h| *h > 0.0);
    render(path, ONE_PANEL, |root| {
        let all = || lost.iter().chain(&injected).chain(&binned);
        let x = log_range(all().map(|p| p.0).chain(star_cm));
        let y = linear_range(all().map(|p| p.1).chain([0.0]));
        let caption = "Fig. 2c: kinetic energy lost and injected";
        let mut c = chart(root, caption, log_axis(x), y, MAIN)?;
        axes(&mut c, "drop height H [cm]", "kinetic energy [μJ]", MAIN)?;
        let dot = LIGHT_RED.filled();
        c.draw_series(injected.iter().map(|&p| Circle::new(p, 3, dot)))?
            .label("injected on the hot plate, per bounce")
            .legend(move |(x, y)| Circle::new((x + GLYPH_CENTER, y), 3, dot));
        let cold = Style::line(BLUE, false);
        c.draw_series(cold.elements(&lost))?
            .label("lost on the cold plate")
            .legend(cold.legend());
        let hot = Style::line(RED, true);
        c.draw_series(hot.elements(&binned))?
            .label("injected on the hot plate, binned")
            .legend(hot.legend());
        if let Some(h) = star_cm {
            mark(
                &mut c,
                Mark::X(h),
                &format!("H* = {h:.1} cm"),
                BLACK,
                true,
                MAIN,
            )?;
        }
        legend(&mut c, SeriesLabelPosition::UpperLeft, MAIN)
    })
}

/// Paper Supp. Fig. 3c-d, at drop heights `heights` [m]. Left: peak force [N] on the cold and
/// hot plates against Hertz's eq. 4, log-log. Right: contact time [s] against Hertz's eq. 5,
/// log-log, or with a linear time axis if the times span less than a decade.
#[allow(clippy::too_many_arguments)]
pub fn supp_fig3(
    path: &Path,
    heights: &[f64],
    peak_cold: &[f64],
    peak_hot: &[f64],
    contact_cold: &[f64],
    contact_hot: &[f64],
    hertz_peak: &[f64],
    hertz_contact: &[f64],
) -> Result<()> {
    let against_height = |values: &[f64], scale: f64, log_y: bool| {
        drawable(
            heights
                .iter()
                .zip(values)
                .map(|(h, v)| (h * 1e2, v * scale)),
            LOG,
            log_y,
        )
    };
    let forces = [peak_cold, peak_hot, hertz_peak].map(|v| against_height(v, 1.0, LOG));
    let times = [contact_cold, contact_hot, hertz_contact].map(|v| against_height(v, 1e3, LOG));
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);
        let x = log_range(forces.iter().chain(&times).flatten().map(|p| p.0));

        let y = log_range(forces.iter().flatten().map(|p| p.1));
        compare_panel(
            &left,
            "Supp. Fig. 3c: peak force",
            (log_axis(x.clone()), log_axis(y)),
            "peak force F_max [N]",
            &forces,
            "Hertz, eq. 4",
            SeriesLabelPosition::UpperLeft,
        )?;

        let caption = "Supp. Fig. 3d: contact time";
        let desc = "contact time t_c [ms]";
        let position = SeriesLabelPosition::UpperRight;
        let values = || times.iter().flatten().map(|p| p.1);
        let spread = bounds(values()).map_or(1.0, |(lo, hi)| hi / lo);
        if spread >= 10.0 {
            let y = log_axis(log_range(values()));
            let ranges = (log_axis(x), y);
            compare_panel(
                &right,
                caption,
                ranges,
                desc,
                &times,
                "Hertz, eq. 5",
                position,
            )
        } else {
            let ranges = (log_axis(x), linear_range(values()));
            compare_panel(
                &right,
                caption,
                ranges,
                desc,
                &times,
                "Hertz, eq. 5",
                position,
            )
        }
    })
}

/// Paper Fig. 2d: the sphere's mass (`mass` [kg]) against time (`t` [s]).
pub fn mass_loss(path: &Path, t: &[f64], mass: &[f64]) -> Result<()> {
    let points = drawable(t.iter().zip(mass).map(|(t, m)| (*t, m * 1e3)), LIN, LIN);
    render(path, ONE_PANEL, |root| {
        let x = linear_range(points.iter().map(|p| p.0));
        let y = linear_range(points.iter().map(|p| p.1));
        let caption = "Fig. 2d: mass of the sphere";
        let mut c = chart(root, caption, x, y, MAIN)?;
        axes(&mut c, "time t [s]", "mass m [g]", MAIN)?;
        c.draw_series(Style::line(RED, true).elements(&points))?;
        Ok(())
    })
}

/// A power spectrum (`freqs` [Hz], `power` in `unit`) from 0 to 10 kHz on a log power axis,
/// marking its highest peak above 0.2 kHz.
pub fn spectrum(path: &Path, freqs: &[f64], power: &[f64], title: &str, unit: &str) -> Result<()> {
    let (points, peak) = spectrum_series(freqs, power);
    let unit = if unit.trim().is_empty() { "a.u." } else { unit };
    render(path, ONE_PANEL, |root| {
        draw_spectrum(root, title, &points, peak, &format!("power [{unit}]"), MAIN)
    })
}

/// Pixel size of the top-down tracks figure.
const TRACKS_SIZE: (u32, u32) = (900, 900);
/// Background of the tracks' plotting area, dark as in the paper's Fig. 1a.
const TRACKS_BACKGROUND: RGBColor = RGBColor(22, 22, 28);
/// The plate's outline on the dark background.
const PLATE_OUTLINE: RGBColor = RGBColor(190, 190, 190);
/// Most tracks named in the legend of the tracks figure; more are drawn without one.
const TRACKS_IN_LEGEND: usize = 10;

/// Paper Fig. 1a: top-down tracks of spheres on the plate, as (sphere id, (x [m], y [m]) in
/// time order), one colour per id (the recording's, [`super::recording::sphere_color`]), each
/// ending in a filled circle at its last point, with the plate's outline: a square of
/// half-size `plate_radius` [m] for a flat plate, a circle of that radius for a dish. Equal
/// aspect, axes in cm.
pub fn tracks(
    path: &Path,
    tracks: &[(usize, Vec<(f64, f64)>)],
    plate_radius: f64,
    dish: bool,
    title: &str,
) -> Result<()> {
    let drawn: Vec<(usize, Vec<(f64, f64)>)> = tracks
        .iter()
        .map(|(id, points)| {
            let cm = points.iter().map(|(x, y)| (x * 1e2, y * 1e2));
            (*id, drawable(cm, LIN, LIN))
        })
        .collect();
    let r = plate_radius * 1e2;
    let outline: Vec<(f64, f64)> = if !(r.is_finite() && r > 0.0) {
        Vec::new()
    } else if dish {
        (0..=96)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 96.0;
                (r * a.cos(), r * a.sin())
            })
            .collect()
    } else {
        vec![(-r, -r), (r, -r), (r, r), (-r, r), (-r, -r)]
    };
    // Half the span shown: everything drawn, centred on the plate, padded 5 %.
    let reach = drawn
        .iter()
        .flat_map(|t| &t.1)
        .chain(&outline)
        .map(|p| p.0.abs().max(p.1.abs()))
        .fold(0.0, f64::max);
    let half = if reach > 0.0 { 1.05 * reach } else { 1.0 };
    render(path, TRACKS_SIZE, |root| {
        let area = root.titled(title, (FONT, MAIN.caption))?;
        let mut c = equal_aspect_chart(&area, half, MAIN)?;
        c.plotting_area().fill(&TRACKS_BACKGROUND)?;
        axes(&mut c, "x [cm]", "y [cm]", MAIN)?;
        c.draw_series(LineSeries::new(
            outline.iter().copied(),
            PLATE_OUTLINE.stroke_width(2),
        ))?;
        for (id, points) in &drawn {
            let [r, g, b] = super::recording::sphere_color(*id);
            let style = Style::line(RGBColor(r, g, b), true);
            let series = c.draw_series(
                std::iter::once(
                    PathElement::new(points.clone(), style.color.stroke_width(2)).into_dyn(),
                )
                .chain(
                    points
                        .last()
                        .map(|&p| Circle::new(p, 6, style.marker()).into_dyn()),
                ),
            )?;
            if drawn.len() <= TRACKS_IN_LEGEND {
                series.label(format!("sphere {id}")).legend(style.legend());
            }
        }
        if !drawn.is_empty() && drawn.len() <= TRACKS_IN_LEGEND {
            legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)?;
        }
        Ok(())
    })
}

/// A chart on `area` (no caption; label areas as in `look`) whose axes span at least
/// `-half..half` each, widened along one so that a unit is as long on both.
fn equal_aspect_chart<'a, 'b>(
    area: &'a Area<'b>,
    half: f64,
    look: Look,
) -> DrawResult<Chart<'a, 'b, RangedCoordf64, RangedCoordf64>> {
    let build = |x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(area)
            .margin(look.margin)
            .x_label_area_size(look.x_area)
            .y_label_area_size(look.y_area)
            .right_y_label_area_size(look.right_area)
            .build_cartesian_2d(x, y)
    };
    // Building without a caption draws nothing, so a first chart can measure the plotting area.
    let (w, h) = build(0.0..1.0, 0.0..1.0)?.plotting_area().dim_in_pixel();
    let aspect = w.max(1) as f64 / h.max(1) as f64;
    let (hx, hy) = if aspect >= 1.0 {
        (half * aspect, half)
    } else {
        (half, half / aspect)
    };
    Ok(build(-hx..hx, -hy..hy)?)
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
                hertz_peak_force: 1.0,
                hertz_contact_time: 1e-2,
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

    #[test]
    fn bounce_heights_writes_png() {
        let cold: Vec<f64> = (0..12).map(|n| 0.06 * 0.7_f64.powi(n)).collect();
        let hot: Vec<f64> = (0..12).map(|n| 0.03 + 0.03 * 0.6_f64.powi(n)).collect();
        let low: Vec<f64> = (0..12).map(|n| 0.03 - 0.028 * 0.6_f64.powi(n)).collect();
        let series = [("cold, 6 cm", cold), ("hot, 6 cm", hot), ("hot, 2 mm", low)];
        let path = temp_png("bounce-heights");
        bounce_heights(&path, &series, "Fig. 1d-f: test").unwrap();
        assert_png(&path);
    }

    #[test]
    fn trajectory_writes_png() {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-3).collect();
        let height: Vec<f64> = t
            .iter()
            .map(|&t| {
                let phase = t % 0.2 - 0.1;
                0.05 - 0.5 * 9.81 * phase * phase
            })
            .collect();
        let path = temp_png("trajectory");
        trajectory(&path, &t, &height, "Fig. 2a: test").unwrap();
        assert_png(&path);
    }

    #[test]
    fn fig2c_writes_png() {
        let heights = [0.002_f64, 0.005, 0.01, 0.02, 0.05, 0.1];
        let loss: Vec<(f64, f64)> = heights.iter().map(|&h| (h, 1e-4 * h)).collect();
        let injection: Vec<(f64, f64)> = (0..60)
            .map(|i| {
                let h = 0.002 * 1.07_f64.powi(i);
                (h, 3e-6 * (1.0 + 0.3 * (i as f64).sin()))
            })
            .collect();
        let binned: Vec<(f64, f64)> = heights.iter().map(|&h| (h, 3e-6)).collect();
        let path = temp_png("fig2c");
        fig2c(&path, &loss, &injection, &binned, Some(0.03)).unwrap();
        assert_png(&path);
    }

    #[test]
    fn supp_fig3_writes_png() {
        let heights = [0.005_f64, 0.01, 0.02, 0.05, 0.1];
        let hertz_peak: Vec<f64> = heights.iter().map(|h| 5.0 * h.powf(0.6)).collect();
        let hertz_contact: Vec<f64> = heights.iter().map(|h| 5e-3 * h.powf(-0.1)).collect();
        let scaled = |v: &[f64], k: f64| v.iter().map(|x| x * k).collect::<Vec<f64>>();
        let path = temp_png("supp-fig3");
        supp_fig3(
            &path,
            &heights,
            &scaled(&hertz_peak, 0.9),
            &scaled(&hertz_peak, 0.85),
            &scaled(&hertz_contact, 1.1),
            &scaled(&hertz_contact, 1.15),
            &hertz_peak,
            &hertz_contact,
        )
        .unwrap();
        assert_png(&path);
    }

    #[test]
    fn mass_loss_writes_png() {
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 30.0).collect();
        let mass: Vec<f64> = t.iter().map(|t| 0.5e-3 * (1.0 - 2e-4 * t)).collect();
        let path = temp_png("mass-loss");
        mass_loss(&path, &t, &mass).unwrap();
        assert_png(&path);
    }

    #[test]
    fn tracks_writes_png() {
        let track = |id: usize, phase: f64| {
            let points = (0..200)
                .map(|i| {
                    let a = phase + i as f64 * 0.05;
                    (0.03 * a.cos() + 0.01 * id as f64, 0.02 * (1.3 * a).sin())
                })
                .collect();
            (id, points)
        };
        let tracks = [track(0, 0.0), track(1, 1.0), track(2, 2.5), (3, Vec::new())];
        for (dish, name) in [(false, "tracks-flat"), (true, "tracks-dish")] {
            let path = temp_png(name);
            super::tracks(&path, &tracks, 0.05, dish, "Fig. 1a: test").unwrap();
            assert_png(&path);
        }
    }

    #[test]
    fn spectrum_writes_png() {
        let freqs: Vec<f64> = (0..400).map(|i| i as f64 * 50.0).collect();
        let power: Vec<f64> = freqs
            .iter()
            .map(|&f| 1e-12 / (1.0 + ((f - 3200.0) / 150.0).powi(2)) + 1e-18)
            .collect();
        let path = temp_png("spectrum");
        spectrum(&path, &freqs, &power, "Spectrum: test", "m² s").unwrap();
        assert_png(&path);
    }
}
