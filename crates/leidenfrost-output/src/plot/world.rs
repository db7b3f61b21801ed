//! Figures of the many-sphere world: Fig. 1a's top-down tracks.

use super::*;
use leidenfrost_world::plate::Plate;

/// Pixel size of the top-down tracks figure: the plate's square and, to its right, the key.
const TRACKS_SIZE: (u32, u32) = (900 + TRACKS_KEY_WIDTH, 900);
/// Width of the key's strip beside the plate, px: the key never covers a track.
const TRACKS_KEY_WIDTH: u32 = 130;
/// Background of the tracks' plotting area, dark as in the paper's Fig. 1a.
const TRACKS_BACKGROUND: RGBColor = RGBColor(22, 22, 28);
/// The plate's outline on the dark background.
const PLATE_OUTLINE: RGBColor = RGBColor(190, 190, 190);
/// Most tracks named in the legend of the tracks figure; more are drawn without one.
const TRACKS_IN_LEGEND: usize = 10;

/// Paper Fig. 1a: top-down tracks of spheres on the plate, as (sphere id, (x [m], y [m]) in
/// time order), one colour per id (the recording's, [`crate::palette::sphere_color`]), each
/// ending in a filled circle at its last point, with the plate's outline: a square of
/// half-size `plate.radius` for a flat plate, a circle of that radius for a dish. Equal
/// aspect, axes in cm.
pub fn tracks(
    path: &Path,
    tracks: &[(usize, Vec<(f64, f64)>)],
    plate: &Plate,
    title: &str,
) -> Result<()> {
    let dish = plate.curvature_radius().is_some();
    let drawn: Vec<(usize, Vec<(f64, f64)>)> = tracks
        .iter()
        .map(|(id, points)| {
            let cm = points.iter().map(|(x, y)| (x * 1e2, y * 1e2));
            (*id, drawable(cm, LIN, LIN))
        })
        .collect();
    let r = plate.radius * 1e2;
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
    let keyed = !drawn.is_empty() && drawn.len() <= TRACKS_IN_LEGEND;
    render(path, TRACKS_SIZE, |root| {
        let area = root.titled(title, (FONT, MAIN.caption))?;
        let (area, key) = area.split_horizontally(area.dim_in_pixel().0 - TRACKS_KEY_WIDTH);
        let mut c = equal_aspect_chart(&area, half, MAIN)?;
        c.plotting_area().fill(&TRACKS_BACKGROUND)?;
        axes(&mut c, "x [cm]", "y [cm]", MAIN)?;
        c.draw_series(LineSeries::new(
            outline.iter().copied(),
            PLATE_OUTLINE.stroke_width(2),
        ))?;
        for (id, points) in &drawn {
            let [r, g, b] = crate::palette::sphere_color(*id);
            let style = Style::line(RGBColor(r, g, b), true);
            c.draw_series(
                std::iter::once(
                    PathElement::new(points.clone(), style.color.stroke_width(2)).into_dyn(),
                )
                .chain(
                    points
                        .last()
                        .map(|&p| Circle::new(p, 6, style.marker()).into_dyn()),
                ),
            )?;
        }
        if keyed {
            // The key in its own strip, top-aligned with the plotting area.
            let top = c.plotting_area().get_pixel_range().1.start - key.get_base_pixel().1;
            for (row, (id, _)) in drawn.iter().enumerate() {
                let [r, g, b] = crate::palette::sphere_color(*id);
                let y = top + 10 + 22 * row as i32;
                let colour = RGBColor(r, g, b);
                key.draw(&PathElement::new([(8, y), (32, y)], colour.stroke_width(2)))?;
                key.draw(&Circle::new((20, y), 5, colour.filled()))?;
                key.draw(&Text::new(
                    format!("sphere {id}"),
                    (40, y - 8),
                    (FONT, MAIN.label),
                ))?;
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{assert_png, temp_png};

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
        for (shape, name) in [
            (leidenfrost_world::plate::PlateShape::Flat, "tracks-flat"),
            (leidenfrost_world::plate::PlateShape::Dish, "tracks-dish"),
        ] {
            let plate = Plate {
                shape,
                radius: 0.05,
                ..Plate::default()
            };
            let path = temp_png(name);
            super::tracks(&path, &tracks, &plate, "Fig. 1a: test").unwrap();
            assert_png(&path);
        }
    }
}

/// Fig. 1b's observation: how many of `spheres` are still bouncing against time [min], from
/// the times [s] each stopped (fracture, boiled away, lost), over a run of `duration` [s]; the
/// paper's "typically two to three minutes" is shaded.
pub fn survival(path: &Path, spheres: usize, stops: &[f64], duration: f64) -> Result<()> {
    let mut times: Vec<f64> = stops.iter().copied().filter(|t| t.is_finite()).collect();
    times.sort_by(f64::total_cmp);
    // A step curve: the count drops at each stop.
    let mut points = vec![(0.0, spheres as f64)];
    let mut left = spheres as f64;
    for t in &times {
        points.push((t / 60.0, left));
        left -= 1.0;
        points.push((t / 60.0, left));
    }
    points.push((duration / 60.0, left));
    let stopped = times.len();
    let median = if stopped * 2 > spheres {
        Some(times[(spheres - 1) / 2] / 60.0)
    } else {
        None
    };
    render(path, ONE_PANEL, |root| {
        let x = 0.0..(duration / 60.0).max(1e-3);
        let y = 0.0..(spheres as f64 * 1.05).max(1.0);
        let caption = match median {
            Some(m) => format!("Fig. 1b: spheres still bouncing (median lifetime {m:.2} min)"),
            None => "Fig. 1b: spheres still bouncing".to_string(),
        };
        let mut c = chart(root, &caption, x, y, MAIN)?;
        axes(&mut c, "time t [min]", "spheres bouncing [-]", MAIN)?;
        // The paper: "a sphere typically bounces for two to three minutes".
        let band_end = (duration / 60.0).min(3.0);
        if band_end > 2.0 {
            c.draw_series(std::iter::once(Rectangle::new(
                [(2.0, 0.0), (band_end, spheres as f64 * 1.05)],
                RGBColor(255, 200, 150).mix(0.35).filled(),
            )))?
            .label("paper: typically 2-3 min")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 6), (x + 2 * GLYPH_CENTER, y + 6)],
                    RGBColor(255, 200, 150).mix(0.6).filled(),
                )
            });
        }
        c.draw_series(LineSeries::new(points.iter().copied(), RED.stroke_width(2)))?
            .label("simulated")
            .legend(|(x, y)| {
                PathElement::new([(x, y), (x + 2 * GLYPH_CENTER, y)], RED.stroke_width(2))
            });
        c.configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, MAIN.label))
            .draw()?;
        Ok(())
    })
}

