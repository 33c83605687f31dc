"""The compiled right-hand side (truthsim.models.two_track_kernel, tyres.magic_formula_kernel)
against the numpy run of the same equations (truthsim.models.two_track_equations,
tyres.magic_formula_equations): the same numbers to 1e-12 at random states and controls,
including standstill, low speed, wheel lift and large slip (numba and numpy may differ in the
last bit of a transcendental function). The independent references are in
tests/test_written_once.py."""

from __future__ import annotations

import numpy as np
import pytest

from truthsim.models.base import ControlInput
from truthsim.models.two_track import N_STATES, TwoTrackModel
from truthsim.models.two_track_kernel import TwoTrackKernel
from truthsim.vehicle import load_vehicle
from tyres import (
    PAPER_FRONT_TYRE_FILE,
    PAPER_REAR_TYRE_FILE,
    DugoffTyre,
    LinearTyre,
    MagicFormulaTyre,
)
from tyres.magic_formula_kernel import coefficient_record, magic_formula_forces

from .test_two_track import TEST_TYRE_FILE

VEHICLE = load_vehicle("paper-sedan")
#: relative agreement asked of kernel and numpy
RELATIVE = 1e-12
#: absolute floor [N] for forces near zero: 1e-12 of it is far below any physical meaning
FORCE_FLOOR = 1.0
#: per state derivative, the size of the terms it is made of (SI units): a derivative that
#: cancels to near zero is compared to these, not to its own tiny value
RATE_FLOOR = np.array(
    [10.0, 10.0, 10.0, 1e3, 1e3, 1e3, 1e3, 10.0, 10.0, 1.0, 10.0, 1e3, 1e3]
)  # v̇_x v̇_y ṙ, ω̇ ×4 (R F_x / I_w ~ 1e3), Ẋ Ẏ ψ̇ ż, ȧ_load (a / τ ~ 1e3)


def random_states(rng: np.random.Generator, count: int) -> tuple[np.ndarray, list[ControlInput]]:
    """States across the regimes: a quarter each at standstill, below v_low (also
    reversing), normal driving, and extreme (large slip, wheel lift)."""
    states = np.zeros((count, N_STATES))
    controls = []
    for k in range(count):
        regime = k % 4
        state = states[k]
        if regime == 0:  # standstill, wheels still or creeping
            state[3:7] = rng.choice([0.0, 1.0]) * rng.uniform(-1.0, 1.0, 4)
        elif regime == 1:  # below the slip regularisation speed, either direction
            state[0] = rng.uniform(-1.0, 1.5)
            state[1] = rng.uniform(-0.5, 0.5)
            state[2] = rng.uniform(-0.5, 0.5)
            state[3:7] = state[0] / 0.3 + rng.uniform(-2.0, 2.0, 4)
        elif regime == 2:  # normal driving, moderate slip and load transfer
            state[0] = rng.uniform(5.0, 40.0)
            state[1] = rng.uniform(-1.0, 1.0)
            state[2] = rng.uniform(-0.6, 0.6)
            state[3:7] = state[0] / 0.31 * (1.0 + rng.uniform(-0.05, 0.05, 4))
            state[11] = rng.uniform(-4.0, 4.0)
            state[12] = rng.uniform(-8.0, 8.0)
        else:  # large slip (locked or spinning wheels, drifting), wheel lift
            state[0] = rng.uniform(2.0, 40.0)
            state[1] = rng.uniform(-5.0, 5.0)
            state[2] = rng.uniform(-1.5, 1.5)
            state[3:7] = state[0] / 0.31 * rng.uniform(0.0, 2.0, 4)
            state[11] = rng.uniform(-15.0, 15.0)
            state[12] = rng.choice([-1.0, 1.0]) * rng.uniform(8.0, 25.0)
        state[7:9] = rng.uniform(-200.0, 200.0, 2)
        state[9] = rng.uniform(-4.0, 4.0)
        state[10] = rng.uniform(-3.0, 3.0)
        controls.append(ControlInput(rng.uniform(-0.5, 0.5), rng.uniform(0.0, 45.0)))
    return states, controls


