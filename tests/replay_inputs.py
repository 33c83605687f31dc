"""Test helper: replay inputs of a car driving straight at a constant speed, for the
residual-model tests that feed their own synthetic residuals (truthsim/twin/residual_models.py)."""

from __future__ import annotations

import numpy as np

from truthsim.twin.replay import ReplayInputs


def constant_speed_inputs(time: np.ndarray, speed: float) -> ReplayInputs:
    """ReplayInputs on ``time`` [s] at ``speed`` [m/s], every other signal zero."""
    zeros = np.zeros(time.size)
    return ReplayInputs(
        time=time, steer_angle=zeros, steer_angle_difference=zeros,
        speed=np.full(time.size, speed), speed_rate=zeros, yaw_rate=zeros,
        lateral_acceleration=zeros, sideslip=None, source="synthetic",
    )  # fmt: skip
