"""Each model written once (issue 15): the 7-DOF right-hand side and the Magic Formula are one
set of functions that numpy and numba both run, so the second copy that used to check each
is replaced by independent references: values stored from the former two copies at fixed
inputs, closed forms (Σ F_z = M g, the Magic Formula's peak D and its slope B C D = Kyα at
the origin), and central differences. Also the one road-friction contract."""

from __future__ import annotations

import ast
import math

import numpy as np
import pytest

from observers.kernels import compiled
from truthsim.errors import ConfigError
from truthsim.models.base import ControlInput, checked_road_friction
from truthsim.models.registry import get_truth_model
from truthsim.models.two_track import TwoTrackModel
from truthsim.vehicle import GRAVITY, load_vehicle
from tyres import PAPER_FRONT_TYRE_FILE, LinearTyre, MagicFormulaTyre
from tyres.magic_formula_kernel import coefficient_record, magic_formula_forces

VEHICLE = load_vehicle("paper-sedan")
MODELS = {
    "default": {},
    "ackermann_resist": dict(
        ackermann_fraction=0.5, rolling_resistance_coefficient=0.012, drag_area=0.7,
        brake_by_load=True,
    ),
    "mu05": dict(road_friction=0.5),
}  # fmt: skip

# Stored from the two former copies (numpy and compiled, before issue 15 made them one),
# paper front tyre, and paper-sedan with the MODELS options.
#: (mirrored, (F_z [N], α [rad], κ [-], γ [rad]), (F_x, F_y) numpy [N], (F_x, F_y) compiled [N])
MAGIC_FORMULA_STORED = (
    (
        False,
        (4000.0, 0.05, 0.02, 0.0),
        (1281.922123748683, -3394.6025754607795),
        (1281.922123748683, -3394.6025754607795),
    ),
    (
        False,
        (2500.0, -0.12, -0.08, 0.01),
        (-1670.980606551633, 2461.5899985378564),
        (-1670.980606551633, 2461.5899985378564),
    ),
    (
        False,
        (6000.0, 0.3, 0.15, -0.02),
        (2669.9648065687834, -5102.356899521209),
        (2669.9648065687834, -5102.356899521209),
    ),
    (False, (-10.0, 0.1, 0.1, 0.0), (0.0, 0.0), (0.0, 0.0)),
    (False, (3000.0, 0.0, 0.0, 0.0), (0.0, 0.0), (0.0, 0.0)),
    (
        True,
        (4000.0, 0.05, 0.02, 0.0),
        (1385.7498725706173, -3419.298174604927),
        (1385.7498725706173, -3419.298174604927),
    ),
    (
        True,
        (2500.0, -0.12, -0.08, 0.01),
        (-1583.0673911667966, 2653.190547403656),
        (-1583.0673911667966, 2653.190547403656),
    ),
    (
        True,
        (6000.0, 0.3, 0.15, -0.02),
        (2754.4408672820873, -5127.644570047595),
        (2754.4408672820873, -5127.644570047595),
    ),
    (True, (-10.0, 0.1, 0.1, 0.0), (0.0, -0.0), (0.0, -0.0)),
    (True, (3000.0, 0.0, 0.0, 0.0), (0.0, -0.0), (0.0, -0.0)),
)
#: (model options key, state (13,), steer [rad], target [m/s], δ_FL − δ_FR [rad],
#:  dx/dt compiled, dx/dt numpy)
RIGHT_HAND_SIDE_STORED = (
    (
        "default",
        [
            22.0,
            0.4,
            0.2,
            67.33333333333333,
            67.33333333333333,
            67.33333333333333,
            67.33333333333333,
            0.0,
            0.0,
            0.0,
            0.5,
            -1.0,
            3.0,
        ],
        0.03,
        22.0,
        0.0,
        [
            1.748448624988529,
            -5.613532015152471,
            0.8160034331798511,
            -202.96202026098547,
            -87.2759187627925,
            61.77209431205571,
            193.9749578597866,
            22.0,
            0.4,
            0.2,
            -0.06291279098906732,
            533.6897249977058,
            -842.706403030494,
        ],
        [
            1.748448624988529,
            -5.613532015152471,
            0.8160034331798511,
            -202.96202026098547,
            -87.2759187627925,
            61.772094312055664,
            193.97495785978654,
            22.0,
            0.4,
            0.2,
            -0.06291279098906744,
            533.6897249977058,
            -842.706403030494,
        ],
    ),
    (
        "default",
        [
            22.0,
            -0.8,
            -0.35,
            64.66666666666666,
            64.66666666666666,
            64.66666666666666,
            64.66666666666666,
            0.0,
            0.0,
            0.3,
            0.5,
            2.0,
            -6.0,
        ],
        -0.05,
        18.0,
        0.004,
        [
            -6.268681602180126,
            11.33897252364983,
            0.8395919501310002,
            1048.9311510120863,
            83.90810235417719,
            444.95938022077206,
            -248.90528493605746,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1709.7363204360252,
            1927.7945047299659,
        ],
        [
            -6.268681602180126,
            11.33897252364983,
            0.8395919501310002,
            1048.9311510120863,
            83.90810235417719,
            444.95938022077206,
            -248.90528493605746,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1709.7363204360252,
            1927.7945047299659,
        ],
    ),
    (
        "default",
        [
            22.0,
            0.0,
            0.0,
            53.33333333333333,
            53.33333333333333,
            53.33333333333333,
            53.33333333333333,
            0.0,
            0.0,
            0.6,
            0.5,
            -9.0,
            0.0,
        ],
        0.0,
        10.0,
        0.0,
        [
            -11.408677872493607,
            0.0,
            0.0,
            1454.1913480159874,
            1454.1913480159874,
            131.58331395127001,
            131.58331395127001,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            -481.7355744987214,
            0.0,
        ],
        [
            -11.408677872493607,
            0.0,
            0.0,
            1454.1913480159874,
            1454.1913480159874,
            131.58331395127001,
            131.58331395127001,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            -481.7355744987214,
            0.0,
        ],
    ),
    (
        "ackermann_resist",
        [
            22.0,
            0.4,
            0.2,
            67.29527506521696,
            67.29527506521696,
            67.44900365289172,
            67.44900365289172,
            0.0,
            0.0,
            0.0,
            0.5,
            -1.0,
            3.0,
        ],
        0.03,
        22.0,
        0.0,
        [
            1.7288953906308495,
            -5.618594165874312,
            0.8259216260508496,
            -203.70645571864588,
            -86.3026294411444,
            73.93303462566637,
            187.69474757803638,
            22.0,
            0.4,
            0.2,
            -0.06291279098906732,
            529.7790781261699,
            -843.7188331748624,
        ],
        [
            1.7288953906308495,
            -5.618594165874312,
            0.8259216260508496,
            -203.70645571864588,
            -86.3026294411444,
            73.93303462566634,
            187.69474757803633,
            22.0,
            0.4,
            0.2,
            -0.06291279098906744,
            529.7790781261699,
            -843.7188331748624,
        ],
    ),
    (
        "ackermann_resist",
        [
            22.0,
            -0.8,
            -0.35,
            64.6301156566935,
            64.6301156566935,
            64.77775598347026,
            64.77775598347026,
            0.0,
            0.0,
            0.3,
            0.5,
            2.0,
            -6.0,
        ],
        -0.05,
        18.0,
        0.004,
        [
            -6.305216156228382,
            11.369011739615733,
            0.850086982820471,
            672.0558601125366,
            20.09366516582748,
            539.5530341315751,
            20.552779429671066,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1717.0432312456765,
            1933.8023479231467,
        ],
        [
            -6.305216156228382,
            11.369011739615733,
            0.850086982820471,
            672.0558601125366,
            20.09366516582748,
            539.5530341315751,
            20.552779429671066,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1717.0432312456765,
            1933.8023479231467,
        ],
    ),
    (
        "ackermann_resist",
        [
            22.0,
            0.0,
            0.0,
            53.30318817046888,
            53.30318817046888,
            53.42495338842909,
            53.42495338842909,
            0.0,
            0.0,
            0.6,
            0.5,
            -9.0,
            0.0,
        ],
        0.0,
        10.0,
        0.0,
        [
            -11.553993905433728,
            0.0,
            0.0,
            1078.284460735144,
            1078.284460735144,
            454.6874928487235,
            454.6874928487235,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            -510.79878108674563,
            0.0,
        ],
        [
            -11.553993905433728,
            0.0,
            0.0,
            1078.284460735144,
            1078.284460735144,
            454.6874928487235,
            454.6874928487235,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            -510.79878108674563,
            0.0,
        ],
    ),
    (
        "mu05",
        [
            22.0,
            0.4,
            0.2,
            67.33333333333333,
            67.33333333333333,
            67.33333333333333,
            67.33333333333333,
            0.0,
            0.0,
            0.0,
            0.5,
            -1.0,
            3.0,
        ],
        0.03,
        22.0,
        0.0,
        [
            1.6669721349479432,
            -5.542626649400664,
            0.7889015913949137,
            -190.6409493861008,
            -86.91030257889184,
            76.38945545279194,
            194.3570755850649,
            22.0,
            0.4,
            0.2,
            -0.06291279098906732,
            517.3944269895885,
            -828.5253298801327,
        ],
        [
            1.6669721349479432,
            -5.542626649400664,
            0.7889015913949137,
            -190.6409493861008,
            -86.91030257889184,
            76.38945545279189,
            194.35707558506488,
            22.0,
            0.4,
            0.2,
            -0.06291279098906744,
            517.3944269895885,
            -828.5253298801327,
        ],
    ),
    (
        "mu05",
        [
            22.0,
            -0.8,
            -0.35,
            64.66666666666666,
            64.66666666666666,
            64.66666666666666,
            64.66666666666666,
            0.0,
            0.0,
            0.3,
            0.5,
            2.0,
            -6.0,
        ],
        -0.05,
        18.0,
        0.004,
        [
            -4.354421509452443,
            10.68383567198935,
            0.3598424039886784,
            712.0781610536465,
            77.71820185275213,
            148.51185951714174,
            -267.71062762587826,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1326.8843018904886,
            1796.76713439787,
        ],
        [
            -4.354421509452443,
            10.68383567198935,
            0.3598424039886784,
            712.0781610536465,
            77.71820185275213,
            148.51185951714174,
            -267.71062762587826,
            21.253818926092404,
            5.737175355248985,
            -0.35,
            -1.2498673712449717,
            -1326.8843018904886,
            1796.76713439787,
        ],
    ),
    (
        "mu05",
        [
            22.0,
            0.0,
            0.0,
            53.33333333333333,
            53.33333333333333,
            53.33333333333333,
            53.33333333333333,
            0.0,
            0.0,
            0.6,
            0.5,
            -9.0,
            0.0,
        ],
        0.0,
        10.0,
        0.0,
        [
            -5.0980483240623,
            0.0,
            0.0,
            649.240017438086,
            649.240017438086,
            -196.29257204483017,
            -196.29257204483017,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            780.39033518754,
            0.0,
        ],
        [
            -5.098048324062301,
            0.0,
            0.0,
            649.240017438086,
            649.240017438086,
            -196.29257204483005,
            -196.29257204483005,
            18.15738352801292,
            12.422134414690778,
            0.0,
            -1.2499999999999272,
            780.3903351875398,
            0.0,
        ],
    ),
)


