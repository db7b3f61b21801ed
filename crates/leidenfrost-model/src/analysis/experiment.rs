//! The experiments' analysis (Supplementary Text, "Experimental analysis"; Supp. Fig. 4).
//!
//! Load cells under the plate record when the sphere touches it. From the contact intervals:
//!
//! - [`flights`]: each flight between impact `i` (ending at `t_i^out`) and impact `i+1`
//!   (starting at `t_{i+1}^in`) lasts `dt = t_{i+1}^in - t_i^out`, peaks at
//!   `tbar = (t_{i+1}^in + t_i^out) / 2` and reaches the apex height `H_{i+1} = g dt^2 / 8`.
//! - [`trajectory`]: the height `y(t) = H_{i+1} - g (t - tbar)^2 / 2` in flight
//!   (Supplementary eq. 2) and `y = 0` in contact.
//! - [`RestitutionCurve`]: from a cold sequence of heights, `eps_i = sqrt(H_{i+1} / H_i)`,
//!   binned logarithmically in `H_i` and interpolated linearly in `log H`.
//! - [`energy_injection`]: from a hot sequence, `E_inj(H_i) = M g (H_{i+1} - eps(H_i)^2 H_i)`
//!   (Supplementary eq. 3), beside the cold loss `M g H_i (1 - eps(H_i)^2)`.
//! - [`intersection`]: the lowest drop height at which the (binned) injection falls below the
//!   loss: where a sphere dropped from higher settles.
//!
//! Logarithmic bins are anchored to decades: with `b` bins per decade, bin `k` holds the drop
//! heights `H` with `k <= b log10(H / 1 m) < k + 1`, so hot and cold data share the same bins.
//! Every bin reports the geometric mean of its heights and the arithmetic mean of its values.
//!
//! SI units everywhere: seconds, metres, kilograms, joules.

mod contacts;
mod flights;
mod injection;
mod restitution;

pub use contacts::{Contact, MAX_CONTACT_TIME, parse_contacts, read_contacts};
pub use flights::{Flight, flight_heights, flights, trajectory};
pub use injection::{
    InjectionPoint, binned_injection, energy_injection, energy_injection_pairs, intersection,
};
pub use restitution::RestitutionCurve;

