"""The plant (truth model) interface the simulation loop drives (SPEC §3).

A plant is a continuous-time ODE ``dx/dt = f(t, x, control)`` that the loop in
:mod:`truthsim.simulate` integrates with scipy's solvers over each 10 ms control interval
(:mod:`truthsim.held_control`), holding the control constant (zero-order hold), or — for the
discrete reference truth — a map ``x_{k+1} = F(x_k, control_k)``. After the run, the plant
turns the sampled states into the ground-truth DataFrame whose column names
(``"sideslip [rad]"`` …) are shared with the observers' state names, so metrics can match
estimate to truth by name.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import pandas as pd

from maneuvers.base import VehiclePose
from truthsim.errors import ConfigError

#: earth-frame position and heading columns every truth model writes (for drivers and plots)
POSITION_X = "position_x [m]"
POSITION_Y = "position_y [m]"
YAW_ANGLE = "yaw_angle [rad]"


@dataclass(frozen=True)
class ControlInput:
    """What the plant receives during one control interval.

    steer_angle: road-wheel angle actually applied [rad] (command plus process noise);
    target_speed: set point of the speed-hold controller [m/s].
    """

    steer_angle: float
    target_speed: float


SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class SolverSettings:
    """solve_ivp method and tolerances (see benchmarks/ for how they were chosen);
    max_step [s]."""

    method: str = "RK45"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = np.inf

    def __post_init__(self) -> None:
        if self.method not in SOLVE_IVP_METHODS:
            raise ConfigError(
                f"solver method = {self.method!r}: expected one of {', '.join(SOLVE_IVP_METHODS)}"
            )
        for name in ("rtol", "atol", "max_step"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ConfigError(f"solver {name} = {value!r}: expected a positive number")


class Plant(ABC):
    """A truth model of the vehicle."""

    #: identifier used in suite files, e.g. ``"linear-single-track"``
    name: str = ""
    #: one-line description shown by the CLI
    description: str = ""
    #: True for a plant stepped by :meth:`advance` (discrete map) instead of solve_ivp
    discrete: bool = False
    solver: SolverSettings = SolverSettings()

    @abstractmethod
    def initial_state(self, speed: float) -> np.ndarray:
        """State at t = 0 driving straight at ``speed`` [m/s]."""

    def start_interval(self, state: np.ndarray, control: ControlInput) -> np.ndarray:
        """State to integrate from when ``control`` starts; plants whose speed is an input
        (the linear truths) set it here. The default changes nothing."""
        return state

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        """Time derivative of the state (continuous plants)."""
        raise NotImplementedError(f"plant {self.name!r} is discrete: use advance()")

    def advance(self, state: np.ndarray, control: ControlInput, step: float) -> np.ndarray:
        """State one control interval later (discrete plants)."""
        raise NotImplementedError(f"plant {self.name!r} is continuous: use derivatives()")

    @abstractmethod
    def pose(self, time: float, state: np.ndarray) -> VehiclePose:
        """Position, heading and speed a driver model sees."""

    @abstractmethod
    def truth(
        self,
        time: np.ndarray,
        states: np.ndarray,
        steer_angle: np.ndarray,
        target_speed: np.ndarray,
    ) -> pd.DataFrame:
        """Ground-truth columns at the sample times.

        ``states`` is (n, n_states), the state at each sample; ``steer_angle`` and
        ``target_speed`` are the controls held from each sample to the next. Must contain at
        least the columns in :data:`observers.log.CORE_TRUTH_COLUMNS`.
        """
