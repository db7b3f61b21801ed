//! Figures of bounce sequences and the experiments' analysis: Figs. 1d-f, 2c and 2d.

use super::*;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{assert_png, temp_png};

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
    fn mass_loss_writes_png() {
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 30.0).collect();
        let mass: Vec<f64> = t.iter().map(|t| 0.5e-3 * (1.0 - 2e-4 * t)).collect();
        let path = temp_png("mass-loss");
        mass_loss(&path, &t, &mass).unwrap();
        assert_png(&path);
    }
}