/// Default number of logarithmic bins per decade of height (the command line's
/// `--bins-per-decade`).
pub const DEFAULT_BINS_PER_DECADE: f64 = 8.0;

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const G: f64 = crate::material::STANDARD_GRAVITY;
    const DEFAULT_MASS: f64 = 1.75e-3;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Contacts of a ballistic bouncer: each take-off at speed `speeds[i]`, contacts of
    /// `contact` s.
    fn ballistic(speeds: &[f64], contact: f64, g: f64) -> Vec<Contact> {
        let mut t = 0.1;
        let mut out = vec![Contact {
            t_in: t,
            t_out: t + contact,
        }];
        for &v in speeds {
            t = out.last().unwrap().t_out + 2.0 * v / g;
            out.push(Contact {
                t_in: t,
                t_out: t + contact,
            });
        }
        out
    }

    #[test]
    fn eq2_recovers_a_ballistic_parabola() {
        let g = G;
        let speeds = [0.9, 0.7, 0.5];
        let contact = 5e-3;
        let contacts = ballistic(&speeds, contact, g);
        let fl = flights(&contacts, g);
        assert_eq!(fl.len(), speeds.len());
        for (f, &v) in fl.iter().zip(&speeds) {
            let h = v * v / (2.0 * g);
            assert!(rel(f.height, h) < 1e-12, "{} vs {h}", f.height);
            assert!(rel(f.duration, 2.0 * v / g) < 1e-12);
            assert!(rel(f.apex_time, f.t_start + v / g) < 1e-12);
        }
        let dt = 1e-4;
        let samples = trajectory(&contacts, g, dt);
        let span = contacts.last().unwrap().t_out - contacts[0].t_in;
        assert_eq!(samples.len(), (span / dt).floor() as usize + 1);
        let mut in_flight = 0;
        let mut in_contact = 0;
        for &(t, y) in &samples {
            // The parabola of the flight holding t, launched at speed v from the take-off.
            let expected = contacts
                .windows(2)
                .zip(&speeds)
                .find(|(w, _)| t > w[0].t_out && t < w[1].t_in)
                .map(|(w, &v)| {
                    let s = t - w[0].t_out;
                    v * s - 0.5 * g * s * s
                });
            match expected {
                Some(y_exp) => {
                    in_flight += 1;
                    assert!((y - y_exp).abs() < 1e-12, "t = {t}: {y} vs {y_exp}");
                }
                None => {
                    in_contact += 1;
                    assert_eq!(y, 0.0, "t = {t} is in contact");
                }
            }
        }
        assert!(in_flight > 1000 && in_contact > 100);
        // The apex of the first flight is reached.
        let ymax = samples.iter().map(|s| s.1).fold(0.0, f64::max);
        assert!(rel(ymax, speeds[0].powi(2) / (2.0 * g)) < 1e-3);
        assert!(trajectory(&contacts, g, 0.0).is_empty());
        assert!(trajectory(&[], g, dt).is_empty());
    }

    fn geometric(h0: f64, ratio: f64, n: usize) -> Vec<f64> {
        std::iter::successors(Some(h0), |h| Some(h * ratio))
            .take(n)
            .collect()
    }

    #[test]
    fn constant_restitution_is_recovered_everywhere() {
        let heights = geometric(0.06, 0.8f64.powi(2), 31); // 30 bounces from 6 cm
        let curve = RestitutionCurve::from_heights(&heights, 10.0).unwrap();
        assert!(curve.heights.len() > 5);
        assert_eq!(curve.counts.iter().sum::<usize>(), 30);
        assert!(curve.heights.windows(2).all(|w| w[0] < w[1]));
        for &e in &curve.eps {
            assert!((e - 0.8).abs() < 1e-12);
        }
        let lo = heights[29];
        let hi = heights[0];
        for h in geometric(lo, 1.1, 100).into_iter().take_while(|&h| h <= hi) {
            assert!(
                (curve.eps(h) - 0.8).abs() < 1e-12,
                "eps({h}) = {}",
                curve.eps(h)
            );
        }
        for h in [1e-9, lo * 0.5, hi * 2.0, 10.0, 0.0, -1.0] {
            assert!(
                (curve.eps(h) - 0.8).abs() < 1e-12,
                "eps({h}) = {}",
                curve.eps(h)
            );
        }
        // Several sequences pool their bounces.
        let two = RestitutionCurve::from_sequences(&[&heights, &heights[..10]], 10.0).unwrap();
        assert_eq!(two.counts.iter().sum::<usize>(), 39);
    }

    /// A cold curve with `eps = a + b ln H`, one bounce per bin at the bins' centres, so the
    /// interpolation linear in `ln H` is exact between the binned points.
    fn log_linear_curve(a: f64, b: f64) -> RestitutionCurve {
        let pairs: Vec<(f64, f64)> = (-40..=0)
            .map(|k| {
                let h = 10f64.powf((k as f64 + 0.5) / 10.0);
                let e = a + b * h.ln();
                (h, e * e * h)
            })
            .collect();
        RestitutionCurve::from_pairs(&pairs, 10.0).unwrap()
    }

    #[test]
    fn restitution_interpolates_linearly_in_log_h() {
        let (a, b) = (0.9, 0.02);
        let curve = log_linear_curve(a, b);
        assert_eq!(curve.heights.len(), 41);
        assert!(curve.counts.iter().all(|&c| c == 1));
        for h in geometric(2e-4, 1.07, 200).into_iter().filter(|&h| h < 0.89) {
            let expected = a + b * h.ln();
            assert!((curve.eps(h) - expected).abs() < 1e-12, "eps({h})");
        }
        // Constant outside.
        assert_eq!(curve.eps(1e-6), curve.eps[0]);
        assert_eq!(curve.eps(5.0), *curve.eps.last().unwrap());
        // Geometric mean within a bin.
        let c = RestitutionCurve::from_pairs(&[(0.011, 0.005), (0.0125, 0.006)], 10.0).unwrap();
        assert_eq!(c.counts, vec![2]);
        assert!(rel(c.heights[0], (0.011f64 * 0.0125).sqrt()) < 1e-14);
        let mean = 0.5 * ((0.005f64 / 0.011).sqrt() + (0.006f64 / 0.0125).sqrt());
        assert!((c.eps[0] - mean).abs() < 1e-14);
    }

    #[test]
    fn restitution_rejects_bad_input() {
        assert!(RestitutionCurve::from_heights(&[], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05], 10.0).is_err());
        assert!(RestitutionCurve::from_pairs(&[], 10.0).is_err());
        let e = RestitutionCurve::from_heights(&[0.05, 0.03, 0.0], 10.0).unwrap_err();
        assert!(e.to_string().contains("bounce 2"), "{e}");
        assert!(RestitutionCurve::from_heights(&[0.05, -0.03], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05, f64::NAN], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05, 0.03], 0.0).is_err());
    }

    /// A hot sequence with injection `energy(H)` per bounce: `H' = eps(H)^2 H + E(H) / (M g)`.
    fn hot_sequence(
        h0: f64,
        n: usize,
        curve: &RestitutionCurve,
        energy: impl Fn(f64) -> f64,
    ) -> Vec<f64> {
        std::iter::successors(Some(h0), |&h| {
            let e = curve.eps(h);
            Some(e * e * h + energy(h) / (DEFAULT_MASS * G))
        })
        .take(n)
        .collect()
    }

    #[test]
    fn energy_injection_is_recovered() {
        let curve = log_linear_curve(0.9, 0.02);
        let energy = |h: f64| 2e-6 * (1.0 + 0.5 * (100.0 * h).sin());
        let hot = hot_sequence(0.06, 40, &curve, energy);
        let points = energy_injection(&hot, &curve, DEFAULT_MASS, G);
        assert_eq!(points.len(), 39);
        for (p, w) in points.iter().zip(hot.windows(2)) {
            let scale = DEFAULT_MASS * G * p.drop_height;
            assert!((p.energy_injection - energy(p.drop_height)).abs() < 1e-12 * scale);
            let e = curve.eps(w[0]);
            let loss = DEFAULT_MASS * G * w[0] * (1.0 - e * e);
            assert!((p.energy_loss - loss).abs() < 1e-15 * scale);
            assert_eq!((p.drop_height, p.next_height), (w[0], w[1]));
        }
        // Sanity: the injection is not simply the height gain.
        assert!(points.iter().any(|p| p.next_height < p.drop_height));
    }

    #[test]
    fn intersection_finds_the_known_crossing() {
        // Constant eps = 0.8 and constant injection E: loss M g H (1 - 0.64) equals E at
        // H* = E / (0.36 M g), the fixed point the hot sequences approach from both sides.
        let cold = geometric(0.2, 0.64, 40);
        let curve = RestitutionCurve::from_heights(&cold, 10.0).unwrap();
        let e = 5e-5;
        let h_star = e / (0.36 * DEFAULT_MASS * G);
        let mut points = Vec::new();
        for h0 in [0.1, 0.001, 0.002] {
            let hot = hot_sequence(h0, 12, &curve, |_| e);
            points.extend(energy_injection(&hot, &curve, DEFAULT_MASS, G));
        }
        let binned = binned_injection(&points, 10.0);
        assert!(binned.iter().any(|b| b.0 < h_star) && binned.iter().any(|b| b.0 > h_star));
        assert!(binned.iter().all(|b| rel(b.1, e) < 1e-9));
        let h = intersection(&points, &curve, DEFAULT_MASS, G, 10.0).unwrap();
        assert!(rel(h, h_star) < 1e-9, "{h} vs {h_star}");

        // A nonlinear case: injection E(H) = 2 k H - c H^2 above the loss k H below
        // H* = k / c = 2 cm, below it above; the interpolation between bins is approximate.
        let k = 0.36 * DEFAULT_MASS * G;
        let c = k / 0.02;
        let points: Vec<InjectionPoint> = geometric(1e-3, 1.05, 100)
            .into_iter()
            .map(|h| InjectionPoint {
                drop_height: h,
                next_height: f64::NAN,
                energy_injection: 2.0 * k * h - c * h * h,
                energy_loss: k * h,
            })
            .collect();
        let h = intersection(&points, &curve, DEFAULT_MASS, G, 10.0).unwrap();
        assert!(rel(h, 0.02) < 0.05, "{h}");

        // No crossing: injection above the loss everywhere, or below it everywhere.
        let above: Vec<_> = points
            .iter()
            .map(|p| InjectionPoint {
                energy_injection: 2.0 * p.energy_loss,
                ..*p
            })
            .collect();
        assert_eq!(intersection(&above, &curve, DEFAULT_MASS, G, 10.0), None);
        let below: Vec<_> = points
            .iter()
            .map(|p| InjectionPoint {
                energy_injection: 0.5 * p.energy_loss,
                ..*p
            })
            .collect();
        assert_eq!(intersection(&below, &curve, DEFAULT_MASS, G, 10.0), None);
        assert_eq!(intersection(&[], &curve, DEFAULT_MASS, G, 10.0), None);
    }

    fn parse_err(text: &str) -> String {
        match parse_contacts(text, "contacts.csv") {
            Ok(c) => panic!("accepted {text:?}: {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn contacts_parse_with_extra_columns_in_any_order() {
        let text = "\u{feff}force, t_out ,t_in\n1.0, 0.02, 0.01\n\n2.0,0.30,0.25\n";
        let c = parse_contacts(text, "x.csv").unwrap();
        assert_eq!(
            c,
            vec![
                Contact {
                    t_in: 0.01,
                    t_out: 0.02
                },
                Contact {
                    t_in: 0.25,
                    t_out: 0.30
                }
            ]
        );
        // Touching intervals and zero-length contacts are allowed.
        let c = parse_contacts("t_in,t_out\n0,1\n1,1\n1,2\n", "x.csv").unwrap();
        assert_eq!(c.len(), 3);
    }

    #[test]
    fn bad_contact_files_name_the_line() {
        let cases: [(&str, &[&str]); 11] = [
            ("", &["contacts.csv", "empty"]),
            ("  \n\n", &["empty"]),
            ("t_in,t_out\n", &["no data rows"]),
            ("t_in,force\n0,1\n", &["line 1", "column t_out is missing"]),
            ("time,t_out\n0,1\n", &["line 1", "column t_in is missing"]),
            (
                "t_in,t_out\n0,0.01\n0.1,abc\n",
                &["line 3, column t_out", "\"abc\""],
            ),
            ("t_in,t_out\n0,0.01\n,0.2\n", &["line 3, column t_in"]),
            (
                "t_in,t_out\n0,0.01\n0.2,0.1\n",
                &["line 3, column t_out", "t_out >= t_in"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.5,0.51\n0.2,0.21\n",
                &["line 4, column t_in", "sorted", "line 3"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.2,0.3\n0.25,0.31\n",
                &["line 4, column t_in", "overlap", "line 3"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.2,NaN\n",
                &["line 3, column t_out", "NaN", "finite"],
            ),
        ];
        for (text, needles) in cases {
            let msg = parse_err(text);
            for needle in needles {
                assert!(msg.contains(needle), "{text:?}: {msg:?} lacks {needle:?}");
            }
        }
        let msg = parse_err("t_in,t_out\n0,0.01\n0.2,inf\n");
        assert!(msg.contains("line 3") && msg.contains("finite"), "{msg}");
        let msg = parse_err("t_in,t_out\n0,0.01\n0.2\n");
        assert!(
            msg.contains("line 3, column t_out") && msg.contains("missing"),
            "{msg}"
        );
        // Blank lines count in the line numbers, with either line ending and a BOM.
        let msg = parse_err("t_in,t_out\n\n0,0.01\n\n0.2,x\n");
        assert!(msg.contains("line 5, column t_out"), "{msg}");
        let msg = parse_err("\u{feff}t_in,t_out\r\n\r\n0,0.01\r\n \r\n\r\n0.2,x\r\n");
        assert!(msg.contains("line 6, column t_out"), "{msg}");
        let msg = parse_err("\n\nt_in,t_out\n0,0.01\n0.2,x\n");
        assert!(msg.contains("line 5, column t_out"), "{msg}");
        let msg = parse_err("\n\nt_in,force\n0,0.01\n");
        assert!(msg.contains("line 3 (header)"), "{msg}");
        let msg = parse_err("t_in,t_out,t_in\n0,1,2\n");
        assert!(msg.contains("repeated"), "{msg}");
    }

    #[test]
    fn read_contacts_names_a_missing_file() {
        let path = Path::new("/nonexistent/leidenfrost/contacts.csv");
        let msg = read_contacts(path).unwrap_err().to_string();
        assert!(
            msg.contains("/nonexistent/leidenfrost/contacts.csv"),
            "{msg}"
        );
        let dir = std::env::temp_dir().join(format!("leidenfrost-exp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("contacts.csv");
        std::fs::write(&file, "t_in,t_out\n0,0.01\n0.2,0.1\n").unwrap();
        let msg = read_contacts(&file).unwrap_err().to_string();
        assert!(msg.contains("contacts.csv line 3"), "{msg}");
        std::fs::write(&file, "t_in,t_out\n0,0.01\n0.2,0.21\n").unwrap();
        assert_eq!(read_contacts(&file).unwrap().len(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn results_serialize_to_json() {
        let contacts = ballistic(&[0.5], 5e-3, G);
        let f = flights(&contacts, G);
        let json = serde_json::to_string(&f).unwrap();
        assert!(json.contains("\"height\""), "{json}");
        let curve = RestitutionCurve::from_heights(&[0.05, 0.03, 0.02], 10.0).unwrap();
        let json = serde_json::to_string(&curve).unwrap();
        assert!(json.contains("\"counts\""), "{json}");
    }
}
