//! The track statistics of one or more datasets, overlaid: MSD, VACF, speed distribution, g(r),
//! F_s(k, t), α₂(t), G_s(r, t), velocity components, S(k), g₆(r), cluster sizes, number
//! fluctuations, C_vv(r) and free times.

use super::*;
use leidenfrost_tracks::TrackStats;

/// Pixel size of the statistics figure (5 × 3 panels).
const PANELS: (u32, u32) = (3000, 1650);

/// Colours of the datasets, in turn.
const DATASET_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// One panel of curves, one per dataset, drawn in the datasets' styles.
#[allow(clippy::too_many_arguments)]
fn panel<X, Y>(
    area: &Area<'_>,
    title: &str,
    x: X,
    y: Y,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
    position: SeriesLabelPosition,
) -> DrawResult
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Axis,
    Y::CoordDescType: Axis,
{
    let mut c = chart(area, title, x, y, MAIN)?;
    axes(&mut c, x_desc, y_desc, MAIN)?;
    for (k, (label, pts)) in series.iter().enumerate() {
        let st = Style::thin(
            DATASET_COLORS[k % DATASET_COLORS.len()],
            k.is_multiple_of(2),
        );
        c.draw_series(st.elements(pts))?
            .label(label.as_str())
            .legend(st.legend());
    }
    legend(&mut c, position, MAIN)
}

/// The panels after the first four: one curve per dataset from `pick`, on log or linear axes.
#[allow(clippy::too_many_arguments)]
fn curves_panel(
    area: &Area<'_>,
    sets: &[(&str, &TrackStats)],
    title: &str,
    (log_x, log_y): (bool, bool),
    x_desc: &str,
    y_desc: &str,
    position: SeriesLabelPosition,
    pick: impl Fn(&TrackStats) -> (String, Vec<(f64, f64)>),
) -> DrawResult {
    let series: Vec<(String, Vec<(f64, f64)>)> = sets
        .iter()
        .map(|(label, s)| {
            let (note, pts) = pick(s);
            let name = if note.is_empty() {
                label.to_string()
            } else {
                format!("{label}: {note}")
            };
            (name, drawable(pts, log_x, log_y))
        })
        .collect();
    let xs = || series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
    let ys = || series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
    match (log_x, log_y) {
        (true, true) => panel(
            area,
            title,
            log_axis(log_range(xs())),
            log_axis(log_range(ys())),
            x_desc,
            y_desc,
            &series,
            position,
        ),
        (true, false) => panel(
            area,
            title,
            log_axis(log_range(xs())),
            linear_range(ys().chain([0.0])),
            x_desc,
            y_desc,
            &series,
            position,
        ),
        (false, true) => panel(
            area,
            title,
            linear_range(xs()),
            log_axis(log_range(ys())),
            x_desc,
            y_desc,
            &series,
            position,
        ),
        (false, false) => panel(
            area,
            title,
            linear_range(xs().chain([0.0])),
            linear_range(ys().chain([0.0])),
            x_desc,
            y_desc,
            &series,
            position,
        ),
    }
}

fn centres(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}

/// Fifteen panels for labelled datasets: the MSD against lag time (log-log), the normalised
/// VACF, the horizontal speed distribution and the pair correlation g(r) (r in diameters of
/// `diameter` [m]); then F_s(k, t) at the first wavenumber, α₂(t), G_s(r, t) at the middle van
/// Hove lag, the x velocity component's density (log), S(k) (k in 2π / diameter), g₆(r),
/// the cluster-size distribution, ΔN against ⟨N⟩, C_vv(r), the free-time distribution and the
/// y velocity component's density.
pub fn track_stats(path: &Path, sets: &[(&str, &TrackStats)], diameter: f64) -> Result<()> {
    render(path, PANELS, |root| {
        let panels = root.split_evenly((3, 5));
        msd_panel(&panels[0], sets)?;
        vacf_panel(&panels[1], sets)?;
        speed_panel(&panels[2], sets)?;
        pair_correlation_panel(&panels[3], sets, diameter)?;
        displacement_panels(&panels[4..7], sets)?;
        velocity_component_panel(&panels[7], sets, 0, SeriesLabelPosition::UpperRight)?;
        structure_panels(&panels[8..13], sets, diameter)?;
        free_time_panel(&panels[13], sets)?;
        velocity_component_panel(&panels[14], sets, 1, SeriesLabelPosition::LowerRight)
    })
}

/// The style of the `k`-th dataset.
fn dataset_style(k: usize) -> Style {
    Style::thin(
        DATASET_COLORS[k % DATASET_COLORS.len()],
        k.is_multiple_of(2),
    )
}

