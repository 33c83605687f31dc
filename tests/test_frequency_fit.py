"""The replay's residual by frequency band and the steer-to-yaw-rate response
(truthsim/twin/frequency_fit.py): Parseval's theorem, known sines, a known first-order
response, and the files a replay writes."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import signal as scipy_signal

from truthsim.cli import main
from truthsim.twin.frequency_fit import (
    FREQUENCY_BANDS,
    band_powers,
    residual_by_frequency,
    steer_to_yaw_rate,
)

DT = 0.01


@pytest.mark.parametrize("n", [1000, 1001])
def test_band_powers_sum_to_the_variance(n):
    """Parseval: the one-sided powers of the demeaned residual add up to its variance, for an
    even and an odd number of samples (the Nyquist bin counted once)."""
    e = np.random.default_rng(3).normal(0.4, 1.3, n)
    _, power = band_powers(e, DT)
    assert power.sum() == pytest.approx(np.var(e), rel=1e-12)


def test_sines_land_in_their_bands():
    """Sines of amplitude 2 at 0.1 Hz and 1 Hz on 100 s: RMS √2 each, in the 0-0.3 Hz and the
    0.3-2 Hz band, the other bands empty to round-off; the bias is left out."""
    t = np.arange(10000) * DT
    twin = 2.0 * np.sin(2 * math.pi * 0.1 * t) + 2.0 * np.sin(2 * math.pi * 1.0 * t) + 0.7
    table = residual_by_frequency({"r": (twin, np.zeros_like(t))}, DT)
    assert list(table.band) == [label for label, _, _ in FREQUENCY_BANDS]
    rmse = dict(zip(table.band, table.rmse, strict=True))
    assert rmse["0-0.3 Hz"] == pytest.approx(math.sqrt(2.0), rel=1e-9)
    assert rmse["0.3-2 Hz"] == pytest.approx(math.sqrt(2.0), rel=1e-9)
    assert rmse["2-5 Hz"] < 1e-9 and rmse["above 5 Hz"] < 1e-9
    assert table.share.sum() == pytest.approx(1.0)


def test_non_finite_samples_are_left_out():
    table = residual_by_frequency({"r": (np.array([1.0, np.nan, 3.0, 1.0, 3.0]),
                                         np.zeros(5))}, DT)  # fmt: skip
    assert (table.rmse**2).sum() == pytest.approx(1.0)  # variance of 1, 3, 1, 3


def test_first_order_response_is_recovered():
    """r = K δ / (1 + τ s) (K = 5 1/s, τ = 0.1 s, discretised by the bilinear transform) driven
    by white steer over 300 s: the gain at 0.5-2 Hz within 3 % of K / √(1 + (2π f τ)²), the
    phase within 3 deg of −atan(2π f τ), coherence above 0.99; a twin of half the gain shows
    half the gain."""
    gain, tau = 5.0, 0.1
    b, a = scipy_signal.bilinear([gain], [tau, 1.0], fs=1.0 / DT)
    steer = np.random.default_rng(5).normal(0.0, 0.01, 30000)
    car = scipy_signal.lfilter(b, a, steer)
    table = steer_to_yaw_rate(steer, car, 0.5 * car, DT)
    assert list(table.frequency_hz) == [0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0]
    for row in table[(table.frequency_hz >= 0.5) & (table.frequency_hz <= 2.0)].itertuples():
        w = 2 * math.pi * row.frequency_hz * tau
        assert row.gain_measured == pytest.approx(gain / math.sqrt(1 + w**2), rel=0.03)
        assert row.phase_measured_deg == pytest.approx(-math.degrees(math.atan(w)), abs=3.0)
        assert row.coherence_measured > 0.99
        assert row.gain_twin == pytest.approx(0.5 * row.gain_measured, rel=1e-9)


def test_replay_writes_the_frequency_tables(tmp_path):
    """A replay of a simulated log with the sensors' noise: the squares of fit_by_frequency.csv's
    rows of a signal add up to RMSE² − bias² of its `all` row in fit.csv; fit.md has both
    tables."""
    log = tmp_path / "sine.csv"
    assert main(["simulate", "--vehicle", "paper-sedan", "--truth", "two-track-7dof",
                 "--maneuver", "sine-passing", "--seed", "2", "--out", str(log),
                 "--quiet"]) == 0  # fmt: skip
    replay = tmp_path / "replay"
    assert main(["replay", "--log", str(log), "--vehicle", "paper-sedan",
                 "--out", str(replay), "--no-figures"]) == 0  # fmt: skip
    fit = pd.read_csv(replay / "fit.csv")
    bands = pd.read_csv(replay / "fit_by_frequency.csv")
    assert list(bands.columns) == ["signal", "band", "rmse", "share"]
    for name, rows in bands.groupby("signal"):
        whole = fit[(fit.signal == name) & (fit.band == "all")].iloc[0]
        assert (rows.rmse**2).sum() == pytest.approx(whole.rmse**2 - whole.bias**2, rel=1e-6)
    response = pd.read_csv(replay / "steer_to_yaw_rate.csv")
    assert response.columns[0] == "frequency_hz" and len(response) > 0
    text = (replay / "fit.md").read_text()
    assert "## Where the error lives, by frequency" in text
    assert "## Steer to yaw rate" in text
