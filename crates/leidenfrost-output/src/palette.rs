//! Sphere colours, shared by the recording and the figures (a sphere has one colour everywhere).

/// Colours of spheres 0 to 9 (Tableau 10); later ids get hues a golden angle apart.
const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// The colour of sphere `id`, as RGB; shared by the recording and the figures.
pub fn sphere_color(id: usize) -> [u8; 3] {
    if let Some(c) = PALETTE.get(id) {
        return *c;
    }
    // Golden-angle hues, at a saturation and value that read on light and dark backgrounds.
    let hue = (id as f64 * 0.618_033_988_749_895).fract() * 6.0;
    let (s, v) = (0.75, 0.85);
    let c = v * s;
    let x = c * (1.0 - (hue % 2.0 - 1.0).abs());
    let (r, g, b) = match hue as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|u| ((u + m) * 255.0).round() as u8)
}
