"""The prediction horizon of ``truthsim tune --objective innovation-likelihood --horizon-s H``
(docs/guide/tuning.md, "The prediction horizon"): the likelihood of the measurements H
seconds apart, each predicted H ahead by the filter updated only with the ones before. The
filter is run on copies of a tuning case that update every h = round(H / Δt) samples
(:func:`horizon_cases`); the objective is :mod:`truthsim.tuning.objectives`' likelihood over
their updates.
"""

from __future__ import annotations

import numpy as np

from truthsim.errors import ConfigError
from truthsim.tuning.data import TuningCase, updates_every

#: the longest prediction horizon of ``--horizon-s`` [s]
MAX_HORIZON_S = 10.0
#: the decimated runs of ``--horizon-s``: this many, their first updates spread evenly over
#: one horizon (docs/guide/tuning.md, "Tuning without truth")
HORIZON_PHASES = 4


def horizon_cases(case: TuningCase, horizon_s: float | None) -> list[TuningCase]:
    """The runs ``--horizon-s`` scores on a case: :data:`HORIZON_PHASES` copies of it with
    an update every h = round(horizon_s / Δt) samples (at least 1), the first update of
    copy j at sample j·h // HORIZON_PHASES (:func:`truthsim.tuning.data.updates_every`);
    fewer copies when h is smaller. None: the case itself."""
    if horizon_s is None:
        return [case]
    every = max(1, round(horizon_s / case.time_step))
    phases = sorted({j * every // HORIZON_PHASES for j in range(HORIZON_PHASES)})
    return [updates_every(case, every, phase) for phase in phases]


def check_horizon(horizon_s: float | None, objective: str) -> None:
    """ConfigError unless ``horizon_s`` is None or a number in (0, MAX_HORIZON_S] seconds
    given with ``innovation-likelihood``."""
    if horizon_s is None:
        return
    if objective != "innovation-likelihood":
        raise ConfigError(
            f"--horizon-s: applies to --objective innovation-likelihood, not {objective!r}"
        )
    if not (isinstance(horizon_s, int | float) and not isinstance(horizon_s, bool)
            and 0 < horizon_s <= MAX_HORIZON_S):  # fmt: skip
        raise ConfigError(
            f"--horizon-s {horizon_s!r}: expected a number of seconds in (0, {MAX_HORIZON_S:g}]"
        )


def check_scored_samples(
    cases: list[TuningCase], blocks: int, horizon_s: float | None, adaptation_window: float
) -> None:
    """ConfigError when a case, or one of its runs of ``--horizon-s`` (:func:`horizon_cases`),
    has fewer samples the objective can score than ``blocks``: each block needs one, and
    every trial would fail. A sample can be scored when the observer gets its measurement
    and it is ``adaptation_window`` [s] or more after the case's first sample (the samples
    :class:`truthsim.pipeline.metrics.RunContext` scores, before the filter may skip one)."""
    for case in cases:
        for scored in horizon_cases(case, horizon_s):
            time = scored.time
            count = int(np.count_nonzero(scored.measured_mask
                                         & (time >= time[0] + adaptation_window)))  # fmt: skip
            if count >= blocks:
                continue
            if horizon_s is not None:
                lead = f"--horizon-s {horizon_s:g}"
                fix = "a shorter horizon" + (", fewer blocks" if blocks > 1 else "")
            elif blocks > 1:
                lead, fix = f"--blocks {blocks}", f"at most {count} blocks"
            else:
                lead, fix = "--from-s/--to-s", "a span longer than the adaptation window"
            raise ConfigError(
                f"{lead}: {scored.name} has {count} sample(s) to score (measured, "
                f"{adaptation_window:g} s or more after its start)"
                + (f", fewer than the {blocks} blocks (one each)" if blocks > 1 else "")
                + f": every trial would fail; expected {fix} or a longer span"
            )
