//! The screech: the sound of the gap's oscillation during contact (Fig. 3c).

use leidenfrost_model::analysis::spectrum;
use leidenfrost_model::bounce::{BounceConfig, Stop, run_sequence};
use leidenfrost_output::audio::{SAMPLE_RATE, screech_track};

#[test]
fn screech_spectrum_peaks_where_the_gap_does() {
    let mut cfg = BounceConfig::new(0.035, true);
    cfg.stop = Stop::Bounces(4);
    cfg.gap_interval = Some(1.0 / SAMPLE_RATE as f64);
    let seq = run_sequence(&cfg).unwrap();
    let total = seq.bounces.last().unwrap().t_out;
    let track = screech_track(&seq.gaps, total);
    assert!(track.iter().all(|s| s.abs() <= 0.8 + 1e-12));
    // Silence in flight: nothing between the first contact's end and the second's start.
    let (b0, b1) = (&seq.bounces[0], &seq.bounces[1]);
    let rate = SAMPLE_RATE as f64;
    let flight = &track[(b0.t_out * rate) as usize + 2..(b1.t_in * rate) as usize - 2];
    assert!(flight.iter().all(|s| *s == 0.0));
    let sound = &track[(b1.t_in * rate) as usize..(b1.t_out * rate) as usize];
    let f = spectrum::dominant_frequency(sound, 1.0 / rate, 500.0).unwrap();
    assert!((2000.0..=3000.0).contains(&f), "screech peak {f} Hz");
    let gap_f = b1.gap_frequency.unwrap();
    assert!(
        (f / gap_f - 1.0).abs() < 0.1,
        "sound {f} Hz vs gap {gap_f} Hz"
    );
}
