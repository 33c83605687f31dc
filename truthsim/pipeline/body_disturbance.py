"""The body disturbance of the 7-DOF truth: an unmodelled lateral force and yaw moment
(docs/models/truth-models.md, docs/guide/twin.md).

Two independent stationary first-order Gauss-Markov processes
(:func:`truthsim.pipeline.sensors.gauss_markov`), a lateral force F_d [N] at the CG and a
yaw moment M_d [N m], each drawn once per sample and held over the sample interval (as the
steer noise is), enter the body equations
(:func:`truthsim.models.two_track_equations.body_rates`)::

    M (v̇_y + v_x r) = Σ F_y,i + F_d,      I_z ṙ = Σ (x_i F_y,i − y_i F_x,i) + M_d

    E[F_d(t) F_d(t + Δt)] = σ_F² exp(−|Δt| / τ_F),   E[M_d(t) M_d(t + Δt)] = σ_M² exp(−|Δt| / τ_M)

F_d is a real force: the accelerometer reads it (a_y = (Σ F_y,i + F_d) / M) and the lateral
load transfer follows it; the steer sensor reads nothing of either. A truth model takes it
only when it declares :attr:`~truthsim.models.base.TruthModel.has_body_disturbance` (the
7-DOF two-track truth); the linear single-track truths refuse it.

Where it is given: ``body_disturbance:`` of a suite or a study file, ``truthsim simulate
--body-disturbance KEY=VALUE ...`` (the keys :data:`BODY_DISTURBANCE_KEYS`, read by
:func:`truthsim.pipeline.suite.checked_body_disturbance`), and, for a
calibrated twin's replay, the vehicle file's ``two_track.replay_lateral_force_disturbance_*``
and ``replay_yaw_moment_disturbance_*`` fields (:meth:`BodyDisturbance.of_vehicle`). Off
(None) by default everywhere, so every published number is unchanged.

Draws: one numpy Generator ``default_rng((*seed, 4))`` per run — the run's truth seed
extended by :data:`BODY_DISTURBANCE_STREAM`, a stream of its own, so the steer noise and the
sensor draws are the same with and without it — giving n standard normals for the force,
then n for the moment (n samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from truthsim.core.checks import gauss_markov_parameters
from truthsim.errors import ConfigError
from truthsim.pipeline.sensors import gauss_markov
from truthsim.vehicle import VehicleParameters

#: the extra seed entry of the body disturbance's Generator (module docstring)
BODY_DISTURBANCE_STREAM = 4

#: the keys of a ``body_disturbance`` mapping (suite, study, ``simulate --body-disturbance``)
BODY_DISTURBANCE_KEYS = (
    "lateral_force_std_n",
    "lateral_force_time_s",
    "yaw_moment_std_n_m",
    "yaw_moment_time_s",
)


@dataclass(frozen=True)
class BodyDisturbance:
    """The body disturbance's two processes (module docstring): lateral_force_std_n σ_F [N]
    and lateral_force_time_s τ_F [s] of F_d; yaw_moment_std_n_m σ_M [N m] and
    yaw_moment_time_s τ_M [s] of M_d. Each σ >= 0 (0: that process is off) and each τ > 0
    where its σ is; checked on construction."""

    lateral_force_std_n: float = 0.0
    lateral_force_time_s: float = 0.0
    yaw_moment_std_n_m: float = 0.0
    yaw_moment_time_s: float = 0.0
    #: where the values came from, for error messages (``body_disturbance``, ``two_track``)
    where: str = field(default="body_disturbance", compare=False)

    def __post_init__(self) -> None:
        for std_name, time_name, unit in (
            ("lateral_force_std_n", "lateral_force_time_s", "N"),
            ("yaw_moment_std_n_m", "yaw_moment_time_s", "N m"),
        ):
            std, time = gauss_markov_parameters(
                std_name, getattr(self, std_name), time_name, getattr(self, time_name),
                prefix=f"{self.where}.", unit=unit, error=ConfigError,
            )  # fmt: skip
            object.__setattr__(self, std_name, std)
            object.__setattr__(self, time_name, time)

    @classmethod
    def of_vehicle(cls, vehicle: VehicleParameters) -> BodyDisturbance:
        """A calibrated twin's replay disturbance: the vehicle file's
        ``two_track.replay_lateral_force_disturbance_std_n`` / ``_time_s`` and
        ``replay_yaw_moment_disturbance_std_n_m`` / ``_time_s``."""
        data = vehicle.require_two_track()
        return cls(
            data.replay_lateral_force_disturbance_std_n,
            data.replay_lateral_force_disturbance_time_s,
            data.replay_yaw_moment_disturbance_std_n_m,
            data.replay_yaw_moment_disturbance_time_s,
            where="two_track",
        )

    @property
    def is_off(self) -> bool:
        """True when both standard deviations are 0 (the truth is then undisturbed)."""
        return self.lateral_force_std_n == 0.0 and self.yaw_moment_std_n_m == 0.0

    def as_mapping(self) -> dict[str, float]:
        """The four values by :data:`BODY_DISTURBANCE_KEYS` (a study's fingerprint)."""
        return {key: getattr(self, key) for key in BODY_DISTURBANCE_KEYS}

    def draw(
        self, time: np.ndarray, seed: int | tuple[int, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """(F_d [N], M_d [N m]) at the samples ``time`` [s] of the run of truth seed
        ``seed``: ``default_rng((*seed, 4))``, the force's n standard normals, then the
        moment's, each through :func:`~truthsim.pipeline.sensors.gauss_markov`."""
        entries = tuple(seed) if isinstance(seed, (tuple, list)) else (seed,)
        rng = np.random.default_rng((*entries, BODY_DISTURBANCE_STREAM))
        force_draws = rng.standard_normal(time.size)
        moment_draws = rng.standard_normal(time.size)
        return (
            gauss_markov(time, self.lateral_force_std_n, self.lateral_force_time_s, force_draws),
            gauss_markov(time, self.yaw_moment_std_n_m, self.yaw_moment_time_s, moment_draws),
        )

