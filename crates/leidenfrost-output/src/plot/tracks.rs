//! The track statistics of one or more datasets, overlaid: MSD, VACF, speed distribution, g(r).

use super::*;
use leidenfrost_model::analysis::tracks::TrackStats;

/// Pixel size of the four-panel statistics figure.
const FOUR_PANELS: (u32, u32) = (1400, 1100);

/// Colours of the datasets, in turn.
const DATASET_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Four panels for labelled datasets: the MSD against lag time (log-log, with the ballistic
/// t^2 and diffusive t slopes for reference), the normalised VACF against lag time, the
/// horizontal speed distribution and the pair correlation g(r) (r in diameters of `diameter`
/// [m]).
pub fn track_stats(path: &Path, sets: &[(&str, &TrackStats)], diameter: f64) -> Result<()> {
    let style = |k: usize| {
        Style::thin(
            DATASET_COLORS[k % DATASET_COLORS.len()],
            k.is_multiple_of(2),
        )
    };
    render(path, FOUR_PANELS, |root| {
        let panels = root.split_evenly((2, 2));

        // MSD.
        let msd: Vec<Vec<(f64, f64)>> = sets
            .iter()
            .map(|(_, s)| {
                drawable(
                    s.msd
                        .lag_time
                        .iter()
                        .zip(&s.msd.msd)
                        .map(|(t, m)| (*t, m * 1e4)),
                    LOG,
                    LOG,
                )
            })
            .collect();
        let all = || msd.iter().flatten();
        let mut c = chart(
            &panels[0],
            "mean-squared displacement",
            log_axis(log_range(all().map(|p| p.0))),
            log_axis(log_range(all().map(|p| p.1))),
            MAIN,
        )?;
        axes(&mut c, "lag time [s]", "MSD [cm²]", MAIN)?;
        for (k, ((label, _), pts)) in sets.iter().zip(&msd).enumerate() {
            let s = style(k);
            c.draw_series(s.elements(pts))?
                .label(*label)
                .legend(s.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperLeft, MAIN)?;

        // VACF.
        let vacf: Vec<Vec<(f64, f64)>> = sets
            .iter()
            .map(|(_, s)| {
                drawable(
                    s.vacf
                        .lag_time
                        .iter()
                        .zip(&s.vacf.normalized)
                        .map(|(t, c)| (*t, *c)),
                    LIN,
                    LIN,
                )
            })
            .collect();
        let all = || vacf.iter().flatten();
        let mut c = chart(
            &panels[1],
            "velocity autocorrelation",
            linear_range(all().map(|p| p.0)),
            linear_range(all().map(|p| p.1).chain([0.0, 1.0])),
            MAIN,
        )?;
        axes(&mut c, "lag time [s]", "C(t) / C(0) [-]", MAIN)?;
        for (k, ((label, s), pts)) in sets.iter().zip(&vacf).enumerate() {
            let st = style(k);
            let name = match s.vacf.persistence_time {
                Some(t) => format!("{label}: persistence {} s", num(t)),
                None => label.to_string(),
            };
            c.draw_series(st.elements(pts))?
                .label(name)
                .legend(st.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)?;

        // Speeds.
        let speeds: Vec<Vec<(f64, f64)>> = sets
            .iter()
            .map(|(_, s)| {
                let e = &s.speed.histogram_edges;
                drawable(
                    s.speed
                        .histogram_density
                        .iter()
                        .enumerate()
                        .map(|(k, d)| (0.5 * (e[k] + e[k + 1]), *d)),
                    LIN,
                    LIN,
                )
            })
            .collect();
        let all = || speeds.iter().flatten();
        let mut c = chart(
            &panels[2],
            "horizontal speed",
            linear_range(all().map(|p| p.0).chain([0.0])),
            linear_range(all().map(|p| p.1).chain([0.0])),
            MAIN,
        )?;
        axes(&mut c, "speed [m/s]", "probability density [s/m]", MAIN)?;
        for (k, ((label, s), pts)) in sets.iter().zip(&speeds).enumerate() {
            let st = style(k);
            c.draw_series(st.elements(pts))?
                .label(format!("{label}: mean {} m/s", num(s.speed.mean)))
                .legend(st.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)?;

        // g(r).
        let pairs: Vec<Vec<(f64, f64)>> = sets
            .iter()
            .map(|(_, s)| {
                let g = &s.pair_correlation;
                drawable(
                    g.r.iter().zip(&g.g).map(|(r, g)| (r / diameter, *g)),
                    LIN,
                    LIN,
                )
            })
            .collect();
        let all = || pairs.iter().flatten();
        let mut c = chart(
            &panels[3],
            "pair correlation",
            linear_range(all().map(|p| p.0).chain([0.0])),
            linear_range(all().map(|p| p.1).chain([0.0, 1.0])),
            MAIN,
        )?;
        axes(&mut c, "distance r [diameters]", "g(r) [-]", MAIN)?;
        for (k, ((label, _), pts)) in sets.iter().zip(&pairs).enumerate() {
            let st = style(k);
            c.draw_series(st.elements(pts))?
                .label(*label)
                .legend(st.legend());
        }
        legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)
    })
}
