"""The per-case figures of a benchmark run (:mod:`truthsim.output.figures` lists them):
sideslip, Mahalanobis distance, cornering stiffness, measurements, path, tyre curves, each a
builder (result, case_run) -> :class:`~matplotlib.figure.Figure` or None (the data it needs
are missing)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from truthsim.core import signal_names
from truthsim.models.base import POSITION_X, POSITION_Y
from truthsim.output.figure_helpers import (
    AXLES,
    CONFIDENCE,
    _aligned_runs,
    _axle_signals,
    _column,
    _diverged,
    _format,
    _has_tyre_signals,
    _limits,
    _metric,
    _settings_text,
    _shade_adaptation_window,
    _sigma,
    _state,
    _title,
    observer_colours,
    observer_linestyles,
)
from truthsim.output.plotting import MEASURED_STYLE, TRUTH_STYLE, new_axes, new_figure
from truthsim.pipeline.metrics import mahalanobis_cutoff, mahalanobis_distance

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from truthsim.pipeline.runner import BenchResult, CaseRun


def sideslip_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """β of the truth and the observers, β error; plus r on the 7-DOF truth (Figs. 3, 7, 11)."""
    truth_beta = _column(case_run.truth, signal_names.SIDESLIP)
    runs = {
        k: r for k, r in _aligned_runs(case_run).items() if signal_names.SIDESLIP in r.state_names
    }
    if truth_beta is None or not runs:
        return None
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    truth_r = _column(case_run.truth, signal_names.YAW_RATE)
    with_r = _has_tyre_signals(case_run) and truth_r is not None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, axes = new_axes(3 if with_r else 2)
    beta_ax, error_ax = axes[0], axes[1]

    beta_ax.plot(time, np.degrees(truth_beta), **TRUTH_STYLE)
    _shade_adaptation_window(error_ax, result, time[0])
    error_ax.axhline(0.0, color="black", linewidth=0.8)
    for label, run in runs.items():
        estimate = _state(run, signal_names.SIDESLIP)
        settings = _settings_text(result, label)
        beta_ax.plot(
            run.time,
            np.degrees(estimate),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.2,
            label=f"{label} ({settings})" if settings else label,
        )
        rmse = _format(_metric(case_run, label, "beta_rmse_deg"))
        error_ax.plot(
            run.time,
            np.degrees(estimate - truth_beta),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.0,
            label=f"{label}: RMSE {rmse} deg",
        )
    beta_ax.set_ylabel("sideslip β [deg]")
    error_ax.set_ylabel("β error (estimate − truth) [deg]")
    beta_ax.legend(loc="best", fontsize=8)
    error_ax.legend(
        loc="best", fontsize=8, title="RMSE after the adaptation window", title_fontsize=8
    )
    if with_r:
        r_ax = axes[2]
        r_ax.plot(time, np.degrees(truth_r), **TRUTH_STYLE)
        for label, run in runs.items():
            estimate = _state(run, signal_names.YAW_RATE)
            if estimate is None:
                continue
            rmse = _format(_metric(case_run, label, "yaw_rate_rmse_deg_s"))
            r_ax.plot(
                run.time,
                np.degrees(estimate),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.0,
                label=f"{label}: RMSE {rmse} deg/s",
            )
        r_ax.set_ylabel("yaw rate r [deg/s]")
        r_ax.legend(loc="best", fontsize=8)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    _title(
        figure,
        ("Sideslip angle and yaw rate" if with_r else "Sideslip angle") + ": observers and truth",
        case_run,
        "Figs. 3, 7, 11" if with_r else "Figs. 3, 7",
    )
    return figure


def mahalanobis_data(case_run: CaseRun) -> dict[str, tuple[np.ndarray, np.ndarray, int, float]]:
    """Per observer: (time [s], M_k, m states used, cut-off sqrt(χ²_{m,0.99})).

    M_k over the observer's states that the truth carries (:func:`mahalanobis_distance`);
    observers without any such state are left out.
    """
    truth = {c: case_run.truth[c].to_numpy(dtype=float) for c in case_run.truth.columns}
    data = {}
    for label, run in _aligned_runs(case_run).items():
        distance, dimension = mahalanobis_distance(run, truth)
        if dimension:
            data[label] = (run.time, distance, dimension, mahalanobis_cutoff(dimension, CONFIDENCE))
    return data


def mahalanobis_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """M_k of every observer and its cut-off, log y-scale (Fig. 4).

    Each cut-off line carries ``gid = "cutoff:<label>"``.
    """
    data = mahalanobis_data(case_run)
    if not data:
        return None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, (ax,) = new_axes(1, row_height=4.0)
    start = min(float(time[0]) for time, *_ in data.values())
    _shade_adaptation_window(ax, result, start)
    floor = 1e-3 * min(cutoff for *_, cutoff in data.values())
    for label, (time, distance, dimension, cutoff) in data.items():
        share = _metric(case_run, label, "mahalanobis_outlier_share")
        share_text = f", {100 * share:.1f} % of steps above" if math.isfinite(share) else ""
        ax.plot(
            time,
            np.maximum(distance, floor),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.0,
            label=f"{label} (m = {dimension}{share_text})",
        )
        ax.axhline(
            cutoff,
            color=colours[label],
            linestyle="--",
            linewidth=1.2,
            gid=f"cutoff:{label}",
            label=rf"{label} cut-off $\sqrt{{\chi^2_{{{dimension},\,{CONFIDENCE:g}}}}}$"
            f" = {cutoff:.2f}",
        )
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("Mahalanobis distance M [-]")
    ax.grid(True, which="major", alpha=0.3)
    figure.legend(loc="outside lower center", ncols=2, fontsize=8)
    _title(figure, "Mahalanobis distance of the estimate from the truth", case_run, "Fig. 4")
    return figure


def stiffness_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """CF, CR estimates with ±3σ bands and the truth (Figs. 5, 10), [kN/rad]."""
    runs = {
        label: run
        for label, run in _aligned_runs(case_run).items()
        if signal_names.CORNERING_STIFFNESS_FRONT in run.state_names
        or signal_names.CORNERING_STIFFNESS_REAR in run.state_names
    }
    if not runs:
        return None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    figure, axes = new_axes(2)
    for ax, (axle, (name, text)) in zip(axes, AXLES.items(), strict=True):
        symbol = "$C_F$" if axle == "front" else "$C_R$"
        shown = []
        truth = _column(case_run.truth, name)
        if truth is not None:
            ax.plot(
                time,
                truth / 1e3,
                color="black",
                linewidth=1.8,
                linestyle="--",
                label="truth (reference)",
            )
            shown.append(truth / 1e3)
        signals = _axle_signals(case_run, axle)
        instantaneous = (
            ()
            if signals is None
            else zip(
                (signals.secant_stiffness, signals.tangent_stiffness),
                (":", "-"),
                ("secant", "tangent"),
                strict=True,
            )
        )
        for column, style, kind in instantaneous:
            values = _column(case_run.truth, column)
            if values is not None:
                ax.plot(
                    time,
                    values / 1e3,
                    color="0.45",
                    linewidth=0.7,
                    linestyle=style,
                    label=f"truth, instantaneous {kind}",
                )
                shown.append(values / 1e3)
        for label, run in runs.items():
            estimate = _state(run, name)
            if estimate is None:
                continue
            band = 3.0 * _sigma(run, name)
            colour = colours[label]
            final = _metric(case_run, label, f"c{axle[0]}_final_error_pct")
            ax.fill_between(
                run.time,
                (estimate - band) / 1e3,
                (estimate + band) / 1e3,
                color=colour,
                alpha=0.18,
                linewidth=0,
                label=f"{label} ±3σ",
            )
            ax.plot(
                run.time,
                estimate / 1e3,
                color=colour,
                linestyle=styles[label],
                linewidth=1.3,
                label=f"{label} (final error {_format(final, 1)} %)",
            )
            shown.append(estimate / 1e3)
        limits = _limits(*shown)
        if limits is not None:
            ax.set_ylim(*limits)
        ax.set_ylabel(f"{text} axle {symbol} [kN/rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    _title(figure, "Axle cornering stiffness: estimates with ±3σ bands", case_run, "Figs. 5, 10")
    return figure


def measurements_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """Measured and filtered yaw rate and lateral acceleration, and the truth (Fig. 6)."""
    log = case_run.log
    measured_r = _column(log, signal_names.YAW_RATE)
    measured_ay = _column(log, signal_names.LATERAL_ACCELERATION)
    speed = _column(log, signal_names.SPEED)
    if measured_r is None or measured_ay is None or speed is None:
        return None
    log_time = log[signal_names.TIME].to_numpy(dtype=float)
    runs = {
        k: r
        for k, r in case_run.runs.items()
        if r.time.size == log_time.size and not _diverged(case_run, k)
    }
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, (r_ax, ay_ax) = new_axes(2)
    r_ax.plot(log_time, np.degrees(measured_r), **MEASURED_STYLE, label="measured (gyro)")
    ay_ax.plot(log_time, measured_ay, **MEASURED_STYLE, label="measured (accelerometer)")
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    truth_r = _column(case_run.truth, signal_names.YAW_RATE)
    truth_ay = _column(case_run.truth, signal_names.LATERAL_ACCELERATION)
    if truth_r is not None:
        r_ax.plot(time, np.degrees(truth_r), **TRUTH_STYLE)
    if truth_ay is not None:
        ay_ax.plot(time, truth_ay, **TRUTH_STYLE)
    for label, run in runs.items():
        r = _state(run, signal_names.YAW_RATE)
        beta_rate = _state(run, signal_names.SIDESLIP_RATE)
        if r is not None:
            r_ax.plot(
                run.time,
                np.degrees(r),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.1,
                label=f"{label} (filtered)",
            )
        if r is not None and beta_rate is not None:
            ay_ax.plot(
                run.time,
                speed * (beta_rate + r),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.1,
                label=f"{label}: u (β̇ + r)",
            )
    r_ax.set_ylabel("yaw rate r [deg/s]")
    ay_ax.set_ylabel("lateral acceleration $a_y$ [m/s²]")
    ay_ax.set_xlabel("time [s]")
    for ax in (r_ax, ay_ax):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8, markerscale=3)
    _title(
        figure, "Measured against filtered yaw rate and lateral acceleration", case_run, "Fig. 6"
    )
    return figure


def path_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """Closed-loop cases: driven path, reference path, cones; equal aspect, then y stretched."""
    reference = getattr(case_run.maneuver, "reference_path", None)
    x = _column(case_run.truth, POSITION_X)
    y = _column(case_run.truth, POSITION_Y)
    if reference is None or x is None or y is None:
        return None
    cones = getattr(case_run.maneuver, "cones", None)
    cone_x = np.asarray(getattr(cones, "cone_x", ()), dtype=float)
    cone_y = np.asarray(getattr(cones, "cone_y", ()), dtype=float)
    x_low, x_high = float(np.min(x)) - 5.0, float(np.max(x)) + 5.0
    ref_x, ref_y = np.asarray(reference.x, dtype=float), np.asarray(reference.y, dtype=float)
    keep = (ref_x >= x_low) & (ref_x <= x_high)
    figure = new_figure(11.0, 5.6, layout="constrained")
    true_ax, stretched_ax = figure.subplots(2, 1, height_ratios=(1, 2.2))
    for ax in (true_ax, stretched_ax):
        ax.plot(
            ref_x[keep],
            ref_y[keep],
            color="tab:green",
            linestyle="--",
            linewidth=1.2,
            label="reference path",
        )
        ax.plot(x, y, color="black", linewidth=1.4, label="driven path (CG, truth)")
        if cone_x.size:
            ax.plot(
                cone_x,
                cone_y,
                linestyle="none",
                marker="^",
                markersize=5,
                color="tab:orange",
                markeredgecolor="0.2",
                markeredgewidth=0.5,
                label=f"cones ({getattr(cones, 'standard', 'course')})",
            )
        ax.set_xlim(x_low, x_high)
        ax.set_ylabel("y [m]")
        ax.grid(True, alpha=0.3)
    true_ax.set_aspect("equal", adjustable="box")
    true_ax.set_title("to scale (equal aspect)", fontsize=9)
    stretched_ax.set_title("lateral scale stretched", fontsize=9)
    stretched_ax.set_xlabel("x [m]")
    stretched_ax.legend(loc="best", fontsize=8)
    hits = case_run.cone_hits
    hits_text = f", cones hit: {hits:g}" if hits is not None and math.isfinite(hits) else ""
    _title(
        figure, f"Path (closed-loop {getattr(case_run.maneuver, 'kind', '')}{hits_text})", case_run
    )
    return figure


def tyre_curve_data(case_run: CaseRun) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """Per axle of a truth with tyre-level signals: (axle slip angle [rad], ΣF_y of its
    wheels [N], reference C [N/rad]), from the columns its truth model declares
    (:class:`~truthsim.models.base.AxleSignals`); C the truth's (constant) reference axle
    stiffness. Axles whose columns are missing are left out.
    """
    truth = case_run.truth
    data = {}
    for axle in AXLES:
        signals = _axle_signals(case_run, axle)
        if signals is None:
            continue
        forces = [_column(truth, c) for c in signals.wheel_lateral_forces]
        slip = _column(truth, signals.slip_angle)
        c = _column(truth, signals.reference_stiffness)
        if any(f is None for f in forces) or slip is None or c is None:
            continue
        data[axle] = (slip, np.sum(forces, axis=0), float(np.mean(c)))
    return data


def tyre_curves_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """ΣF_y against axle slip angle with the linear line −C α, front and rear (Fig. 9)."""
    data = tyre_curve_data(case_run)
    if not data:
        return None
    colours = observer_colours(result)
    figure, axes = new_axes(1, len(data), width=11.0, row_height=4.2, sharex=False)
    for ax, (axle, (slip, force, stiffness)) in zip(axes, data.items(), strict=True):
        name = AXLES[axle][0]
        alpha_deg = np.degrees(slip)
        ax.plot(
            alpha_deg,
            force / 1e3,
            linestyle="none",
            marker=".",
            markersize=2.5,
            color="black",
            alpha=0.5,
            label=r"truth (Magic Formula), $\Sigma F_y$ of the axle",
        )
        reach = max(float(np.max(np.abs(slip))), 1e-4)
        line = np.linspace(-reach, reach, 3)
        ax.plot(
            np.degrees(line),
            -stiffness * line / 1e3,
            color="tab:green",
            linewidth=1.4,
            label=f"linear −C α, C = {stiffness / 1e3:.1f} kN/rad (reference)",
        )
        for label, run in _aligned_runs(case_run).items():
            estimate = _state(run, name)
            if estimate is None:
                continue
            final = float(estimate[-1])
            ax.plot(
                np.degrees(line),
                -final * line / 1e3,
                color=colours[label],
                linestyle="--",
                linewidth=1.1,
                label=f"{label} final −Ĉ α, Ĉ = {final / 1e3:.1f} kN/rad",
            )
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.axvline(0.0, color="0.6", linewidth=0.6)
        ax.set_xlabel(f"{axle} axle slip angle α [deg]")
        ax.set_ylabel(rf"{axle} axle lateral force $\Sigma F_y$ [kN]")
        ax.set_title(f"{axle} axle", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7, markerscale=3)
    _title(figure, "Lateral tyre characteristic of the axles", case_run, "Fig. 9")
    return figure
