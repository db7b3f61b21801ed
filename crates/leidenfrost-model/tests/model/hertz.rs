//! Hertz's formulas (Supplementary eqs. 1, 4, 5) against values computed by hand.

use leidenfrost_model::material::{STANDARD_GRAVITY, Sphere, flight_height, impact_speed};

const G: f64 = STANDARD_GRAVITY;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a / b - 1.0).abs() < rel
}

#[test]
fn hertz_stiffness_matches_hand_value() {
    // k1 = 4 * 5e4 * sqrt(7.45e-3) / (3 * 0.75) = 7672.30 N/m^1.5
    let k1 = Sphere::default().hertz_k1();
    assert!(close(k1, 7_672.300_667, 1e-9), "k1 = {k1}");
}

#[test]
fn eq1_squeeze_force_at_one_millimetre() {
    // 5e4 * sqrt(1.49e-2) / 2.25 * (1e-3)^1.5 = 0.085779 N
    let f = Sphere::default().squeeze_force(1e-3);
    assert!(close(f, 0.085_778_929, 1e-7), "F = {f}");
    assert_eq!(Sphere::default().squeeze_force(-1e-3), 0.0);
}

#[test]
fn eq4_peak_force_and_eq5_contact_time_at_paper_heights() {
    let s = Sphere::default();
    // (height, F_max [N], t_c [s]) from k1^(2/5) (5/2 M g H)^(3/5) and 3 (M/k1)^(2/5) (g H)^(-1/10)
    for (h, f, t) in [
        (0.001, 0.085_761_571, 0.010_501_313),
        (0.035, 0.723_991_641, 0.007_359_305),
        (0.1, 1.359_229_293, 0.006_625_881),
    ] {
        let v = impact_speed(h, G);
        assert!(close(s.hertz_peak_force(v), f, 1e-7), "F_max({h})");
        assert!(close(s.hertz_contact_time(v), t, 1e-7), "t_c({h})");
    }
    // Mean force = 2 M V / t_c: 0.393907 N at 3.5 cm.
    assert!(close(
        s.hertz_mean_force(impact_speed(0.035, G)),
        0.393_906_625,
        1e-7
    ));
}

#[test]
fn free_fall_speed_and_flight_height_are_inverse() {
    let v = impact_speed(0.035, G);
    assert!(close(v, 0.828_251_170, 1e-8));
    assert!(close(flight_height(v, G), 0.035, 1e-12));
    // On the Moon: sqrt(2 g H) with g = 1.62.
    assert!(close(
        impact_speed(0.035, 1.62),
        (2.0f64 * 1.62 * 0.035).sqrt(),
        1e-15
    ));
}

#[test]
fn plane_cut_area_is_zero_at_touch_and_full_at_the_centre() {
    let s = Sphere::default();
    let r = s.radius();
    assert_eq!(s.plane_cut_area(r), 0.0);
    assert_eq!(s.plane_cut_area(2.0 * r), 0.0);
    let full = std::f64::consts::PI * r * r;
    assert!(close(s.plane_cut_area(0.0), full, 1e-15));
    // Compressed by 2 mm: pi (r^2 - (r - 2e-3)^2) = pi (2 r 2e-3 - 4e-6)
    let a = s.plane_cut_area(r - 2e-3);
    assert!(close(
        a,
        std::f64::consts::PI * (2.0 * r * 2e-3 - 4e-6),
        1e-12
    ));
}