@pytest.mark.parametrize(("mirrored", "inputs", "numpy_forces", "compiled_forces"),
                         MAGIC_FORMULA_STORED)  # fmt: skip
def test_magic_formula_forces_are_the_stored_values(
    mirrored, inputs, numpy_forces, compiled_forces
):
    tyre = MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE, mirrored=mirrored)
    fx, fy = tyre.forces(*inputs)
    assert (float(fx), float(fy)) == pytest.approx(numpy_forces, rel=1e-12, abs=1e-9)
    record = coefficient_record(tyre)[0]
    assert magic_formula_forces(record, *inputs) == pytest.approx(
        compiled_forces, rel=1e-12, abs=1e-9
    )


@pytest.mark.parametrize(
    ("model", "state", "steer", "target", "difference", "compiled_rates", "numpy_rates"),
    RIGHT_HAND_SIDE_STORED,
)
def test_the_right_hand_side_is_the_stored_values(
    model, state, steer, target, difference, compiled_rates, numpy_rates
):
    truth = TwoTrackModel(VEHICLE, **MODELS[model])
    control = ControlInput(
        steer_angle=steer, target_speed=target, steer_angle_difference=difference
    )
    state = np.array(state)
    assert truth.kernel is not None
    np.testing.assert_allclose(truth.derivatives(0.0, state, control), compiled_rates,
                               rtol=1e-12, atol=1e-8)  # fmt: skip
    np.testing.assert_allclose(truth.reference_derivatives(0.0, state, control), numpy_rates,
                               rtol=1e-12, atol=1e-8)  # fmt: skip