/// Pairs `x[i]` with `y[i]`.
fn zip(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

/// The MSD against lag time, log-log, in cm².
fn msd_panel(area: &Area<'_>, sets: &[(&str, &TrackStats)]) -> DrawResult {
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
        area,
        "mean-squared displacement",
        log_axis(log_range(all().map(|p| p.0))),
        log_axis(log_range(all().map(|p| p.1))),
        MAIN,
    )?;
    axes(&mut c, "lag time [s]", "MSD [cm²]", MAIN)?;
    for (k, ((label, _), pts)) in sets.iter().zip(&msd).enumerate() {
        let s = dataset_style(k);
        c.draw_series(s.elements(pts))?
            .label(*label)
            .legend(s.legend());
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft, MAIN)
}

/// The normalised VACF, with each dataset's persistence time where it has one.
fn vacf_panel(area: &Area<'_>, sets: &[(&str, &TrackStats)]) -> DrawResult {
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
        area,
        "velocity autocorrelation",
        linear_range(all().map(|p| p.0)),
        linear_range(all().map(|p| p.1).chain([0.0, 1.0])),
        MAIN,
    )?;
    axes(&mut c, "lag time [s]", "C(t) / C(0) [-]", MAIN)?;
    for (k, ((label, s), pts)) in sets.iter().zip(&vacf).enumerate() {
        let st = dataset_style(k);
        let name = match s.vacf.persistence_time {
            Some(t) => format!("{label}: persistence {} s", num(t)),
            None => label.to_string(),
        };
        c.draw_series(st.elements(pts))?
            .label(name)
            .legend(st.legend());
    }
    legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)
}

/// The horizontal speed distribution, with each dataset's mean speed.
fn speed_panel(area: &Area<'_>, sets: &[(&str, &TrackStats)]) -> DrawResult {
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
        area,
        "horizontal speed",
        linear_range(all().map(|p| p.0).chain([0.0])),
        linear_range(all().map(|p| p.1).chain([0.0])),
        MAIN,
    )?;
    axes(&mut c, "speed [m/s]", "probability density [s/m]", MAIN)?;
    for (k, ((label, s), pts)) in sets.iter().zip(&speeds).enumerate() {
        let st = dataset_style(k);
        c.draw_series(st.elements(pts))?
            .label(format!("{label}: mean {} m/s", num(s.speed.mean)))
            .legend(st.legend());
    }
    legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)
}

/// The pair correlation g(r), r in diameters of `diameter` [m].
fn pair_correlation_panel(
    area: &Area<'_>,
    sets: &[(&str, &TrackStats)],
    diameter: f64,
) -> DrawResult {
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
        area,
        "pair correlation",
        linear_range(all().map(|p| p.0).chain([0.0])),
        linear_range(all().map(|p| p.1).chain([0.0, 1.0])),
        MAIN,
    )?;
    axes(&mut c, "distance r [diameters]", "g(r) [-]", MAIN)?;
    for (k, ((label, _), pts)) in sets.iter().zip(&pairs).enumerate() {
        let st = dataset_style(k);
        c.draw_series(st.elements(pts))?
            .label(*label)
            .legend(st.legend());
    }
    legend(&mut c, SeriesLabelPosition::UpperRight, MAIN)
}

