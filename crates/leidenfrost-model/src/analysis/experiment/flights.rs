//! Flights between contacts, reconstructed ballistically, and the height trajectory.

use serde::Serialize;

use super::Contact;

/// One flight between two contacts, reconstructed ballistically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Flight {
    /// Index `i` of the contact the flight starts from (0-based); the flight ends at contact
    /// `i + 1`, so its apex height is the paper's `H_{i+1}`.
    pub index: usize,
    /// Take-off time, `t_i^out` [s].
    pub t_start: f64,
    /// Landing time, `t_{i+1}^in` [s].
    pub t_end: f64,
    /// Flight time, `dt = t_{i+1}^in - t_i^out` [s].
    pub duration: f64,
    /// Time of the apex, `tbar = (t_{i+1}^in + t_i^out) / 2` [s].
    pub apex_time: f64,
    /// Apex height of the flight, `H_{i+1} = g dt^2 / 8` [m].
    pub height: f64,
}

/// The flights between consecutive `contacts` under gravity `g` [m/s^2] (one fewer than the
/// contacts; none for fewer than two).
pub fn flights(contacts: &[Contact], g: f64) -> Vec<Flight> {
    contacts
        .windows(2)
        .enumerate()
        .map(|(index, pair)| {
            let (t_start, t_end) = (pair[0].t_out, pair[1].t_in);
            let duration = t_end - t_start;
            Flight {
                index,
                t_start,
                t_end,
                duration,
                apex_time: 0.5 * (t_start + t_end),
                height: g * duration * duration / 8.0,
            }
        })
        .collect()
}

/// The apex heights `H_1, H_2, ...` [m] of the flights between consecutive `contacts`, under
/// gravity `g` [m/s^2]: the sequence of heights [`RestitutionCurve::from_heights`] and
/// [`energy_injection`] take.
pub fn flight_heights(contacts: &[Contact], g: f64) -> Vec<f64> {
    flights(contacts, g).iter().map(|f| f.height).collect()
}

/// The sphere's height `(t [s], y [m])` sampled every `interval` [s] from the first contact's
/// `t_in` to the last contact's `t_out`: `y = H_{i+1} - g (t - tbar)^2 / 2` (Supplementary eq. 2)
/// in flight, under gravity `g` [m/s^2], and `y = 0` in contact.
///
/// Empty if there are no contacts or `interval` is not a positive finite number.
pub fn trajectory(contacts: &[Contact], g: f64, interval: f64) -> Vec<(f64, f64)> {
    let (Some(first), Some(last)) = (contacts.first(), contacts.last()) else {
        return Vec::new();
    };
    if !(interval.is_finite() && interval > 0.0) {
        return Vec::new();
    }
    let (t0, t1) = (first.t_in, last.t_out);
    // A relative tolerance keeps the last sample when the span is a whole number of intervals.
    let n = ((t1 - t0) / interval * (1.0 + 1e-12)).floor() as usize + 1;
    let flights = flights(contacts, g);
    let mut out = Vec::with_capacity(n);
    let mut j = 0; // current contact
    for k in 0..n {
        let t = (t0 + k as f64 * interval).min(t1);
        while j + 1 < contacts.len() && t >= contacts[j + 1].t_in {
            j += 1;
        }
        let y = if t <= contacts[j].t_out {
            0.0
        } else {
            let f = &flights[j];
            let s = t - f.apex_time;
            (f.height - 0.5 * g * s * s).max(0.0)
        };
        out.push((t, y));
    }
    out
}
