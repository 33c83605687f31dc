"""truthsim.output.figures: which files are drawn, that they are PNGs, and that the plotted data are
the quantities they claim to be (cut-off lines, ±3σ bands, a_y = u (β̇ + r), cones, tyre
curves, the suite-level sweep and error bars)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from truthsim.core import signal_names
from truthsim.output import case_figures, figure_helpers, figures, plotting, suite_figures
from truthsim.pipeline import runner as bench
from truthsim.pipeline.metrics import mahalanobis_cutoff
from truthsim.pipeline.runner import BenchResult, CaseRun
from truthsim.pipeline.suite import Case, ObserverEntry, Suite
from truthsim.vehicle import load_vehicle

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TEST_DPI = 50  # small files, fast; the drawing code is the same at any resolution

OBSERVERS = (
    ObserverEntry("adaptive-ekf", "adaptive-ekf", {"initial_stiffness_fraction": 0.7}),
    ObserverEntry("fixed-ekf", "fixed-ekf", {"stiffness_fraction": 0.8}),
)
SINE = Case(
    "sine-80kph",
    "linear-single-track",
    {"type": "sine-passing", "speed_kph": 80, "duration_s": 2.0},
    {"adaptive-ekf": {"beta_rmse_deg": 0.02}, "fixed-ekf": {"beta_rmse_deg": 0.9}},
)
STEP_50 = Case(
    "step-50kph",
    "linear-single-track",
    {"type": "step-steer", "speed_kph": 50, "steering_wheel_angle_deg": 30, "duration_s": 2.0},
    {"adaptive-ekf": {"cf_mean_rel_error_pct": 10.41, "beta_mean_rel_error_pct": 18.41}},
)
LANE_CHANGE = Case(
    "lane-change",
    "linear-single-track",
    {
        "type": "double-lane-change",
        "standard": "iso3888-2",
        "speed_kph": 60,
        "approach_length_m": 5,
        "run_out_length_m": 5,
    },
)
STEP_7DOF = Case(
    "step-7dof",
    "two-track-7dof",
    {
        "type": "step-steer",
        "speed_kph": 60,
        "steering_wheel_angle_deg": 40,
        "start_time_s": 0.2,
        "duration_s": 1.5,
    },
)
CASES = (SINE, STEP_50, LANE_CHANGE, STEP_7DOF)
SEEDS = (1, 2)
#: the step-steer cases, as the sweep labels them (their truths differ)
STEP_LABELS = ("step-50kph [linear-single-track]", "step-7dof [two-track-7dof]")


def _suite(cases, seeds=SEEDS) -> Suite:
    return Suite(
        name="figures-test",
        description="tiny suite for the figure tests",
        vehicle="paper-sedan",
        seeds=tuple(seeds),
        observers=OBSERVERS,
        cases=tuple(cases),
        adaptation_window=1.0,
        base_dir=Path("."),
    )


@pytest.fixture(scope="module")
def result() -> BenchResult:
    """The tiny suite through the real runner, case by case (one seed on the 7-DOF truth)."""
    suite = _suite(CASES)
    case_runs = []
    for case in CASES:
        seeds = SEEDS if case.truth != "two-track-7dof" else SEEDS[:1]
        case_runs += bench.run_suite(replace(suite, cases=(case,)), seeds=seeds).case_runs
    return BenchResult(suite, load_vehicle("paper-sedan"), case_runs)


@pytest.fixture(scope="module")
def written(result, tmp_path_factory) -> tuple[Path, list[Path]]:
    folder = tmp_path_factory.mktemp("figures")
    return folder, figures.write_figures(result, folder, dpi=TEST_DPI)


def _case_run(result: BenchResult, name: str) -> CaseRun:
    return next(c for c in figure_helpers.first_seed_runs(result) if c.case.name == name)


def _lines(ax, label_part: str):
    return [line for line in ax.get_lines() if label_part in str(line.get_label())]


def test_write_figures_writes_the_expected_files(written):
    folder, paths = written
    common = ("sideslip", "mahalanobis", "stiffness", "measurements")
    expected = {f"{case}__{figure}.png" for case in (c.name for c in CASES) for figure in common}
    expected |= {"lane-change__path.png", "step-7dof__tyre_curves.png"}
    expected |= {
        "figures-test__stiffness_sweep.png",
        "figures-test__mean_errors.png",
        "figures-test__regime.png",
    }
    assert {p.name for p in paths} == expected
    assert len(paths) == len(expected)  # one per case, not one per seed
    assert sorted(p.name for p in folder.iterdir()) == sorted(expected)  # no temporary left
    for path in paths:
        assert path.parent == folder
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC, path.name
        assert len(data) > 8_000, path.name


def test_no_figure_is_left_open(written):
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []


def test_first_seed_only(result):
    firsts = figure_helpers.first_seed_runs(result)
    assert [c.case.name for c in firsts] == [c.name for c in CASES]
    assert all(c.seed == 1 for c in firsts)
    figure = case_figures.sideslip_figure(result, _case_run(result, "sine-80kph"))
    title = figure.get_suptitle()
    assert "sine-80kph" in title and "linear-single-track" in title and "seed 1" in title


def test_mahalanobis_cutoff_lines(result):
    case_run = _case_run(result, "sine-80kph")
    figure = case_figures.mahalanobis_figure(result, case_run)
    (ax,) = figure.axes
    assert ax.get_yscale() == "log"
    cutoffs = {line.get_gid(): line for line in ax.get_lines() if line.get_gid()}
    assert set(cutoffs) == {"cutoff:adaptive-ekf", "cutoff:fixed-ekf"}
    # the adaptive EKF's six states all have a truth; the fixed one has four
    np.testing.assert_allclose(cutoffs["cutoff:adaptive-ekf"].get_ydata(), mahalanobis_cutoff(6))
    np.testing.assert_allclose(cutoffs["cutoff:fixed-ekf"].get_ydata(), mahalanobis_cutoff(4))
    assert mahalanobis_cutoff(6) == pytest.approx(math.sqrt(16.811894), rel=1e-6)

    # the plotted distances give the outlier share the metrics report
    data = case_figures.mahalanobis_data(case_run)
    floor = 1e-3 * min(cutoff for *_, cutoff in data.values())
    for label, (time, distance, dimension, cutoff) in data.items():
        run = case_run.runs[label]
        scored = (time >= time[0] + 1.0) & run.updated
        share = float(np.mean(distance[scored] > cutoff))
        assert share == pytest.approx(case_run.metrics[label]["mahalanobis_outlier_share"])
        (line,) = [ln for ln in _lines(ax, f"{label} (m = {dimension}") if not ln.get_gid()]
        np.testing.assert_allclose(line.get_ydata(), np.maximum(distance, floor), rtol=0)
    figure.clear()


def test_sideslip_figure_plots_degrees_and_errors(result):
    case_run = _case_run(result, "sine-80kph")
    figure = case_figures.sideslip_figure(result, case_run)
    beta_ax, error_ax = figure.axes
    truth = np.degrees(case_run.truth[signal_names.SIDESLIP].to_numpy())
    np.testing.assert_allclose(_lines(beta_ax, "truth")[0].get_ydata(), truth)
    for label, run in case_run.runs.items():
        estimate = np.degrees(run.states[:, run.state_names.index(signal_names.SIDESLIP)])
        np.testing.assert_allclose(_lines(beta_ax, label)[0].get_ydata(), estimate)
        np.testing.assert_allclose(_lines(error_ax, label)[0].get_ydata(), estimate - truth)
    assert "[deg]" in beta_ax.get_ylabel() and "[deg]" in error_ax.get_ylabel()
    # the 7-DOF truth adds the yaw-rate panel (the paper's Fig. 11)
    seven = case_figures.sideslip_figure(result, _case_run(result, "step-7dof"))
    assert len(seven.axes) == 3 and "[deg/s]" in seven.axes[2].get_ylabel()


def test_stiffness_figure_bands_and_truth(result):
    case_run = _case_run(result, "step-50kph")
    figure = case_figures.stiffness_figure(result, case_run)
    front_ax, rear_ax = figure.axes
    run = case_run.runs["adaptive-ekf"]
    i = run.state_names.index(signal_names.CORNERING_STIFFNESS_FRONT)
    estimate = run.states[:, i] / 1e3
    np.testing.assert_allclose(_lines(front_ax, "adaptive-ekf")[0].get_ydata(), estimate)
    band = front_ax.collections[0].get_paths()[0].vertices[:, 1]
    three_sigma = 3.0 * np.sqrt(run.covariances[:, i, i]) / 1e3
    assert band.max() == pytest.approx(np.max(estimate + three_sigma))
    assert band.min() == pytest.approx(np.min(estimate - three_sigma))
    truth = case_run.truth[signal_names.CORNERING_STIFFNESS_FRONT].to_numpy() / 1e3
    np.testing.assert_allclose(_lines(front_ax, "truth (reference)")[0].get_ydata(), truth)
    assert "kN/rad" in front_ax.get_ylabel() and "kN/rad" in rear_ax.get_ylabel()
    assert not _lines(front_ax, "instantaneous")  # the linear truth has no secant / tangent
    assert not _lines(front_ax, "fixed-ekf")  # no stiffness state

    seven = _case_run(result, "step-7dof")
    if "cornering_stiffness_front_secant [N/rad]" in seven.truth.columns:
        front = case_figures.stiffness_figure(result, seven).axes[0]
        assert len(_lines(front, "instantaneous")) == 2


def test_measurements_figure_filtered_lateral_acceleration(result):
    case_run = _case_run(result, "step-50kph")
    figure = case_figures.measurements_figure(result, case_run)
    r_ax, ay_ax = figure.axes
    np.testing.assert_allclose(
        _lines(ay_ax, "measured")[0].get_ydata(), case_run.log[signal_names.LATERAL_ACCELERATION]
    )
    np.testing.assert_allclose(
        _lines(r_ax, "measured")[0].get_ydata(), np.degrees(case_run.log[signal_names.YAW_RATE])
    )
    run = case_run.runs["adaptive-ekf"]
    beta_rate = run.states[:, run.state_names.index(signal_names.SIDESLIP_RATE)]
    r = run.states[:, run.state_names.index(signal_names.YAW_RATE)]
    expected = case_run.log[signal_names.SPEED].to_numpy() * (beta_rate + r)
    filtered = _lines(ay_ax, "adaptive-ekf")[0].get_ydata()
    np.testing.assert_allclose(filtered, expected)
    # and it is a filtered signal: closer to the truth than the accelerometer (σ 0.5 m/s²)
    after = run.time >= 1.0
    truth = case_run.truth[signal_names.LATERAL_ACCELERATION].to_numpy()
    assert np.sqrt(np.mean((filtered - truth)[after] ** 2)) < 0.25


def test_path_figure_only_for_closed_loop(result):
    assert case_figures.path_figure(result, _case_run(result, "step-50kph")) is None
    case_run = _case_run(result, "lane-change")
    figure = case_figures.path_figure(result, case_run)
    true_ax, stretched_ax = figure.axes
    assert true_ax.get_aspect() == 1.0
    cones = case_run.maneuver.cones
    (cone_line,) = _lines(stretched_ax, "cones")
    np.testing.assert_allclose(cone_line.get_xdata(), cones.cone_x)
    np.testing.assert_allclose(cone_line.get_ydata(), cones.cone_y)
    driven = _lines(true_ax, "driven")[0]
    np.testing.assert_allclose(driven.get_ydata(), case_run.truth["position_y [m]"])


def test_tyre_curves_only_on_the_seven_dof_truth(result):
    assert case_figures.tyre_curves_figure(result, _case_run(result, "step-50kph")) is None
    case_run = _case_run(result, "step-7dof")
    figure = case_figures.tyre_curves_figure(result, case_run)
    assert figure is not None
    front_ax = figure.axes[0]
    truth = case_run.truth
    force = (truth["lateral_force_fl [N]"] + truth["lateral_force_fr [N]"]).to_numpy() / 1e3
    np.testing.assert_allclose(_lines(front_ax, "Magic Formula")[0].get_ydata(), force)
    linear = _lines(front_ax, "linear")[0]
    slope = np.polyfit(np.radians(linear.get_xdata()), linear.get_ydata() * 1e3, 1)[0]
    assert slope == pytest.approx(-truth[signal_names.CORNERING_STIFFNESS_FRONT].iloc[0])
    # the force opposes the slip angle (ISO sign convention) where the tyre is loaded
    slip = truth["slip_angle_front [rad]"].to_numpy()
    loaded = np.abs(slip) > 0.2 * np.max(np.abs(slip))
    assert np.all(np.sign(force[loaded]) == -np.sign(slip[loaded]))


def test_stiffness_sweep_one_line_per_step_case(result):
    figure = suite_figures.stiffness_sweep_figure(result)
    for ax, name in zip(figure.axes, ("front", "rear"), strict=True):
        plotted = [line.get_label() for line in ax.get_lines() if line.get_label() in STEP_LABELS]
        assert sorted(plotted) == sorted(STEP_LABELS), name
    case_run = _case_run(result, "step-50kph")
    run = case_run.runs["adaptive-ekf"]
    estimate = run.states[:, run.state_names.index(signal_names.CORNERING_STIFFNESS_FRONT)]
    truth = case_run.truth[signal_names.CORNERING_STIFFNESS_FRONT].to_numpy()
    line = _lines(figure.axes[0], "step-50kph")[0]
    np.testing.assert_allclose(line.get_ydata(), 100.0 * (estimate - truth) / truth)
    assert line.get_ydata()[0] == pytest.approx(-30.0, abs=1e-6)  # started 30 % low


def test_mean_error_table_has_ours_and_the_papers(result):
    table = suite_figures.mean_error_table(result)
    frame = result.results_frame()
    means = frame.groupby(["case", "observer"])["cf_mean_rel_error_pct"].mean()
    rows = {(c, o, s): v for c, o, s, v in table["cf_mean_rel_error_pct"]}
    assert rows[("step-50kph", "adaptive-ekf", "paper")] == 10.41
    assert rows[("step-50kph", "adaptive-ekf", "ours")] == pytest.approx(
        means[("step-50kph", "adaptive-ekf")]
    )
    assert ("step-50kph", "fixed-ekf", "ours") not in rows  # NaN: no stiffness state
    assert table["beta_rmse_deg"].count(("sine-80kph", "fixed-ekf", "paper", 0.9)) == 1
    figure = suite_figures.mean_errors_figure(result)
    cf_ax = figure.axes[3]
    heights = sorted(p.get_height() for c in cf_ax.containers for p in c.patches)
    assert heights == pytest.approx(sorted(rows.values()))


def test_missing_data_means_no_figure(result, tmp_path):
    """A case without stiffness states, cones or tyre data just gets fewer figures; a suite
    without step steers gets no sweep; unsafe characters in a case name are replaced."""
    seven = _case_run(result, "step-7dof")
    keep = [c for c in seven.truth.columns if not c.startswith(("lateral_force", "slip_angle"))]
    stripped = replace(
        seven,
        case=replace(seven.case, name="no tyres/odd name"),
        truth=seven.truth[keep],
        runs={"fixed-ekf": seven.runs["fixed-ekf"]},
        metrics={"fixed-ekf": seven.metrics["fixed-ekf"]},
    )
    small = BenchResult(_suite([stripped.case], seeds=(1,)), result.vehicle, [stripped])
    paths = figures.write_figures(small, tmp_path, dpi=TEST_DPI)
    assert sorted(p.name for p in paths) == [
        "figures-test__mean_errors.png",
        "no_tyres_odd_name__mahalanobis.png",
        "no_tyres_odd_name__measurements.png",
        "no_tyres_odd_name__sideslip.png",
    ]
    nothing = replace(stripped, runs={}, metrics={})
    empty = BenchResult(small.suite, result.vehicle, [nothing])
    assert figures.write_figures(empty, tmp_path / "empty", dpi=TEST_DPI) == [
        tmp_path / "empty" / "no_tyres_odd_name__measurements.png"
    ]


def test_same_result_same_bytes(result, tmp_path):
    case_run = _case_run(result, "sine-80kph")
    first = plotting.save_figure(
        case_figures.stiffness_figure(result, case_run), tmp_path / "a.png", TEST_DPI
    )
    second = plotting.save_figure(
        case_figures.stiffness_figure(result, case_run), tmp_path / "b.png", TEST_DPI
    )
    assert first.read_bytes() == second.read_bytes()


def test_regime_figure_plots_errors_against_peak_lateral_acceleration(tmp_path):
    """The linear-vs-nonlinear study: one point per case at its peak a_y, sorted."""
    from truthsim.output.suite_figures import regime_data, regime_figure
    from truthsim.pipeline.runner import run_suite
    from truthsim.pipeline.suite import load_suite

    cases = "".join(
        f"  - name: step-{angle}\n"
        f"    maneuver: {{type: step-steer, speed_kph: 80, steering_wheel_angle_deg: {angle},"
        " duration_s: 2}\n"
        for angle in (40, 10, 20)
    )
    path = tmp_path / "regimes.yaml"
    path.write_text(
        "truth: linear-single-track\nvehicle: paper-sedan\nseeds: [1]\n"
        "observers: [adaptive-ekf]\ncases:\n" + cases
    )
    result = run_suite(load_suite(path))
    peak, metrics = regime_data(result)["adaptive-ekf"]
    expected = result.results_frame().set_index("case")["peak_lateral_acceleration_g"]
    np.testing.assert_allclose(peak, expected[["step-10", "step-20", "step-40"]].to_numpy())
    # linear truth: peak a_y grows with the steer (x4 from 10 to 40 deg, less the noise's share)
    assert np.all(np.diff(peak) > 0) and 3.6 < peak[-1] / peak[0] < 4.0
    figure = regime_figure(result)
    assert figure is not None
    lines = figure.axes[0].get_lines()
    np.testing.assert_allclose(lines[0].get_xdata(), peak)
    np.testing.assert_allclose(lines[0].get_ydata(), metrics["beta_rmse_deg"])