/// The displacement family on three areas: F_s(k, t) at the first wavenumber, α₂(t) and
/// G_s(r, t) at the middle van Hove lag.
fn displacement_panels(areas: &[Area<'_>], sets: &[(&str, &TrackStats)]) -> DrawResult {
    use SeriesLabelPosition::{LowerLeft, UpperRight};
    curves_panel(
        &areas[0],
        sets,
        "self-intermediate scattering",
        (LOG, LIN),
        "lag time [s]",
        "F_s(k, t) [-]",
        LowerLeft,
        |s| {
            let f = &s.displacements.self_scattering;
            let note = match (
                f.wavenumbers.first(),
                f.relaxation_time.first().copied().flatten(),
            ) {
                (Some(k), Some(t)) => format!("k {} /m, tau {} s", num(*k), num(t)),
                (Some(k), None) => format!("k {} /m", num(*k)),
                _ => String::new(),
            };
            (
                note,
                f.fs.first().map_or(Vec::new(), |row| zip(&f.lag_time, row)),
            )
        },
    )?;
    curves_panel(
        &areas[1],
        sets,
        "non-Gaussian parameter",
        (LOG, LIN),
        "lag time [s]",
        "alpha_2(t) [-]",
        UpperRight,
        |s| {
            let a = &s.displacements.non_gaussian;
            (String::new(), zip(&a.lag_time, &a.alpha2))
        },
    )?;
    curves_panel(
        &areas[2],
        sets,
        "self van Hove",
        (LIN, LIN),
        "|displacement| [cm]",
        "density [1/cm]",
        UpperRight,
        |s| {
            let v = &s.displacements.van_hove;
            let m = v.lag_time.len() / 2;
            match (v.lag_time.get(m), v.r_edges.get(m), v.density.get(m)) {
                (Some(t), Some(e), Some(p)) => (
                    format!("lag {} s", num(*t)),
                    centres(e)
                        .iter()
                        .zip(p)
                        .map(|(r, p)| (r * 100.0, p / 100.0))
                        .collect(),
                ),
                _ => (String::new(), Vec::new()),
            }
        },
    )
}

/// The density of velocity component `axis` (0 for x, 1 for y), log, with its kurtosis.
fn velocity_component_panel(
    area: &Area<'_>,
    sets: &[(&str, &TrackStats)],
    axis: usize,
    position: SeriesLabelPosition,
) -> DrawResult {
    let (title, x_desc) = if axis == 0 {
        ("velocity component x", "v_x [m/s]")
    } else {
        ("velocity component y", "v_y [m/s]")
    };
    curves_panel(
        area,
        sets,
        title,
        (LIN, LOG),
        x_desc,
        "density [s/m]",
        position,
        |s| {
            let v = &s.velocity_components;
            let density = if axis == 0 {
                &v.density_x
            } else {
                &v.density_y
            };
            (
                format!("kurtosis {}", num(v.kurtosis[axis])),
                zip(&centres(&v.edges), density),
            )
        },
    )
}

/// The structure family on five areas: S(k) (k in 2π / `diameter`), g₆(r), the cluster sizes,
/// ΔN against ⟨N⟩ and C_vv(r) (r in diameters of `diameter` [m]).
fn structure_panels(areas: &[Area<'_>], sets: &[(&str, &TrackStats)], diameter: f64) -> DrawResult {
    use SeriesLabelPosition::{UpperLeft, UpperRight};
    let k_unit = std::f64::consts::TAU / diameter;
    curves_panel(
        &areas[0],
        sets,
        "static structure factor",
        (LIN, LIN),
        "k [2 pi / diameter]",
        "S(k) [-]",
        UpperRight,
        |s| {
            let f = &s.structure.structure_factor;
            (
                String::new(),
                f.k.iter()
                    .zip(&f.s)
                    .map(|(k, v)| (k / k_unit, *v))
                    .collect(),
            )
        },
    )?;
    curves_panel(
        &areas[1],
        sets,
        "hexatic correlation",
        (LIN, LIN),
        "distance r [diameters]",
        "g_6(r) [-]",
        UpperRight,
        |s| {
            let h = &s.structure.hexatic;
            (
                format!("psi_6 {}", num(h.global)),
                h.r.iter()
                    .zip(&h.g6)
                    .map(|(r, g)| (r / diameter, *g))
                    .collect(),
            )
        },
    )?;
    curves_panel(
        &areas[2],
        sets,
        "cluster sizes",
        (LOG, LOG),
        "size [spheres]",
        "share of clusters [-]",
        UpperRight,
        |s| {
            let c = &s.structure.clusters;
            let sizes: Vec<f64> = c.size.iter().map(|&n| n as f64).collect();
            (
                format!("mean {}", num(c.mean_size)),
                zip(&sizes, &c.fraction),
            )
        },
    )?;
    curves_panel(
        &areas[3],
        sets,
        "number fluctuations",
        (LOG, LOG),
        "<N> [-]",
        "Delta N [-]",
        UpperLeft,
        |s| {
            let n = &s.structure.number_fluctuations;
            let note = n
                .exponent
                .map_or(String::new(), |e| format!("exponent {}", num(e)));
            (note, zip(&n.mean, &n.std))
        },
    )?;
    curves_panel(
        &areas[4],
        sets,
        "velocity correlation",
        (LIN, LIN),
        "distance r [diameters]",
        "C_vv(r) [-]",
        UpperRight,
        |s| {
            let v = &s.structure.velocity;
            (
                format!("polar {}", num(v.polar_order)),
                v.r.iter()
                    .zip(&v.cvv)
                    .map(|(r, c)| (r / diameter, *c))
                    .collect(),
            )
        },
    )
}

/// The distribution of times between contacts, with the mean free path where it is finite.
fn free_time_panel(area: &Area<'_>, sets: &[(&str, &TrackStats)]) -> DrawResult {
    curves_panel(
        area,
        sets,
        "time between contacts",
        (LIN, LIN),
        "free time [s]",
        "density [1/s]",
        SeriesLabelPosition::UpperRight,
        |s| {
            let c = &s.collisions;
            let note = if c.mean_free_path.is_finite() {
                format!("free path {} cm", num(c.mean_free_path * 100.0))
            } else {
                String::new()
            };
            (note, zip(&centres(&c.time_edges), &c.time_density))
        },
    )
}
