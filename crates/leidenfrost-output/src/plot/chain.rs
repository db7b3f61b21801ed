//! Figures of the chain model: Figs. 4c-d, Supp. Figs. 3c-d, 5b-c and 6c-d, and the steppers'
//! speed-accuracy trade.

use super::*;
use leidenfrost_model::studies::{ConvergePoint, KappaPoint, SweepPoint, TradeoffRow};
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

/// The speed-accuracy trade: relative error of the rebound height (left) and of the energy
/// injection (right) against wall time (the worst errors over the rows' heights where they
/// were measured at several), one series per stepper and step policy, each point
/// labelled with its step (a given one) or its accuracy target (`a`) and N where it is not
/// 201, the default ringed, the bar (1 % rebound, 2 % injection) marked, and the frontier
/// drawn: the staircase of the settings no faster setting beats in that panel's error.
pub fn tradeoff(path: &Path, rows: &[TradeoffRow]) -> Result<()> {
    type Error = fn(&TradeoffRow) -> f64;
    let panels: [(&str, &str, Error, f64, &str); 2] = [
        (
            "Rebound height",
            "relative error of rebound height [-]",
            |r| r.worst_rebound_error.unwrap_or(r.rebound_error),
            0.01,
            "1 %",
        ),
        (
            "Energy injection",
            "relative error of energy injection [-]",
            |r| r.worst_injection_error.unwrap_or(r.injection_error),
            0.02,
            "2 %",
        ),
    ];
    let mut series: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !series.contains(&(r.stepper, r.policy)) {
            series.push((r.stepper, r.policy));
        }
    }
    let color_of = |stepper: &str, policy: &str| match (stepper, policy) {
        ("implicit", "adaptive") => RED,
        ("implicit", _) => RGBColor(230, 140, 0),
        ("explicit", "adaptive") => RGBColor(0, 150, 230),
        _ => BLUE,
    };
    let label_of = |r: &TradeoffRow| {
        let mut text = match r.accuracy {
            Some(a) => format!("a {}", sci(a)),
            None => sci(r.dt),
        };
        if r.n != leidenfrost_model::chain::PAPER_MASSES {
            text += &format!(", N {}", r.n);
        }
        text
    };
    render(path, TWO_PANELS, |root| {
        let (left, right) = root.split_horizontally(TWO_PANELS.0 / 2);
        for (area, (caption, y_desc, error, bar, bar_label)) in [left, right].iter().zip(panels) {
            let at = |r: &TradeoffRow| (r.wall_seconds, error(r).max(ERROR_FLOOR));
            let shown: Vec<&TradeoffRow> = rows
                .iter()
                .filter(|r| is_drawable(at(r), LOG, LOG))
                .collect();
            let x = log_range(shown.iter().map(|r| r.wall_seconds));
            let y = log_range(shown.iter().map(|r| at(r).1).chain([bar]));
            let mut c = chart(area, caption, log_axis(x), log_axis(y), MAIN)?;
            axes(&mut c, "wall time of one hot impact [s]", y_desc, MAIN)?;
            mark(&mut c, Mark::Y(bar), bar_label, BLACK, true, MAIN)?;
            // The frontier: by wall time, each setting more accurate than every faster one.
            let mut by_wall: Vec<(f64, f64)> = shown.iter().map(|r| at(r)).collect();
            by_wall.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut front: Vec<(f64, f64)> = Vec::new();
            for p in by_wall {
                if front.last().is_none_or(|q| p.1 < q.1) {
                    if let Some(&q) = front.last() {
                        front.push((p.0, q.1));
                    }
                    front.push(p);
                }
            }
            let grey = RGBColor(150, 150, 150);
            c.draw_series([PathElement::new(front, grey.stroke_width(3))])?
                .label("frontier")
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 2 * GLYPH_CENTER, y)], grey.stroke_width(3))
                });
            for (stepper, policy) in &series {
                let color = color_of(stepper, policy);
                let mine: Vec<&&TradeoffRow> = shown
                    .iter()
                    .filter(|r| r.stepper == *stepper && r.policy == *policy)
                    .collect();
                let style = Style::points(color, *policy == "adaptive");
                let pts: Vec<(f64, f64)> = mine.iter().map(|r| at(r)).collect();
                c.draw_series(style.elements(&pts))?
                    .label(format!("{stepper}, {policy}"))
                    .legend(style.legend());
                let font = (FONT, MAIN.label * 4 / 5).into_font().color(&color);
                for r in mine {
                    c.plotting_area().draw(
                        &(EmptyElement::at(at(r)) + Text::new(label_of(r), (9, -4), font.clone())),
                    )?;
                    if r.default {
                        c.plotting_area().draw(
                            &(EmptyElement::at(at(r))
                                + Circle::new((0, 0), 11, color.stroke_width(2))
                                + Text::new("default", (-30, 14), font.clone())),
                        )?;
                    }
                }
            }
            legend(&mut c, SeriesLabelPosition::LowerLeft, MAIN)?;
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{assert_png, temp_png};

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
        let row = |stepper, policy, dt: f64, accuracy, wall, err| TradeoffRow {
            stepper,
            policy,
            n: 51,
            dt,
            dt_min: dt,
            dt_max: dt,
            accuracy,
            default: accuracy.is_some(),
            wall_seconds: wall,
            steps: 1000,
            rejected_steps: 0,
            rebound_height: 0.01,
            rebound_error: err,
            energy_injection: 1e-6,
            injection_error: 5.0 * err,
            speedup: 1.0,
            worst_rebound_error: None,
            worst_injection_error: None,
            worst_at: None,
            frontier: true,
        };
        let rows = [
            row("explicit", "fixed", 1e-8, None, 10.0, 0.0),
            row("explicit", "fixed", 1e-7, None, 1.0, 3e-4),
            row("implicit", "fixed", 1e-6, None, 0.2, 2e-3),
            row("implicit", "adaptive", 3.2e-6, Some(2.5e-3), 0.08, 2e-3),
        ];
        let path = temp_png("tradeoff");
        tradeoff(&path, &rows).unwrap();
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
}
