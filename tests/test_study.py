"""Regime studies (truthsim.study): design, validation, run store, consistency, breakdown
point and steering amplitude — the parts that need no long simulation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from observers.base import ObserverRun
from truthsim.errors import ConfigError
from truthsim.models.registry import make_truth_model
from truthsim.study.analysis import binned, breakdown_point, breakdown_with_interval
from truthsim.study.design import Range, design_points, load_study, study_from_mapping
from truthsim.study.monte_carlo_consistency import chi2_interval, monte_carlo_consistency
from truthsim.study.run import PointResult
from truthsim.study.steering import steering_for_lateral_acceleration
from truthsim.study.store import RunStore
from truthsim.vehicle import GRAVITY, load_vehicle


def mapping(**changes):
    data = {
        "truth": "linear-single-track",
        "vehicle": "paper-sedan",
        "maneuver": {"type": "step-steer", "duration_s": 3},
        "observers": ["adaptive-ekf", "fixed-ekf"],
        "seeds": 2,
        "factors": {"speed_kph": [50, 80], "steering_wheel_angle_deg": [10, 20, 30]},
    }
    data.update(changes)
    return data


def test_grid_is_the_full_factorial_in_file_order():
    study = study_from_mapping(mapping(), "s.yaml")
    points = study.points()
    assert len(points) == 6
    assert [p.value("speed_kph") for p in points] == [50, 50, 50, 80, 80, 80]
    assert [p.value("steering_wheel_angle_deg") for p in points[:3]] == [10, 20, 30]
    assert all(p.value("maneuver") == "step-steer" for p in points)
    assert study.seeds == (1, 2)
    assert [p.label for p in points[:2]] == ["p0000", "p0001"]


def test_latin_hypercube_uses_each_stratum_once_and_is_reproducible():
    factors = {"speed_kph": Range(40.0, 120.0), "road_friction": (1.0, 0.6, 0.35)}
    design = study_from_mapping(
        mapping(
            truth="two-track-7dof",
            factors={"speed_kph": {"min": 40, "max": 120}, "road_friction": [1.0, 0.6, 0.35]},
            design={"type": "latin-hypercube", "points": 30, "seed": 7},
        )
    ).design
    points = design_points({"maneuver": ("step-steer",), **factors}, design)
    again = design_points({"maneuver": ("step-steer",), **factors}, design)
    assert [p.key for p in points] == [p.key for p in again]
    speeds = np.array([p.value("speed_kph") for p in points])
    strata = np.floor((speeds - 40.0) / 80.0 * 30).astype(int)
    assert sorted(strata) == list(range(30))  # one point in each of the 30 strata
    frictions = [p.value("road_friction") for p in points]
    assert {frictions.count(v) for v in (1.0, 0.6, 0.35)} == {10}  # 30 strata over 3 levels
    other = design_points(
        {"maneuver": ("step-steer",), **factors}, type(design)(design.kind, 30, 8)
    )
    assert [p.key for p in other] != [p.key for p in points]


def test_a_point_drawn_twice_is_run_once():
    data = mapping(
        factors={"speed_kph": [40, 80], "steering_wheel_angle_deg": [10, 30]},
        design={"type": "latin-hypercube", "points": 8, "seed": 1},
    )
    points = study_from_mapping(data).points()
    assert len({p.key for p in points}) == len(points) <= 4
    assert [p.index for p in points] == list(range(len(points)))


def test_random_design_is_reproducible_for_its_seed():
    data = mapping(
        factors={"speed_kph": {"min": 40, "max": 120}, "steering_wheel_angle_deg": [10, 30]},
        design={"type": "random", "points": 12, "seed": 3},
    )
    first = study_from_mapping(data).points()
    second = study_from_mapping(data).points()
    assert [p.key for p in first] == [p.key for p in second]
    speeds = [p.value("speed_kph") for p in first]
    assert len(first) == 12 and all(40 <= s <= 120 for s in speeds) and len(set(speeds)) == 12


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"factors": {"sped_kph": [40]}}, "unknown factor 'sped_kph' (did you mean 'speed_kph'?)"),
        ({"factors": {"speed_kph": {"min": 40, "max": 80}}}, "design grid: factor speed_kph"),
        (
            {"factors": {"steering_wheel_angle_deg": [10],
                         "target_lateral_acceleration_mu_g": [0.5]}},
            "both set the steering amplitude",
        ),
        ({"factors": {"road_friction": [0.0]}}, "factors.road_friction[0] = 0.0: expected a"),
        ({"factors": {"speed_kph": [40, 40]}}, "levels must be distinct"),
        ({"design": {"type": "latin_hypercube", "points": 5}}, "(did you mean 'latin-hypercube'?)"),
        ({"design": {"type": "random", "points": 0}}, "design.points = 0"),
        ({"seeds": 0}, "seeds = 0"),
        ({"observers": []}, "observers: expected a non-empty list"),
        ({"truth": "two-track"}, "unknown truth model"),
        ({"report": {"mismatch": {"rows": "speed", "columns": "road_friction"}}},
         "report.mismatch.rows = 'speed'"),
        ({"maneuvers": {"a": {"type": "step-steer"}}}, "exactly one of 'maneuver'"),
        ({"factorz": {}}, "unknown key 'factorz' in the study (did you mean 'factors'?)"),
    ],
)  # fmt: skip
def test_study_file_errors_name_the_field(changes, message):
    with pytest.raises(ConfigError) as error:
        study_from_mapping(mapping(**changes), "s.yaml")
    assert message in str(error.value)


def test_named_maneuvers_need_the_maneuver_factor():
    data = mapping(maneuvers={"step": {"type": "step-steer"}, "sine": {"type": "sine-passing"}})
    del data["maneuver"]
    with pytest.raises(ConfigError, match="no factor 'maneuver'"):
        study_from_mapping(data)
    data["factors"] = {**data["factors"], "maneuver": ["step", "sinus"]}
    with pytest.raises(ConfigError, match="'sinus': not one of the study's maneuvers"):
        study_from_mapping(data)


def test_fingerprint_follows_what_sets_the_numbers():
    base = study_from_mapping(mapping())
    assert study_from_mapping(mapping(description="other words")).fingerprint() == (
        base.fingerprint()
    )
    assert study_from_mapping(mapping(seeds=3)).fingerprint() != base.fingerprint()
    changed = mapping(factors={"speed_kph": [50, 81], "steering_wheel_angle_deg": [10, 20, 30]})
    assert study_from_mapping(changed).fingerprint() != base.fingerprint()


def test_the_builtin_regimes_study_loads():
    study = load_study("regimes")
    assert len(study.points()) == 2 * 5 * 10 * 3
    assert study.seeds == (1, 2, 3, 4, 5)
    assert [o.label for o in study.observers] == [
        "adaptive-ekf", "fixed-ekf", "dugoff-ekf", "adaptive-ekf-zoh", "track-ekf"
    ]  # fmt: skip


def _result(index: int, key: str) -> PointResult:
    rows = [{"study": "s", "point": f"p{index:04d}", "observer": "o", "seed": 1,
             "status": "ok", "beta_rmse_deg": 0.1 * index, "missing": math.nan}]  # fmt: skip
    return PointResult(index, key, rows, [], {"o": np.arange(8.0).reshape(4, 2)}, 0.5)


def test_run_store_keeps_points_and_refuses_another_study(tmp_path: Path):
    path = tmp_path / "runs.sqlite"
    store = RunStore.open(path, "s", "abc", restart=False)
    store.add(_result(0, "k0"))
    store.add(_result(1, "k1"))
    store.close()
    store = RunStore.open(path, "s", "abc", restart=False)
    assert store.done() == {"k0", "k1"}
    stored = store.results()
    assert stored["k1"].rows[0]["beta_rmse_deg"] == pytest.approx(0.1)
    assert math.isnan(stored["k1"].rows[0]["missing"])
    np.testing.assert_array_equal(stored["k0"].series["o"], np.arange(8.0).reshape(4, 2))
    with pytest.raises(Exception, match="UNIQUE"):  # a point is never stored twice
        store.add(_result(1, "k1"))
    store.close()
    with pytest.raises(ConfigError, match="holds 2 finished points .* pass --restart"):
        RunStore.open(path, "s", "other", restart=False)
    store = RunStore.open(path, "s", "other", restart=True)
    assert store.done() == set()
    store.close()


def _synthetic_runs(scale: float, runs: int = 40, steps: int = 300, seed: int = 0):
    """Runs whose errors are drawn from N(0, P) and reported with covariance scale × P."""
    rng = np.random.default_rng(seed)
    covariance = np.diag([0.01, 0.04])
    time = np.arange(steps) * 0.01
    made, truths = [], []
    for _ in range(runs):
        truth = rng.normal(size=(steps, 2))
        error = rng.multivariate_normal(np.zeros(2), covariance, size=steps)
        innovation = rng.normal(size=(steps, 2))
        made.append(
            ObserverRun(
                "synthetic", ("sideslip [rad]", "yaw_rate [rad/s]"), time, truth + error,
                np.broadcast_to(scale * covariance, (steps, 2, 2)).copy(), innovation,
                np.broadcast_to(scale * np.eye(2), (steps, 2, 2)).copy(),
                np.ones(steps, bool), 1e-6,
            )
        )  # fmt: skip
        truths.append({"sideslip [rad]": truth[:, 0], "yaw_rate [rad/s]": truth[:, 1]})
    return made, truths


def test_anees_of_a_consistent_filter_is_inside_its_interval_and_not_when_overconfident():
    runs, truths = _synthetic_runs(1.0)
    result = monte_carlo_consistency(runs, truths, adaptation_window=0.0)
    summary = result.summaries()
    assert summary["nees_states"] == 2 and summary["consistency_runs"] == 40
    low, high = chi2_interval(np.array([40]), 2)
    assert summary["anees_lower"] == pytest.approx(low[0]) and low[0] < 2.0 < high[0]
    assert summary["anees"] == pytest.approx(2.0, rel=0.03)  # E[ANEES] = n_x
    assert summary["anees_pass"] == 1.0 and summary["anis_pass"] == 1.0
    assert summary["anees_vehicle"] == summary["anees"]  # the two states are β and r
    assert 0.90 < summary["anees_inside_share"] < 0.99
    runs, truths = _synthetic_runs(0.5)  # covariance half of the true one: ANEES about 4
    summary = monte_carlo_consistency(runs, truths, adaptation_window=0.0).summaries()
    assert summary["anees"] == pytest.approx(4.0, rel=0.05)
    assert summary["anees_pass"] == 0.0 and summary["anis_pass"] == 0.0


def test_breakdown_point_interpolates_between_bins():
    x = np.repeat(np.arange(1, 11) / 10.0, 5)
    y = np.repeat(np.array([0.1, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]), 5)
    assert breakdown_point(x, y, 0.5) == pytest.approx(0.55)
    assert breakdown_point(x, y, 5.0) != breakdown_point(x, y, 5.0)  # NaN: never reached
    table = binned(x, y)
    assert list(table["runs"]) == [5] * 10
    noisy = y + np.random.default_rng(1).normal(0.0, 0.02, y.size)
    result = breakdown_with_interval(x, noisy, 0.5, samples=300)
    assert result.lower <= 0.55 <= result.upper and result.upper - result.lower < 0.1
    assert result.reached_share == 1.0


def test_steering_amplitude_matches_the_linear_steady_state_gain():
    vehicle = load_vehicle("paper-sedan")
    truth = make_truth_model("linear-single-track", vehicle)
    speed, lateral = 80 / 3.6, 4.0
    p = truth.observer_parameters()
    understeer = (
        p.mass
        / p.wheelbase
        * (
            p.cg_to_rear_axle / p.cornering_stiffness_front
            - p.cg_to_front_axle / p.cornering_stiffness_rear
        )
    )
    expected = vehicle.steering_ratio * (p.wheelbase * lateral / speed**2 + understeer * lateral)
    amplitude = steering_for_lateral_acceleration(truth, vehicle.steering_ratio, speed, lateral)
    assert amplitude.steering_wheel_angle == pytest.approx(expected, rel=1e-12)
    assert amplitude.reachable


def test_steering_amplitude_on_magic_formula_tyres_saturates_at_the_peak():
    vehicle = load_vehicle("paper-sedan")
    truth = make_truth_model("two-track-7dof", vehicle)
    speed = 80 / 3.6
    small = steering_for_lateral_acceleration(truth, vehicle.steering_ratio, speed, 0.5)
    linear = steering_for_lateral_acceleration(
        make_truth_model("linear-single-track", vehicle.with_cornering_stiffness(
            *truth.static_cornering_stiffness())),
        vehicle.steering_ratio, speed, 0.5,
    )  # fmt: skip
    assert small.steering_wheel_angle == pytest.approx(linear.steering_wheel_angle, rel=0.01)
    low_grip = make_truth_model("two-track-7dof", vehicle, road_friction=0.35)
    beyond = steering_for_lateral_acceleration(
        low_grip, vehicle.steering_ratio, speed, 0.5 * GRAVITY
    )
    assert not beyond.reachable
    # the angle never falls with the target (the oversteering dip at the limit is held) and
    # grows in proportion beyond the steady-state limit
    targets = [0.5, 0.9, 1.0, 1.05, 1.2, 1.4]
    angles = [
        steering_for_lateral_acceleration(
            truth, vehicle.steering_ratio, speed, t * GRAVITY
        ).steering_wheel_angle
        for t in targets
    ]
    assert all(later > earlier for earlier, later in zip(angles, angles[1:], strict=False))
    assert angles[5] / angles[4] == pytest.approx(1.4 / 1.2, rel=1e-9)