def test_the_wheel_loads_always_sum_to_the_weight():
    model = TwoTrackModel(VEHICLE)
    rng = np.random.default_rng(15)
    ax, ay = rng.normal(0.0, 8.0, 500), rng.normal(0.0, 15.0, 500)  # far into wheel lift
    loads = model.vertical_loads(ax, ay)
    np.testing.assert_allclose(loads.sum(axis=-1), VEHICLE.mass * GRAVITY, rtol=1e-12)
    assert np.all(loads >= 0.0)
    assert np.any(loads == 0.0)  # some wheels lifted: the caps were exercised


def _pure_lateral_tyre() -> MagicFormulaTyre:
    return MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE, combined_slip=False)


@pytest.mark.parametrize("load", [1500.0, 4000.0, 7000.0])
def test_magic_formula_slope_at_the_origin_is_bcd_both_ways(load):
    """dFy0/dα at αy = 0 (α = −SHy) is By Cy Dy = Kyα (Pacejka 4.E25-4.E26), by a central
    difference of the numpy forces and of the compiled ones."""
    tyre = _pure_lateral_tyre()
    factors = tyre.lateral_factors(load)
    B = factors.stiffness / (factors.shape_factor * factors.peak_factor + 1e-9)
    assert float(B * factors.shape_factor * factors.peak_factor) == pytest.approx(
        factors.stiffness, rel=1e-9
    )
    step = 1e-6
    at = -float(factors.horizontal_shift)
    _, up = tyre.forces(load, at + step, 0.0)
    _, down = tyre.forces(load, at - step, 0.0)
    assert float((up - down) / (2 * step)) == pytest.approx(float(factors.stiffness), rel=1e-6)
    record = coefficient_record(tyre)[0]
    up = magic_formula_forces(record, load, at + step, 0.0, 0.0)[1]
    down = magic_formula_forces(record, load, at - step, 0.0, 0.0)[1]
    assert (up - down) / (2 * step) == pytest.approx(float(factors.stiffness), rel=1e-6)