/// Keeps each sphere's last `seconds` of track samples, for [`tracks`] at the end of a run:
/// memory is bounded by the trail, not the run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Trails {
    seconds: f64,
    /// Samples (t [s], x [m], y [m]) by sphere id, oldest first.
    per_sphere: Vec<std::collections::VecDeque<(f64, f64, f64)>>,
}

impl Trails {
    /// Trails of `seconds` [s] for `n` spheres.
    pub fn new(n: usize, seconds: f64) -> Trails {
        Trails {
            seconds,
            per_sphere: vec![std::collections::VecDeque::new(); n],
        }
    }

    /// Each sphere's (x, y) [m] at the samples with t ≥ `t_end` − seconds, in time order.
    pub fn ending_at(&self, t_end: f64) -> Vec<(usize, Vec<(f64, f64)>)> {
        self.per_sphere
            .iter()
            .enumerate()
            .map(|(id, q)| {
                let kept = q
                    .iter()
                    .filter(|s| s.0 >= t_end - self.seconds && s.0 <= t_end)
                    .map(|s| (s.1, s.2))
                    .collect();
                (id, kept)
            })
            .collect()
    }
}

impl leidenfrost_world::sim::Observer for Trails {
    fn tracks(&mut self, t: f64, rows: &[leidenfrost_world::sim::TrackRow]) -> Result<()> {
        for r in rows {
            if r.id >= self.per_sphere.len() {
                self.per_sphere.resize(r.id + 1, Default::default());
            }
            self.per_sphere[r.id].push_back((r.t, r.x, r.y));
        }
        // Older than any trail that can still end at t or later.
        let oldest = t - self.seconds;
        for q in &mut self.per_sphere {
            while q.front().is_some_and(|s| s.0 < oldest) {
                q.pop_front();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod trail_tests {
    use super::*;
    use leidenfrost_world::sim::{Observer, TrackRow};

    #[test]
    fn trails_keep_the_last_seconds_only() {
        let mut trails = Trails::new(2, 0.42);
        let dt = 0.01;
        for k in 0..=300 {
            let t = k as f64 * dt;
            let row = |id| TrackRow {
                t,
                id,
                x: t,
                y: id as f64,
                z: 0.0,
                vx: 0.0,
                vy: 0.0,
                vz: 0.0,
            };
            // Sphere 1 is lost at t = 2 s.
            let rows: Vec<TrackRow> = if t < 2.0 {
                vec![row(0), row(1)]
            } else {
                vec![row(0)]
            };
            trails.tracks(t, &rows).unwrap();
        }
        let t_end = 3.0;
        let got = trails.ending_at(t_end);
        // Samples at t >= 2.58 s, as the whole-run filter would keep them.
        let expected: Vec<(f64, f64)> = (0..=300)
            .map(|k| k as f64 * dt)
            .filter(|t| *t >= t_end - 0.42)
            .map(|t| (t, 0.0))
            .collect();
        assert_eq!(got[0].1, expected);
        assert!(got[1].1.is_empty(), "a sphere lost long ago has no trail");
        let memory: usize = trails.per_sphere.iter().map(|q| q.len()).sum();
        assert!(memory <= 44, "{memory} samples kept");
    }
}
