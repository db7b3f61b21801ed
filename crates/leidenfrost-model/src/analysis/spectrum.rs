//! Power spectra of uniformly sampled signals (rustfft).

use rustfft::{FftPlanner, num_complex::Complex};

/// One-sided power spectrum of `signal` sampled every `interval` [s], after removing its mean
/// and applying a Hann window, zero-padded to at least 8x its length (a power of two) for a
/// finely interpolated peak. Returns (frequencies [Hz], power [signal^2 s]).
pub fn power_spectrum(signal: &[f64], interval: f64) -> (Vec<f64>, Vec<f64>) {
    let n = signal.len();
    if n < 4 {
        return (Vec::new(), Vec::new());
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let len = (8 * n).next_power_of_two();
    let mut buf: Vec<Complex<f64>> = signal
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64).cos();
            Complex::new((x - mean) * w, 0.0)
        })
        .collect();
    buf.resize(len, Complex::new(0.0, 0.0));
    // One planner per thread: it keeps the plans (and their twiddle factors) of the lengths
    // it has made, which an impact's spectrum would otherwise recompute every time.
    thread_local! {
        static PLANNER: std::cell::RefCell<FftPlanner<f64>> =
            std::cell::RefCell::new(FftPlanner::new());
    }
    PLANNER
        .with(|p| p.borrow_mut().plan_fft_forward(len))
        .process(&mut buf);
    let df = 1.0 / (len as f64 * interval);
    let half = len / 2;
    let freqs = (0..=half).map(|k| k as f64 * df).collect();
    let power = buf[..=half]
        .iter()
        .map(|c| c.norm_sqr() * interval / n as f64)
        .collect();
    (freqs, power)
}

/// Frequency [Hz] of the highest peak of the power spectrum above `min_frequency` [Hz];
/// `None` if the signal is too short or flat.
pub fn dominant_frequency(signal: &[f64], interval: f64, min_frequency: f64) -> Option<f64> {
    let (f, p) = power_spectrum(signal, interval);
    let (k, pk) = f
        .iter()
        .zip(&p)
        .enumerate()
        .filter(|(_, (fk, _))| **fk >= min_frequency)
        .map(|(k, (_, pk))| (k, *pk))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    (pk > 0.0).then(|| f[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_peak_is_found_within_resolution() {
        let dt = 5e-6;
        let f0 = 2437.0;
        let s: Vec<f64> = (0..1400)
            .map(|i| 1e-4 * (2.0 * std::f64::consts::PI * f0 * i as f64 * dt).sin())
            .collect();
        let f = dominant_frequency(&s, dt, 100.0).unwrap();
        assert!((f - f0).abs() < 20.0, "found {f} Hz");
    }

    #[test]
    fn flat_signal_has_no_peak() {
        assert_eq!(dominant_frequency(&[1.0; 100], 1e-3, 1.0), None);
    }
}