@pytest.mark.parametrize("load", [1500.0, 4000.0, 7000.0])
def test_magic_formula_peak_is_d_both_ways(load):
    """max over α of |Fy0 − SVy| is Dy = μy Fz (4.E22), C > 1 so the sine reaches 1."""
    tyre = _pure_lateral_tyre()
    factors = tyre.lateral_factors(load)
    assert float(factors.shape_factor) > 1.0
    alpha = np.linspace(-0.5, 0.5, 200_001)
    _, fy = tyre.forces(load, alpha, 0.0)
    peak = float(np.max(np.abs(fy - factors.vertical_shift)))
    assert peak == pytest.approx(float(factors.peak_factor), rel=1e-7)
    record = coefficient_record(tyre)[0]
    best = alpha[np.argmax(np.abs(fy - factors.vertical_shift))]
    compiled_fy = magic_formula_forces(record, load, best, 0.0, 0.0)[1]
    assert abs(compiled_fy - float(factors.vertical_shift)) == pytest.approx(peak, rel=1e-12)


def test_the_monitor_slips_are_the_truths():
    """The loss-of-control monitor reads the compiled slips of the right-hand side."""
    model = TwoTrackModel(VEHICLE, ackermann_fraction=1.0)
    state = model.initial_state(20.0)
    state[1], state[2] = 0.6, 0.3
    truth = model.truth(np.zeros(1), state[None, :], np.array([0.05]), np.array([20.0]))
    from truthsim.models.two_track_kernel import axle_slip_angles

    front, rear = axle_slip_angles(0.0 + state[0], state[1], state[2], 0.05,
                                   model.kernel_parameters())  # fmt: skip
    assert front == pytest.approx(truth["slip_angle_front [rad]"].iloc[0], abs=1e-14)
    assert rear == pytest.approx(truth["slip_angle_rear [rad]"].iloc[0], abs=1e-14)


