"""Do simulated verdicts transfer to the real car? Observers on the real log and on its twin.

The log's span is replayed on the calibrated twin (:mod:`truthsim.twin.replay`); every
observer named (default: every registered one that runs on its default settings) then runs
twice through the same pipeline as ``truthsim estimate``
(:func:`truthsim.pipeline.estimate.estimate_log`): on the real sensors, scored against the
log's sideslip channel, and on the twin's virtual sensors (``twin.csv``: the vehicle file's
sensor errors and noise), scored against the twin's truth.
The table gives β RMSE real, β RMSE twin, their ratio (twin / real) and the r RMSE of both,
and the Spearman rank correlation ρ of the observers' β RMSE on the two (ranks with ties
averaged; ρ = Pearson correlation of the ranks: Spearman, Am. J. Psychol. 15, 1904).

A run that diverges (:mod:`observers.truth_free.divergence`, the rules of ``truthsim
estimate``) is a result, not a stop: its row keeps the observer with empty (NaN) scores on
that side and says where and why in ``real_run`` / ``twin_run`` (``ok`` otherwise; columns
after the published six), and ρ is taken over the observers that finished on both.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from observers.installed import get_observer, observer_names
from observers.logs.channels import ChannelMap, load_channel_map
from observers.truth_free.divergence import DivergenceError
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.output.files import check_output_folder, output_folder, write_frame, write_text
from truthsim.output.plotting import save_figure
from truthsim.pipeline.estimate import estimate_log
from truthsim.pipeline.inputs import estimate_inputs
from truthsim.twin.replay import TRUTH, run_replay, span_mask
from truthsim.vehicle import VehicleParameters


def spearman(first: np.ndarray, second: np.ndarray) -> float:
    """Spearman's rank correlation of two equal-length samples (ties: average ranks)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if first.size != second.size or first.size < 2:
        raise ConfigError("spearman: needs two samples of the same length >= 2")
    a, b = pd.Series(first).rank().to_numpy(), pd.Series(second).rank().to_numpy()
    if np.std(a) == 0.0 or np.std(b) == 0.0:
        return math.nan
    return float(np.corrcoef(a, b)[0, 1])


@dataclass(frozen=True)
class TransferResult:
    """The table (one row per observer) and Spearman's ρ of the β RMSE ranking over the
    observers that finished on both logs (NaN with fewer than two)."""

    table: pd.DataFrame
    spearman: float

    @property
    def finished(self) -> pd.DataFrame:
        """The rows of the observers whose runs on both logs finished."""
        return self.table[(self.table.real_run == OK) & (self.table.twin_run == OK)]


#: the ``real_run`` / ``twin_run`` entry of a run that finished
OK = "ok"


def _scores(path: Path, observer, channel_map: ChannelMap | None) -> tuple[float, float, str]:
    """β RMSE [deg], r RMSE [deg/s] and ``ok``; NaN, NaN and where it diverged if it did."""
    try:
        result = estimate_log(path, observer, channel_map, keep_run=False)
    except DivergenceError as error:
        return math.nan, math.nan, str(error.divergence)
    return result.metrics["beta_rmse_deg"], result.metrics["yaw_rate_rmse_deg_s"], OK


def _span_copy(log: Path, channel_map: ChannelMap | None, from_s, to_s, folder: Path) -> Path:
    """The log's rows inside the span, as a CSV in ``folder`` (the same channels)."""
    frame = pd.read_csv(log)
    time_column = channel_map.time_channel if channel_map is not None else "t [s]"
    if time_column not in frame:
        raise ConfigError(f"{log}: no time column {time_column!r}")
    keep = span_mask(frame[time_column].to_numpy(dtype=float), from_s, to_s, str(log))
    path = folder / "real_span.csv"
    frame[keep].to_csv(path, index=False)
    return path


def _require_sideslip_truth(log: Path, channel_map: ChannelMap | None) -> None:
    """ConfigError unless the log names a sideslip truth: the observers' β RMSE on the real
    log is scored against it (a log that is not there is left to the replay to report)."""
    if channel_map is not None:
        if any(spec.column == signal_names.SIDESLIP for spec in channel_map.truth):
            return
        missing = f"{channel_map.source} maps none (expected an entry truth: sideslip)"
    else:
        column = signal_names.TRUE_PREFIX + signal_names.SIDESLIP
        if not log.is_file() or column in pd.read_csv(log, nrows=0).columns:
            return
        missing = f"it has no {column!r} column (or a channel map's truth: sideslip)"
    raise ConfigError(f"--log {log}: transfer scores the observers on the real log against its "
                      f"sideslip channel, and {missing}")  # fmt: skip


