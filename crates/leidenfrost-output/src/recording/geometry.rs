//! The recording's geometry: the plate (a flat square or the dish's cap with its grid), its
//! rim, and the static entities they are logged as, with the plots' series styles.

use super::*;

/// Colour of a hot plate.
const HOT_PLATE: [u8; 3] = [200, 70, 50];
/// Colour of a cold plate.
const COLD_PLATE: [u8; 3] = [150, 150, 155];
/// Thickness of the box drawn under a flat plate, as a fraction of its half-size.
const PLATE_THICKNESS: f64 = 0.02;
/// Lines of the dish's grid across each direction.
const DISH_GRID_LINES: usize = 12;
/// Points along each line of the dish's grid and around its edge.
const DISH_SEGMENTS: usize = 48;
/// Vertical lines of a dish's rim wall.
const RIM_POSTS: usize = 16;

impl Recorder {
    /// The plate, the view coordinates and the plots' series styles.
    pub(super) fn log_statics(&self, plate: &Plate) -> Result<()> {
        let rec = self.stream();
        self.check(rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP()))?;
        let plate_color = {
            let [r, g, b] = if plate.hot { HOT_PLATE } else { COLD_PLATE };
            Color::from_rgb(r, g, b)
        };
        let line = Radius::new_ui_points(LINE_RADIUS);
        let edge = plate_edge(plate, 0.0);
        match plate.curvature_radius() {
            None => {
                let half = plate.radius as f32;
                let thick = (PLATE_THICKNESS * plate.radius) as f32;
                self.check(
                    rec.log_static(
                        "world/plate",
                        &Boxes3D::from_centers_and_half_sizes(
                            [(0.0, 0.0, -thick / 2.0)],
                            [(half, half, thick / 2.0)],
                        )
                        .with_colors([plate_color])
                        .with_fill_mode(FillMode::Solid),
                    ),
                )?;
            }
            Some(_) => {
                let mut strips = dish_grid(plate);
                strips.push(edge.clone());
                self.check(
                    rec.log_static(
                        "world/plate",
                        &LineStrips3D::new(strips)
                            .with_colors([plate_color])
                            .with_radii([line]),
                    ),
                )?;
            }
        }
        if plate.rim_height > 0.0 {
            self.check(
                rec.log_static(
                    "world/plate/rim",
                    &LineStrips3D::new(rim(plate))
                        .with_colors([plate_color])
                        .with_radii([line]),
                ),
            )?;
        }
        let top_edge: Vec<[f32; 2]> = edge.iter().map(|p| [p[0], -p[1]]).collect();
        self.check(
            rec.log_static(
                "top/plate",
                &LineStrips2D::new([top_edge])
                    .with_colors([plate_color])
                    .with_radii([line]),
            ),
        )?;
        let n = self.radii.len();
        let colors: Vec<Color> = (0..n).map(color).collect();
        let labels: Vec<String> = (0..n).map(|id| format!("sphere {id}")).collect();
        self.check(
            rec.log_static(
                "world/spheres",
                &Points3D::update_fields()
                    .with_colors(colors.iter().copied())
                    .with_labels(labels.iter().cloned())
                    .with_show_labels(false),
            ),
        )?;
        self.check(
            rec.log_static(
                "top/spheres",
                &Points2D::update_fields()
                    .with_colors(colors.iter().copied())
                    .with_labels(labels.iter().cloned())
                    .with_show_labels(false),
            ),
        )?;
        self.check(
            rec.log_static(
                "top/tracks",
                &Points2D::update_fields()
                    .with_radii([Radius::new_ui_points(TRAIL_RADIUS)])
                    .with_colors(colors.iter().copied()),
            ),
        )?;
        let plotted = n.min(HEIGHT_PLOTTED);
        self.check(
            rec.log_static(
                "plots/height",
                &SeriesLines::new()
                    .with_colors(colors[..plotted].iter().copied())
                    .with_names(labels[..plotted].iter().map(|l| format!("{l} [m]"))),
            ),
        )?;
        self.check(rec.log_static(
            "plots/impact_energy",
            &SeriesPoints::new().with_names(["impact energy [μJ]"]),
        ))?;
        Ok(())
    }
}

/// The outline of the plate's edge at height `lift` [m] above its surface there: a square for a
/// flat plate, a circle for a dish.
pub(super) fn plate_edge(plate: &Plate, lift: f64) -> Vec<[f32; 3]> {
    let h = plate.radius;
    match plate.curvature_radius() {
        None => [(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)]
            .iter()
            .map(|&(x, y)| [x as f32, y as f32, lift as f32])
            .collect(),
        Some(_) => {
            let z = plate.surface_height(h, 0.0) + lift;
            (0..=DISH_SEGMENTS)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / DISH_SEGMENTS as f64;
                    [(h * a.cos()) as f32, (h * a.sin()) as f32, z as f32]
                })
                .collect()
        }
    }
}

/// Lines of constant x and of constant y over a dish, within its rim radius.
pub(super) fn dish_grid(plate: &Plate) -> Vec<Vec<[f32; 3]>> {
    let radius = plate.radius;
    let mut strips = Vec::new();
    for i in 1..DISH_GRID_LINES {
        let u = radius * (2.0 * i as f64 / DISH_GRID_LINES as f64 - 1.0);
        let reach = (radius * radius - u * u).max(0.0).sqrt();
        let line: Vec<(f64, f64)> = (0..=DISH_SEGMENTS)
            .map(|k| (u, reach * (2.0 * k as f64 / DISH_SEGMENTS as f64 - 1.0)))
            .collect();
        for swap in [false, true] {
            strips.push(
                line.iter()
                    .map(|&(a, b)| {
                        let (x, y) = if swap { (b, a) } else { (a, b) };
                        let z = plate.surface_height(x, y);
                        [x as f32, y as f32, z as f32]
                    })
                    .collect(),
            );
        }
    }
    strips
}

/// The rim wall: its top edge and posts down to the surface.
pub(super) fn rim(plate: &Plate) -> Vec<Vec<[f32; 3]>> {
    let bottom = plate_edge(plate, 0.0);
    let top = plate_edge(plate, plate.rim_height);
    let posts: Vec<usize> = match plate.curvature_radius() {
        // Corners and mid-sides of the square, from its outline's corners.
        None => (0..4).collect(),
        Some(_) => (0..RIM_POSTS)
            .map(|k| k * DISH_SEGMENTS / RIM_POSTS)
            .collect(),
    };
    let mut strips: Vec<Vec<[f32; 3]>> = posts.iter().map(|&k| vec![bottom[k], top[k]]).collect();
    if plate.curvature_radius().is_none() {
        // Mid-side posts of the square.
        for k in 0..4 {
            let mid = |e: &[[f32; 3]]| {
                let (a, b) = (e[k], e[k + 1]);
                [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, a[2]]
            };
            strips.push(vec![mid(&bottom), mid(&top)]);
        }
    }
    strips.push(top);
    strips
}
