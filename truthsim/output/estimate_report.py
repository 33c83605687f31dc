"""The files ``truthsim estimate`` writes into its output folder.

    OBSERVER.csv               the estimates (ObserverRun.columns), then ``gap [-]``
                               (0; 1 predicted through a gap before this sample; 2 the
                               observer re-initialised here — observers.logs.resample)
    OBSERVER_metrics.txt       the metrics that apply (NaN ones left out)
    checks.md                  the plausibility checks (observers.logs.plausibility)
    OBSERVER_consistency.md    NIS against its χ² band, excitation, inconsistent segments
                               (observers.truth_free.consistency): what the run says without truth
    OBSERVER_nis.png           NIS over time with its band, and the axle slip angles

matplotlib is imported only when a figure is drawn (``truthsim --help`` stays fast).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from observers.logs.plausibility import findings_markdown
from observers.logs.resample import GAP
from observers.truth_free.consistency import (
    EXCITATION_SLIP,
    MIN_SEGMENT,
    WINDOW,
    Consistency,
    chi2_quantile,
)
from truthsim.core import signal_names
from truthsim.output.files import inside, write_frame, write_text
from truthsim.output.plotting import FigureJobs, new_figure, plot_series, save_figure
from truthsim.pipeline.estimate import EstimateResult
from truthsim.pipeline.metrics import OBSERVER_METRICS

#: segments listed in the consistency report (the rest are counted)
LISTED_SEGMENTS = 20
#: points of the shading of the inconsistent segments at most (every k-th sample)
SEGMENT_MASK_POINTS = 20_000


def metric_lines(result: EstimateResult) -> list[str]:
    """``name = value`` for every metric that applies."""
    return [
        f"{m.name} = {result.metrics[m.name]:.6g}"
        for m in OBSERVER_METRICS
        if not math.isnan(result.metrics[m.name])
    ]


def write_estimate(result: EstimateResult, folder: Path, *, figures: bool = True) -> list[Path]:
    """Write the files of the module docstring into ``folder``; returns their paths. The
    NIS figure is drawn in a worker process while the tables are written
    (:class:`~truthsim.output.plotting.FigureJobs`)."""
    name = result.observer
    figure = inside(folder, f"{name}_nis.png") if figures else None
    jobs = [functools.partial(save_nis_figure, result.consistency, name, figure)] if figures else []
    with FigureJobs(jobs) as drawing:
        written = [inside(folder, f"{name}.csv")]
        write_frame(result.estimates, written[-1])
        written.append(inside(folder, f"{name}_metrics.txt"))
        write_text("\n".join(metric_lines(result)) + "\n", written[-1])
        written.append(inside(folder, "checks.md"))
        write_text(findings_markdown(list(result.findings), result.prepared.source.path),
                   written[-1])  # fmt: skip
        written.append(inside(folder, f"{name}_consistency.md"))
        write_text(consistency_markdown(result, figure), written[-1])
        written += list(drawing.results())
    return written


def consistency_markdown(result: EstimateResult, figure: Path | None) -> str:
    """The no-truth report (observers.truth_free.consistency) as markdown."""
    c = result.consistency
    time, updated = c.time, result.estimates[signal_names.UPDATED]
    duration = float(time[-1] - time[0]) if time.size > 1 else 0.0
    inconsistent = sum(s.duration for s in c.segments)
    lines = [
        f"# {result.observer} on {result.prepared.source.path}: consistency without truth",
        "",
        f"{time.size} samples over {duration:.1f} s; the filter updated in "
        f"{100 * float(np.mean(updated)):.1f} % of them.",
        "",
        "## NIS against its χ² band",
        "",
    ]
    if c.measurements == 0:
        lines += [
            f"{result.observer} makes no measurement update (it has no innovations and no "
            "covariance): there is no NIS to judge it by.",
            "",
        ]
    else:
        lines += [
            f"NIS = νᵀ S⁻¹ ν of the {c.measurements} measurements is χ²({c.measurements}) "
            f"when the model fits: 95 % of single values inside [{c.single_band[0]:.3g}, "
            f"{c.single_band[1]:.3g}], the {WINDOW:g}-s mean ({c.window_samples} samples) "
            f"inside [{c.window_band[0]:.3g}, {c.window_band[1]:.3g}].",
            "",
            f"- median NIS: {_median(c.nis):.3g} (χ²({c.measurements}) median "
            f"{chi2_quantile(0.5, c.measurements):.3g})",
            f"- single NIS inside its 95 % band: {_pct(c.share_in_band)} of the updates",
            f"- {WINDOW:g}-s mean above its band: {_pct(c.share_window_above)} of the updates",
            f"- inconsistent segments (mean above the band for more than {MIN_SEGMENT:g} s): "
            f"{len(c.segments)}, {inconsistent:.1f} s in all "
            f"({100 * inconsistent / duration if duration else 0:.1f} % of the log)",
            "",
        ]
    if c.segments:
        lines += ["| from [s] | to [s] | duration [s] | mean NIS |", "|---:|---:|---:|---:|"]
        longest = sorted(c.segments, key=lambda s: -s.duration)[:LISTED_SEGMENTS]
        for s in sorted(longest, key=lambda s: s.start):
            lines.append(f"| {s.start:.2f} | {s.end:.2f} | {s.duration:.2f} | {s.mean_nis:.3g} |")
        if len(c.segments) > LISTED_SEGMENTS:
            lines.append(f"\n(the {LISTED_SEGMENTS} longest of {len(c.segments)} listed)")
        lines.append("")
    lines += [
        "## Excitation: when the cornering stiffness can be learned",
        "",
        f"Share of the updates with the axle slip angle (from the estimates) at least "
        f"{math.degrees(EXCITATION_SLIP):g} deg in magnitude:",
        "",
        "| axle | excited | variance fell (learned) |",
        "|---|---:|---:|",
    ]
    learned = {
        "front": c.learning.get(signal_names.CORNERING_STIFFNESS_FRONT),
        "rear": c.learning.get(signal_names.CORNERING_STIFFNESS_REAR),
    }
    for axle in ("front", "rear"):
        share = learned[axle]
        said = _pct(share) if share is not None else "not estimated"
        lines.append(f"| {axle} | {_pct(c.excitation[axle])} | {said} |")
    gaps = result.prepared.gaps
    lines += [
        "",
        "## Gaps",
        "",
        f"{sum(g.kind == 'predicted' for g in gaps)} predicted through, "
        f"{sum(g.kind != 'predicted' for g in gaps)} re-initialised (column `{GAP}` of "
        f"{result.observer}.csv: 1 and 2).",
    ]
    if figure is not None:
        lines += ["", f"![NIS over time]({figure.name})"]
    return "\n".join(lines) + "\n"


def _pct(value: float) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{100 * value:.1f} %"


def _median(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else math.nan


def save_nis_figure(c: Consistency, observer: str, path: Path) -> Path:
    """NIS (single values and 1-s mean) with its bands and the inconsistent segments; below,
    the axle slip angles against the excitation threshold. A long log's lines are drawn as
    their envelope per pixel column (:func:`truthsim.output.plotting.plot_series`: the same
    picture from a few thousand points)."""
    figure = new_figure(10, 6.5)
    top, bottom = figure.subplots(2, 1, sharex=True)
    figure.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.95, hspace=0.1)
    if c.measurements == 0:  # no measurement update (learned-sideslip): no NIS to draw
        top.text(0.5, 0.5, f"{observer} makes no measurement update: no NIS",
                 ha="center", va="center", transform=top.transAxes)  # fmt: skip
        top.set_yticks([])
    else:
        _nis_panel(top, c, observer)
    plot_series(bottom, c.time, np.degrees(c.slip_front), color="C0", lw=0.6,
                label="front slip angle α_F")  # fmt: skip
    plot_series(bottom, c.time, np.degrees(c.slip_rear), color="C1", lw=0.6,
                label="rear slip angle α_R")  # fmt: skip
    threshold = math.degrees(EXCITATION_SLIP)
    bottom.axhspan(-threshold, threshold, color="0.85", label="not excited (|α| < 0.5 deg)")
    bottom.set_ylabel("slip angle [deg]")
    bottom.set_xlabel("t [s]")
    bottom.legend(loc="upper right", fontsize=8)
    return save_figure(figure, path)


def _nis_panel(top, c: Consistency, observer: str) -> None:
    """The NIS panel of :func:`save_nis_figure`."""
    plot_series(top, c.time, c.nis, lw=0.4, color="0.7", label="NIS")
    plot_series(top, c.time, c.nis_window_mean, lw=1.2, color="C0",
                label=f"{WINDOW:g}-s mean NIS")  # fmt: skip
    top.axhspan(*c.window_band, color="C2", alpha=0.5, zorder=3,
                label=f"95 % band of the {WINDOW:g}-s mean")  # fmt: skip
    top.axhline(c.single_band[1], color="C2", ls="--", lw=0.8, label="95 % bound of one NIS")
    if c.segments:  # one shaded artist for all segments (an hour-long log has hundreds)
        time, inside_segment = _segment_mask(c)
        top.fill_between(time, 0, 1, where=inside_segment, color="C3", zorder=2.5,
                         alpha=0.12, transform=top.get_xaxis_transform(), linewidth=0,
                         label="inconsistent (> 1 s above the band)")  # fmt: skip
    top.set_yscale("log")
    top.set_ylabel("NIS [-]")
    top.set_title(f"{observer}: normalised innovation squared against χ²({c.measurements})")
    top.legend(loc="lower left", ncol=3, fontsize=8)


def _segment_mask(c: Consistency) -> tuple[np.ndarray, np.ndarray]:
    """(time, inside an inconsistent segment) at :data:`SEGMENT_MASK_POINTS` points at most
    (a sample of every k-th: the segments last a second or more)."""
    starts = np.searchsorted(c.time, [s.start for s in c.segments], side="left")
    stops = np.searchsorted(c.time, [s.end for s in c.segments], side="right")
    depth = np.zeros(c.time.size + 1, dtype=int)
    np.add.at(depth, starts, 1)
    np.add.at(depth, stops, -1)
    inside_segment = np.cumsum(depth[:-1]) > 0
    every = max(1, c.time.size // SEGMENT_MASK_POINTS)
    return c.time[::every], inside_segment[::every]
