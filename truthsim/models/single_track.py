"""Linear single-track truth models (docs/models/truth-models.md): the paper's first experiments.

Two flavours, labelled everywhere they appear:

* ``linear-single-track`` — the continuous equations of docs/models/observers.md integrated with
  ``solve_ivp`` (the realistic reference: the truth is not the observer's discretisation);
* ``linear-single-track-discrete`` — the observer's own first-order Euler model
  (β_{k+1} = β_k + β̇_k Δt, β̇_{k+1} = f3(x_k)), the only truth on which the paper's
  0.02 deg β RMSE is reachable (docs/results/paper.md).

Both integrate the earth-frame position alongside (ψ̇ = r, Ẋ = u cos(ψ + β),
Ẏ = u sin(ψ + β)) so closed-loop manoeuvres can be driven on them. Speed is held at the
manoeuvre's target speed (constant-speed model).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from maneuvers.base import VehiclePose
from observers.model import SingleTrackParameters, single_track_derivatives
from truthsim.core import signal_names
from truthsim.models.base import (
    POSITION_X,
    POSITION_Y,
    YAW_ANGLE,
    ControlInput,
    SolverSettings,
    TruthModel,
)
from truthsim.vehicle import GRAVITY

if TYPE_CHECKING:
    from truthsim.vehicle import VehicleParameters

# state layout: index -> meaning
SIDESLIP, YAW_RATE, YAW, X, Y, SPEED = range(6)
# the discrete truth appends its two rate states
SIDESLIP_RATE, YAW_ACCELERATION = 6, 7


class LinearSingleTrack(TruthModel):
    """Continuous linear single-track truth, docs/models/observers.md equations with the nominal
    stiffness.

    State: sideslip [rad], yaw rate [rad/s], yaw angle [rad], X, Y [m], speed [m/s].
    Speed is an input of this constant-speed model: it is set to the manoeuvre's target speed
    at the start of every control interval and held over it.
    """

    name = "linear-single-track"
    description = "linear bicycle model, continuous, solve_ivp (RK45)"
    #: no real tyre is linear up to 1 g: beyond it the run is reported
    max_lateral_acceleration = 1.0 * GRAVITY
    #: the equations divide by the speed: below 1 m/s their modes (∝ 1/u) grow without
    #: bound and a braking trace would take the solver hours; the run stops there instead
    min_target_speed = 1.0
    # Tolerances: the truth's own integration error must sit far below what the observers
    # resolve (σ_gyro = 1 deg/s): rtol 1e-8 keeps it below 1e-7 rad in β. One solve_ivp call
    # per sample, as when the paper-linear numbers were published: a re-targeted solver
    # changes them by up to 2e-6 relative (its steps differ), and this model costs little.
    solver = SolverSettings(method="RK45", rtol=1e-8, atol=1e-10, restart_each_sample=True)

    def __init__(self, vehicle: SingleTrackParameters) -> None:
        self.vehicle = vehicle

    @classmethod
    def from_vehicle(
        cls, vehicle: VehicleParameters, road_friction: float = 1.0
    ) -> LinearSingleTrack:
        """The model with the vehicle's single-track data and nominal axle stiffness, on the
        tyre data's road only (:meth:`~truthsim.models.base.TruthModel.check_road_friction`)."""
        cls.check_road_friction(road_friction)
        return cls(vehicle.single_track())

    def observer_parameters(self) -> SingleTrackParameters:
        """The model's own parameters: its nominal stiffness is the reference."""
        return self.vehicle

    def initial_state(self, speed: float) -> np.ndarray:
        return np.array([0.0, 0.0, 0.0, 0.0, 0.0, speed])

    def start_interval(self, state: np.ndarray, control: ControlInput) -> np.ndarray:
        held = state.copy()
        held[SPEED] = control.target_speed
        return held

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        beta, r, yaw, speed = state[SIDESLIP], state[YAW_RATE], state[YAW], state[SPEED]
        v = self.vehicle
        beta_dot, r_dot = single_track_derivatives(
            beta, r, control.steer_angle, speed,
            v.cornering_stiffness_front, v.cornering_stiffness_rear, v,
        )  # fmt: skip
        course = yaw + beta
        return np.array([beta_dot, r_dot, r, speed * np.cos(course), speed * np.sin(course), 0.0])

    def pose(self, time: float, state: np.ndarray) -> VehiclePose:
        return VehiclePose(
            time=time,
            x=float(state[X]),
            y=float(state[Y]),
            yaw=float(state[YAW]),
            speed=float(state[SPEED]),
            yaw_rate=float(state[YAW_RATE]),
            sideslip=float(state[SIDESLIP]),
        )

    def truth(
        self,
        time: np.ndarray,
        states: np.ndarray,
        steer_angle: np.ndarray,
        target_speed: np.ndarray,
    ) -> pd.DataFrame:
        v = self.vehicle
        beta, r, speed = states[:, SIDESLIP], states[:, YAW_RATE], states[:, SPEED]
        beta_dot, r_dot = self._rates(states, steer_angle)
        n = time.size
        return pd.DataFrame(
            {
                signal_names.TIME: time,
                signal_names.SIDESLIP: beta,
                signal_names.YAW_RATE: r,
                # a_y = v̇_y + u r with v_y = u β at constant u (docs/models/observers.md, h2)
                signal_names.LATERAL_ACCELERATION: speed * (beta_dot + r),
                signal_names.SIDESLIP_RATE: beta_dot,
                signal_names.YAW_ACCELERATION: r_dot,
                signal_names.STEER_ANGLE: steer_angle,
                signal_names.SPEED: speed,
                signal_names.CORNERING_STIFFNESS_FRONT: np.full(n, v.cornering_stiffness_front),
                signal_names.CORNERING_STIFFNESS_REAR: np.full(n, v.cornering_stiffness_rear),
                POSITION_X: states[:, X],
                POSITION_Y: states[:, Y],
                YAW_ANGLE: states[:, YAW],
            }
        )

    def _rates(self, states: np.ndarray, steer_angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """β̇ and ṙ at each sample with the input held from that sample (right-continuous)."""
        v = self.vehicle
        return single_track_derivatives(
            states[:, SIDESLIP], states[:, YAW_RATE], steer_angle, states[:, SPEED],
            v.cornering_stiffness_front, v.cornering_stiffness_rear, v,
        )  # fmt: skip


class DiscreteLinearSingleTrack(LinearSingleTrack):
    """The observer's own Euler-discretised model as truth (docs/models/observers.md and
    docs/results/paper.md).

    The paper's augmented discrete model, with the true stiffness and the noisy steer::

        β_{k+1} = β_k + Δt β̇_k            r_{k+1} = r_k + Δt ṙ_k
        β̇_{k+1} = f3(β_k, r_k, δ_k)       ṙ_{k+1} = f4(β_k, r_k, δ_k)

    so the sideslip-rate and yaw-acceleration columns are the model's rate states, and
    a_y = u (β̇_k + r_k) exactly as the observer's h2. Position uses the same Euler step.
    State: the continuous model's six plus β̇ and ṙ.
    """

    name = "linear-single-track-discrete"
    description = "the observer's own Euler-discretised bicycle model (the paper's reference)"
    discrete = True

    def initial_state(self, speed: float) -> np.ndarray:
        return np.concatenate([super().initial_state(speed), [0.0, 0.0]])

    def advance(self, state: np.ndarray, control: ControlInput, step: float) -> np.ndarray:
        beta, r, yaw, speed = state[SIDESLIP], state[YAW_RATE], state[YAW], state[SPEED]
        beta_dot, r_dot = state[SIDESLIP_RATE], state[YAW_ACCELERATION]
        v = self.vehicle
        next_beta_dot, next_r_dot = single_track_derivatives(
            beta, r, control.steer_angle, speed,
            v.cornering_stiffness_front, v.cornering_stiffness_rear, v,
        )  # fmt: skip
        course = yaw + beta
        return np.array(
            [
                beta + step * beta_dot,
                r + step * r_dot,
                yaw + step * r,
                state[X] + step * speed * np.cos(course),
                state[Y] + step * speed * np.sin(course),
                speed,
                next_beta_dot,
                next_r_dot,
            ]
        )

    def _rates(self, states: np.ndarray, steer_angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return states[:, SIDESLIP_RATE], states[:, YAW_ACCELERATION]
