"""Where a twin's error lives in frequency: the replay's residual split into frequency bands,
and the steer-to-yaw-rate frequency response of the car and of the twin (docs/guide/twin.md,
"Replay").

**Residual by band** (:func:`residual_by_frequency`). The residual e = twin − measured of a
signal on the span's uniform grid (N samples, interval Δt), less its mean (the bias, which
``fit.csv`` gives), is split by its discrete Fourier transform E_k (no window): by Parseval's
theorem the one-sided powers

    p_k = c_k |E_k|² / N²   (c_k = 1 at k = 0 and at the Nyquist bin of an even N, else 2)

sum to the variance (1/N) Σ (e_n − ē)² exactly, and a band's RMS is √(Σ_{f_k in band} p_k),
f_k = k / (N Δt). The bands say what kind of error it is: below 0.3 Hz the quasi-steady
response (the tyres' balance and grip, the steer and sensor offsets), 0.3–2 Hz the transient
one (yaw inertia, the tyres' and the steering's dynamics), 2–5 Hz the fast end of the
handling, above 5 Hz mostly sensor noise and vibration, which no twin reproduces.

**Steer to yaw rate** (:func:`steer_to_yaw_rate`). The H1 estimate of the frequency response
from the steer angle δ to the yaw rate r, H(f) = P_δr(f) / P_δδ(f), with Welch's averaged
(cross) spectra (Hann window, 50 % overlap, segments of 1024 samples or the span's length;
Bendat & Piersol, *Random Data*, 4th ed., §9.2), its gain |H| [(deg/s)/deg] and phase [deg],
and the coherence γ² = |P_δr|² / (P_δδ P_rr), computed once with the measured yaw rate and once
with the twin's, both against the steer the log measured. A twin that responds too slowly at
1–2 Hz shows a lower gain there than the car. The log mixes speeds, and the yaw gain depends
on speed: the estimate is the span's average response, and γ² well below 1 says how much of
r the steer does not explain linearly.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import signal as scipy_signal

#: (label, low [Hz], high [Hz]) of the residual's bands; the last reaches the Nyquist frequency
FREQUENCY_BANDS = (
    ("0-0.3 Hz", 0.0, 0.3),
    ("0.3-2 Hz", 0.3, 2.0),
    ("2-5 Hz", 2.0, 5.0),
    ("above 5 Hz", 5.0, np.inf),
)
#: frequencies [Hz] at which the steer-to-yaw-rate response is reported
RESPONSE_FREQUENCIES = (0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0)
#: Welch segment length [samples] of the response estimate
SEGMENT = 1024


def band_powers(residual: np.ndarray, sample_interval: float) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies f_k [Hz] and one-sided powers p_k [unit²] of ``residual`` less its mean
    (module docstring; Σ p_k is its variance). Non-finite samples must be removed first."""
    e = np.asarray(residual, dtype=float)
    e = e - e.mean()
    n = e.size
    spectrum = np.fft.rfft(e)
    power = np.abs(spectrum) ** 2 / n**2
    power[1 : (n + 1) // 2] *= 2.0  # both sides, except the mean's bin and an even N's Nyquist
    return np.fft.rfftfreq(n, sample_interval), power


def residual_by_frequency(
    signals: dict[str, tuple[np.ndarray, np.ndarray]], sample_interval: float
) -> pd.DataFrame:
    """One row per signal and band (:data:`FREQUENCY_BANDS`): ``signal``, ``band``, ``rmse``
    (the band's RMS of twin − measured, less the mean), ``share`` (its part of the residual's
    variance, 0-1). ``signals``: name → (twin, measured) on a uniform grid of
    ``sample_interval`` [s]; samples where either is not finite are left out."""
    rows = []
    for name, (twin, measured) in signals.items():
        error = np.asarray(twin, dtype=float) - np.asarray(measured, dtype=float)
        error = error[np.isfinite(error)]
        if error.size < 2:
            frequency, power = np.zeros(0), np.zeros(0)
        else:
            frequency, power = band_powers(error, sample_interval)
        total = float(power.sum())
        for label, low, high in FREQUENCY_BANDS:
            band = float(power[(frequency >= low) & (frequency < high)].sum())
            rows.append({"signal": name, "band": label, "rmse": float(np.sqrt(band)),
                         "share": band / total if total > 0.0 else np.nan})  # fmt: skip
    return pd.DataFrame(rows, columns=["signal", "band", "rmse", "share"])


def steer_to_yaw_rate(
    steer_angle: np.ndarray,
    measured_yaw_rate: np.ndarray,
    twin_yaw_rate: np.ndarray,
    sample_interval: float,
) -> pd.DataFrame:
    """The H1 frequency response from the steer [rad] to the measured and to the twin's yaw
    rate [rad/s] at :data:`RESPONSE_FREQUENCIES` (module docstring): ``frequency_hz``,
    ``gain_measured``, ``gain_twin`` [(deg/s)/deg = 1/s], ``phase_measured_deg``,
    ``phase_twin_deg``, ``coherence_measured``, ``coherence_twin``. Frequencies below the
    resolution 1 / (segment Δt) or above the Nyquist frequency are left out; empty for a span
    of fewer than 16 samples."""
    fs = 1.0 / sample_interval
    delta = np.asarray(steer_angle, dtype=float)
    segment = min(SEGMENT, delta.size)
    columns = ["frequency_hz", "gain_measured", "gain_twin", "phase_measured_deg",
               "phase_twin_deg", "coherence_measured", "coherence_twin"]  # fmt: skip
    if segment < 16:
        return pd.DataFrame(columns=columns)
    frequency, p_dd = scipy_signal.welch(delta, fs, nperseg=segment)
    response = {}
    for side, yaw_rate in (("measured", measured_yaw_rate), ("twin", twin_yaw_rate)):
        r = np.asarray(yaw_rate, dtype=float)
        _, p_dr = scipy_signal.csd(delta, r, fs, nperseg=segment)
        _, p_rr = scipy_signal.welch(r, fs, nperseg=segment)
        with np.errstate(invalid="ignore", divide="ignore"):
            response[side] = (p_dr / p_dd, np.abs(p_dr) ** 2 / (p_dd * p_rr))
    rows = []
    resolution = fs / segment
    for f in RESPONSE_FREQUENCIES:
        if f < resolution or f > fs / 2.0:
            continue
        k = int(np.argmin(np.abs(frequency - f)))
        row = {"frequency_hz": f}
        for side, (h, coherence) in response.items():
            row[f"gain_{side}"] = float(np.abs(h[k]))
            row[f"phase_{side}_deg"] = float(np.degrees(np.angle(h[k])))
            row[f"coherence_{side}"] = float(coherence[k])
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)


