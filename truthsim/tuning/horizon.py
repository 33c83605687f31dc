"""The prediction horizon of ``truthsim tune --objective innovation-likelihood --horizon-s H``
(docs/guide/tuning.md, "The prediction horizon"): the likelihood of the measurements H
seconds apart, each predicted H ahead by the filter updated only with the ones before. The
filter is run on copies of a tuning case that update every h = round(H / Δt) samples
(:func:`horizon_cases`); the objective is :mod:`truthsim.tuning.objectives`' likelihood over
their updates.
"""

from __future__ import annotations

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