# ---------------------------------------------------------------- the road friction contract


@pytest.mark.parametrize("value", [0.35, 1, 1.0, 2.5, np.float64(0.7)])
def test_a_road_friction_is_a_finite_number_above_zero(value):
    assert checked_road_friction(value) == float(value)


@pytest.mark.parametrize(
    ("value", "expected"),
    [(0.0, "finite number > 0"), (-1.0, "> 0"), (math.inf, "finite"), (math.nan, "finite"),
     ("wet", "expected a number"), (True, "expected a number"), (None, "expected a number")],
)  # fmt: skip
def test_a_bad_road_friction_names_where_and_the_value(value, expected):
    with pytest.raises(ConfigError, match=r"^case\.road_friction = ") as error:
        checked_road_friction(value, "case.road_friction")
    assert expected in str(error.value)


def test_the_base_class_refuses_another_road_naming_the_model():
    linear = get_truth_model("linear-single-track")
    assert not linear.has_road_friction
    with pytest.raises(ConfigError, match="truth model 'linear-single-track' has no tyre"):
        linear.from_vehicle(VEHICLE, road_friction=0.5)
    assert linear.from_vehicle(VEHICLE, road_friction=1.0).name == "linear-single-track"
    get_truth_model("two-track-7dof").check_road_friction(0.5)  # declares it: no error


def test_the_tyre_says_whether_it_can_scale_its_friction():
    linear = LinearTyre(60_000.0, 80_000.0)
    assert not linear.scales_friction
    assert linear.with_friction_scaling(1.0) is linear
    with pytest.raises(ValueError, match="LinearTyre cannot scale its friction"):
        linear.with_friction_scaling(0.5)
    assert MagicFormulaTyre.scales_friction
    with pytest.raises(ConfigError, match="tyre_front = .*scales_friction"):
        TwoTrackModel(VEHICLE, tyre_front=linear, tyre_rear=linear, road_friction=0.5)


def test_the_ukf_uses_the_public_compiled_model_functions():
    import inspect

    from observers.kernels import unscented

    for name in ("adaptive_ekf_transition", "rate_state_measurement", "nothing_held",
                 "track_ekf_measurement", "track_ekf_held", "compiled_model_function"):  # fmt: skip
        assert callable(getattr(compiled, name))
    tree = ast.parse(inspect.getsource(unscented))
    modules = {alias.asname or alias.name for node in ast.walk(tree)
               if isinstance(node, ast.ImportFrom) for alias in node.names}  # fmt: skip
    # nothing private of another module: no "from m import _name", no "module._name"
    imported_private = [alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                        for alias in node.names if alias.name.startswith("_")]  # fmt: skip
    private_attributes = [
        ast.unparse(node) for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and node.attr.startswith("_")
        and isinstance(node.value, ast.Name) and node.value.id in modules
    ]  # fmt: skip
    assert imported_private == [] and private_attributes == []