def frequency_markdown(bands: pd.DataFrame, response: pd.DataFrame) -> str:
    """The two tables as Markdown, for ``fit.md``."""
    out = ["", "## Where the error lives, by frequency", "",
           "RMS of twin − measured (less its mean, the bias above) per frequency band; the "
           "squares of a signal's rows add up to its residual's variance "
           "(truthsim/twin/frequency_fit.py).", "",
           "| signal | band | RMS | share of the variance |", "|---|---|---:|---:|"]  # fmt: skip
    for row in bands.itertuples():
        out.append(f"| {row.signal} | {row.band} | {row.rmse:.3f} | {row.share:.2f} |")
    if len(response):
        out += ["", "## Steer to yaw rate: the car's response and the twin's", "",
                "H1 estimate P_δr / P_δδ against the measured steer, averaged over the span's "
                "speeds; gain in (deg/s)/deg, phase in deg, γ² the coherence.", "",
                "| f [Hz] | gain, car | gain, twin | phase, car | phase, twin | γ², car | "
                "γ², twin |", "|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
        for row in response.itertuples():
            out.append(
                f"| {row.frequency_hz:g} | {row.gain_measured:.2f} | {row.gain_twin:.2f} | "
                f"{row.phase_measured_deg:.0f} | {row.phase_twin_deg:.0f} | "
                f"{row.coherence_measured:.2f} | {row.coherence_twin:.2f} |"
            )
    return "\n".join(out) + "\n"
