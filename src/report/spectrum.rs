//! The one-sided amplitude spectrum of a sampled signal, Hann window, by rustfft.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// The amplitude spectrum of `signal` (sampled every `dt` s) with its mean removed, Hann
/// window: `(frequency in Hz, amplitude in the signal's unit)` from 0 to the Nyquist
/// frequency, scaled so that a sine of amplitude A between bins reads about A (the sum of
/// the window divides, twice for one side). Empty for fewer than 2 samples.
pub fn amplitude_spectrum(signal: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let n = signal.len();
    if n < 2 {
        return Vec::new();
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64).cos())
        .collect();
    let gain: f64 = window.iter().sum();
    let mut buffer: Vec<Complex<f64>> = signal
        .iter()
        .zip(&window)
        .map(|(x, w)| Complex::new((x - mean) * w, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let df = 1.0 / (n as f64 * dt);
    buffer[..=n / 2]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            (k as f64 * df, one_sided * c.norm() / gain)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3 + 2·sin(2π·50 t) + 0.5·sin(2π·120 t) sampled at 10 kHz for 1 s: peaks of 2 at 50 Hz
    /// and 0.5 at 120 Hz, nothing at 0 (the mean is removed) or between.
    #[test]
    fn a_sine_reads_its_frequency_and_amplitude() {
        let dt = 1e-4;
        let tau = 2.0 * std::f64::consts::PI;
        let signal: Vec<f64> = (0..10_000)
            .map(|i| i as f64 * dt)
            .map(|t| 3.0 + 2.0 * (tau * 50.0 * t).sin() + 0.5 * (tau * 120.0 * t).sin())
            .collect();
        let s = amplitude_spectrum(&signal, dt);
        assert_eq!(s.len(), 5001);
        let at = |f: f64| s.iter().find(|(g, _)| (g - f).abs() < 1e-9).unwrap().1;
        assert!((at(50.0) - 2.0).abs() < 0.01, "50 Hz: {}", at(50.0));
        assert!((at(120.0) - 0.5).abs() < 0.01, "120 Hz: {}", at(120.0));
        assert!(at(0.0) < 1e-3, "0 Hz: {}", at(0.0));
        assert!(at(85.0) < 1e-3, "85 Hz: {}", at(85.0));
    }
}
