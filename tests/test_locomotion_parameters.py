"""Table I as typed, validated, TOML-backed parameters."""

import pytest

from robot.locomotion import InvalidParameterError, LocomotionParameters


def test_defaults_are_table_i():
    p = LocomotionParameters()
    assert (p.reward_coefficient, p.past_discount, p.future_discount, p.transition_discount) == (1000, 0.3, 0.7, 0.8)
    assert (p.horizon_steps, p.basis_speed_discount, p.transition_time_s) == (16, 0.5, 12.0)
    assert p.speed_influence_mps is None  # C_v = v_b
    assert p.initial_speed_mps == {"biped": 0.080, "quadruped": 0.025}
    assert p.speed_limits_mps("biped") == pytest.approx((0.040, 0.120))
    assert p.speed_limits_mps("quadruped") == pytest.approx((0.0125, 0.0375))
    assert p.stability_demand == 0.5


@pytest.mark.parametrize("demand", [0.05, 0.2, 0.5, 1.0])
def test_r_makes_the_penalty_vanish_at_zero_risk_whatever_the_demand(demand):
    import math

    p = LocomotionParameters(stability_demand=demand)
    assert 1 / (1 + math.exp(p.penalty_steepness * demand)) == pytest.approx(p.penalty_at_zero_risk, rel=1e-9)
    assert LocomotionParameters().penalty_steepness == pytest.approx(27.631, abs=1e-3)  # Table I's D = 1/2


def test_toml_round_trip(tmp_path):
    p = LocomotionParameters(horizon_steps=8, speed_influence_mps=0.05,
                             initial_speed_mps={"walk": 0.1, "crawl": 0.02, "roll": 0.05})
    p.to_toml(tmp_path / "p.toml")
    assert LocomotionParameters.from_toml(tmp_path / "p.toml") == p
    LocomotionParameters().to_toml(tmp_path / "d.toml")
    assert LocomotionParameters.from_toml(tmp_path / "d.toml") == LocomotionParameters()


def test_partial_toml_keeps_the_defaults(tmp_path):
    (tmp_path / "p.toml").write_text("past_discount = 0.0\n[initial_speed_mps]\nbiped = 0.1\n")
    p = LocomotionParameters.from_toml(tmp_path / "p.toml")
    assert p.past_discount == 0.0 and p.initial_speed_mps == {"biped": 0.1} and p.horizon_steps == 16


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"past_discount": 1.5}, r"past_discount: must lie in \[0, 1\], got 1.5"),
        ({"future_discount": -0.1}, "future_discount: must lie in"),
        ({"transition_discount": float("nan")}, "transition_discount: expected a finite number"),
        ({"basis_speed_discount": 2}, "basis_speed_discount"),
        ({"horizon_steps": -1}, "horizon_steps: must lie in"),
        ({"horizon_steps": 2.5}, "horizon_steps: expected a finite integer"),
        ({"reward_coefficient": 0}, "reward_coefficient"),
        ({"speed_range": (1.2, 0.8)}, "speed_range: need 0 < low < high"),
        ({"speed_range": (1.0, 1.0)}, "the range is empty"),
        ({"speed_range": (1.2, 1.5)}, "must contain 1"),
        ({"initial_speed_mps": {"biped": -0.08}}, r"initial_speed_mps\['biped'\]"),
        ({"initial_speed_mps": {}}, "initial_speed_mps: at least one gait"),
        ({"stability_demand": 1.5}, "stability_demand"),
        ({"stability_demand": 0.0}, "stability_demand"),
        ({"penalty_at_zero_risk": 0.0}, "penalty_at_zero_risk"),
        ({"speed_step_fraction": 2.0}, "speed_step_fraction: 2.0 is wider than the speed range"),
        ({"reward_resolution": -1.0}, "reward_resolution"),
        ({"transition_time_s": "12"}, "transition_time_s: expected a finite number"),
        ({"speed_influence_mps": -0.1}, "speed_influence_mps"),
    ],
)
def test_bad_values_name_the_key(changes, message):
    with pytest.raises(InvalidParameterError, match=message):
        LocomotionParameters(**changes)


def test_bad_toml_names_the_file_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("gamma_r = 0.3\n")
    with pytest.raises(InvalidParameterError, match=r"bad\.toml: unknown keys \['gamma_r'\]"):
        LocomotionParameters.from_toml(path)
    path.write_text("past_discount = 3\n")
    with pytest.raises(InvalidParameterError, match=r"bad\.toml: past_discount"):
        LocomotionParameters.from_toml(path)
    path.write_text("past_discount = \n")
    with pytest.raises(InvalidParameterError, match=r"bad\.toml: cannot read TOML"):
        LocomotionParameters.from_toml(path)


def test_unknown_gait_is_named():
    with pytest.raises(InvalidParameterError, match="no speed for gait 'brachiation'"):
        LocomotionParameters().speed_limits_mps("brachiation")