MODELS = {
    "paper": {},
    "resistance-drag-ackermann": {
        "rolling_resistance_coefficient": 0.012,
        "drag_area": 0.7,
        "ackermann_fraction": 0.6,
    },
    "microbus-tyre-pure-slip": {
        "tyre_front": MagicFormulaTyre.from_tir(TEST_TYRE_FILE, combined_slip=False),
        "tyre_rear": MagicFormulaTyre.from_tir(TEST_TYRE_FILE, combined_slip=False),
    },
    "mirrored-tyre-objects": {
        "tyre_front": MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE, mirrored=True),
        "tyre_rear": MagicFormulaTyre.from_tir(PAPER_REAR_TYRE_FILE, mirrored=True),
    },
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_kernel_right_hand_side_matches_numpy(name: str) -> None:
    model = TwoTrackModel(VEHICLE, **MODELS[name])
    assert model.kernel is not None
    states, controls = random_states(np.random.default_rng(6), 400)
    loads = model.vertical_loads(states[:, 11], states[:, 12])
    assert np.sum(loads == 0.0) > 20  # wheel lift is in the sample
    for state, control in zip(states, controls, strict=True):
        kernel = model.derivatives(0.0, state, control)
        reference = model.reference_derivatives(0.0, state, control)
        assert np.all(np.isfinite(reference))
        np.testing.assert_array_less(
            np.abs(kernel - reference), RELATIVE * (np.abs(reference) + RATE_FLOOR)
        )


def test_kernel_for_many_states_is_the_kernel_for_each() -> None:
    model = TwoTrackModel(VEHICLE, drag_area=0.7)
    states, controls = random_states(np.random.default_rng(7), 40)
    steer = np.array([c.steer_angle for c in controls])
    target = np.array([c.target_speed for c in controls])
    many = model.kernel.rates_many(states, steer, target)
    for k in range(len(states)):
        one = model.kernel.rates(states[k], steer[k], target[k])
        np.testing.assert_array_equal(many[k], one)


def test_other_tyre_models_use_the_numpy_right_hand_side() -> None:
    linear = LinearTyre(cornering_stiffness=80e3, slip_stiffness=100e3)
    dugoff = DugoffTyre(cornering_stiffness=80e3, slip_stiffness=100e3, friction_coefficient=1.0)
    model = TwoTrackModel(
        VEHICLE, tyre_front=MagicFormulaTyre.from_tir(TEST_TYRE_FILE), tyre_rear=dugoff
    )
    assert model.kernel is None  # one tyre that is not a Magic Formula tyre is enough

    class GripFactorTyre(MagicFormulaTyre):  # a subclass may change the forces
        def forces(self, vertical_load, slip_angle, slip_ratio, camber=0.0):
            fx, fy = super().forces(vertical_load, slip_angle, slip_ratio, camber)
            return 0.9 * fx, 0.9 * fy

    tyre = GripFactorTyre(MagicFormulaTyre.from_tir(TEST_TYRE_FILE).coefficients)
    assert TwoTrackModel(VEHICLE, tyre_front=tyre, tyre_rear=tyre).kernel is None
    with pytest.raises(TypeError, match="MagicFormulaTyre"):
        TwoTrackKernel.of(model)
    model = TwoTrackModel(VEHICLE, tyre_front=linear, tyre_rear=linear)
    state = model.initial_state(20.0)
    state[1], state[2] = 0.3, 0.2
    control = ControlInput(0.05, 20.0)
    np.testing.assert_array_equal(
        model.derivatives(0.0, state, control), model.reference_derivatives(0.0, state, control)
    )


@pytest.mark.parametrize("mirrored", [False, True])
@pytest.mark.parametrize("combined_slip", [True, False])
@pytest.mark.parametrize("path", [PAPER_FRONT_TYRE_FILE, TEST_TYRE_FILE], ids=["paper", "bus"])
def test_compiled_tyre_forces_match_magic_formula_tyre(path, combined_slip, mirrored) -> None:
    tyre = MagicFormulaTyre.from_tir(path, combined_slip=combined_slip, mirrored=mirrored)
    record = coefficient_record(tyre)[0]
    rng = np.random.default_rng(8)
    load = rng.uniform(-2e3, 15e3, 500)  # negative: wheel in the air
    slip_angle = rng.uniform(-0.6, 0.6, 500)
    slip_ratio = rng.uniform(-1.0, 1.0, 500)
    camber = rng.uniform(-0.1, 0.1, 500)
    fx_ref, fy_ref = tyre.forces(load, slip_angle, slip_ratio, camber)
    forces = [
        magic_formula_forces(record, load[i], slip_angle[i], slip_ratio[i], camber[i])
        for i in range(500)
    ]
    fx, fy = np.array(forces).T
    assert np.max(np.abs(fy_ref)) > 5e3  # well into saturation
    np.testing.assert_array_less(np.abs(fx - fx_ref), RELATIVE * (np.abs(fx_ref) + FORCE_FLOOR))
    np.testing.assert_array_less(np.abs(fy - fy_ref), RELATIVE * (np.abs(fy_ref) + FORCE_FLOOR))
    assert np.all((fx == 0.0) & (fy == 0.0) | (load > 0.0))  # no force off the ground