def run_transfer(
    log: str | Path,
    vehicle: VehicleParameters,
    channels: ChannelMap | str | Path | None = None,
    *,
    observers: list[str] | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    out: str | Path | None = None,
    force: bool = False,
    seed: int = 1,
) -> TransferResult:
    """Replay, run the observers on both logs, score, rank (module docstring); with ``out``,
    write ``transfer.csv``, ``transfer.md``, ``transfer.png`` and the replay's ``twin.csv``.
    ``seed``: the twin log's random draws (its sensors' noise and any disturbance)."""
    log = Path(log)
    if log.suffix.lower() != ".csv":
        raise ConfigError(f"--log {log}: transfer reads a CSV log")
    names = observers or [n for n in observer_names() if get_observer(n).runs_with_defaults]
    for number, name in enumerate(names):  # an unknown name fails before any work
        if name in names[:number]:
            raise ConfigError(f"--observer {name}: named twice (one row of the ranking each)")
        if not get_observer(name).runs_with_defaults:
            raise ConfigError(f"--observer {name}: transfer runs each observer on its default "
                              "settings, which this one cannot run on; leave it out")  # fmt: skip
    channel_map = channels if isinstance(channels, ChannelMap) or channels is None else (
        load_channel_map(channels))  # fmt: skip
    _require_sideslip_truth(log, channel_map)
    if out is not None:  # before the replay and the observers' runs, not after them
        check_output_folder(Path(out), kind="transfer", force=force,
                            inputs=estimate_inputs(log, channels, None))  # fmt: skip
    replay = run_replay(log, vehicle, channel_map, from_s=from_s, to_s=to_s, seed=seed)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        real_path = _span_copy(log, channel_map, from_s, to_s, folder)
        twin_path = folder / "twin.csv"
        write_frame(replay.log, twin_path)
        for name in names:
            observer = get_observer(name).from_settings(vehicle.single_track(), {})
            beta_real, yaw_rate_real, real_run = _scores(real_path, observer, channel_map)
            beta_twin, yaw_rate_twin, twin_run = _scores(twin_path, observer, None)
            rows.append(
                {
                    "observer": name,
                    "beta_rmse_real_deg": beta_real,
                    "beta_rmse_twin_deg": beta_twin,
                    "ratio_twin_over_real": beta_twin / beta_real,
                    "yaw_rate_rmse_real_deg_s": yaw_rate_real,
                    "yaw_rate_rmse_twin_deg_s": yaw_rate_twin,
                    "real_run": real_run,
                    "twin_run": twin_run,
                }
            )
    table = pd.DataFrame(rows)
    finished = table[(table.real_run == OK) & (table.twin_run == OK)]
    rho = (
        spearman(finished.beta_rmse_real_deg, finished.beta_rmse_twin_deg)
        if len(finished) >= 2
        else math.nan
    )
    result = TransferResult(table, rho)
    if out is not None:
        span = f"t = {replay.inputs.time[0]:g}-{replay.inputs.time[-1]:g} s"
        inputs = estimate_inputs(log, channels, None)
        with output_folder(Path(out), kind="transfer", force=force, inputs=inputs) as target:
            write_frame(table, target / "transfer.csv")
            write_text(transfer_markdown(result, vehicle.name, log.name, span),
                       target / "transfer.md")  # fmt: skip
            write_frame(replay.log, target / "twin.csv")
            save_figure(transfer_figure(result), target / "transfer.png")
    return result


def transfer_markdown(result: TransferResult, vehicle: str, log: str, span: str) -> str:
    lines = [
        "# Transfer: observers on the real log and on its twin", "",
        f"Log {log}, {span}; twin: vehicle {vehicle} on {TRUTH}, its sensors' errors and "
        "noise from the vehicle file.", "",
        "| observer | β RMSE real [deg] | β RMSE twin [deg] | twin / real | r RMSE real "
        "[deg/s] | r RMSE twin [deg/s] |",
        "|---|---:|---:|---:|---:|---:|",
    ]  # fmt: skip
    diverged = []
    for row in result.table.itertuples():
        for side, status in (("real log", row.real_run), ("twin", row.twin_run)):
            if status != OK:
                diverged.append(f"- {row.observer} on the {side}: {status}")
        lines.append(
            f"| {row.observer} | {_cell(row.beta_rmse_real_deg, 3, row.real_run)} | "
            f"{_cell(row.beta_rmse_twin_deg, 3, row.twin_run)} | "
            f"{_cell(row.ratio_twin_over_real, 2, OK)} | "
            f"{_cell(row.yaw_rate_rmse_real_deg_s, 3, row.real_run)} | "
            f"{_cell(row.yaw_rate_rmse_twin_deg_s, 3, row.twin_run)} |"
        )
    count = len(result.finished)
    lines += ["", f"Spearman rank correlation of the β RMSE: ρ = {result.spearman:.2f} "
              f"(the {count} observers that finished on both logs)"]  # fmt: skip
    if diverged:
        lines += ["", "Diverged runs (nothing of them scored):", *diverged]
    return "\n".join(lines) + "\n"


def _cell(value: float, decimals: int, status: str) -> str:
    if status != OK:
        return "diverged"
    return "–" if math.isnan(value) else f"{value:.{decimals}f}"


def transfer_figure(result: TransferResult):
    """β RMSE real against twin, one point per observer, with the 0.67-1.5 band."""
    from truthsim.output.plotting import new_figure

    figure = new_figure(6, 5.5, layout="constrained")
    ax = figure.subplots()
    table = result.finished
    real, twin = table.beta_rmse_real_deg.to_numpy(), table.beta_rmse_twin_deg.to_numpy()
    top = 1.15 * float(np.max(np.concatenate([real, twin]))) if len(table) else 1.0
    line = np.array([0.0, top])
    ax.plot(line, line, color="0.3", lw=1, label="twin = real")
    ax.fill_between(line, 0.67 * line, 1.5 * line, color="tab:green", alpha=0.12,
                    label="0.67-1.5 x real")  # fmt: skip
    ax.scatter(real, twin, color="tab:red", zorder=3)
    for name, x, y in zip(table.observer, real, twin, strict=True):
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("β RMSE on the real log [deg]")
    ax.set_ylabel("β RMSE on the twin [deg]")
    left_out = len(result.table) - len(table)
    note = f" ({left_out} diverged, not shown)" if left_out else ""
    ax.set_title(f"transfer: Spearman ρ = {result.spearman:.2f}{note}")
    ax.legend(loc="upper left", fontsize=8)
    return figure
