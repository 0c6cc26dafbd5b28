"""Robot and ball specs: documented defaults, and invalid values rejected with a clear one-line message."""

from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from runtime.world import BallSpec, Field, RobotId, RobotSpec, SimWorld, SpecError, format_validation_error


def test_defaults_are_the_ssl_numbers() -> None:
    r = RobotSpec()
    assert r.radius == 0.09 and r.mass == 2.5 and r.max_speed == 3.0
    assert 3.0 <= r.max_accel <= 6.0 and r.max_angular_speed == 20.0 and r.max_angular_accel == 50.0
    assert r.max_kick_speed == 6.5 and 3.0 <= r.max_chip_speed <= 5.0
    assert r.center_to_dribbler < r.radius and 0.1 < 2 * r.front_half_width < 0.12
    b = BallSpec()
    assert b.radius == 0.0215 and b.mass == 0.046 and b.sliding_decel > b.rolling_decel
    assert 0.35 <= b.rolling_decel <= 0.7 and b.switch_ratio == 0.7
    for model in (RobotSpec, BallSpec):
        for name, info in model.model_fields.items():
            assert info.description, f"{model.__name__}.{name} is undocumented"


@pytest.mark.parametrize(
    ("model", "values", "field", "words"),
    [
        (RobotSpec, {"mass": -2.5}, "mass", "> 0"),
        (RobotSpec, {"mass": 0.0}, "mass", "> 0"),
        (RobotSpec, {"mass": math.nan}, "mass", "finite"),
        (RobotSpec, {"max_accel": math.inf}, "max_accel", "finite"),
        (RobotSpec, {"radius": -0.09}, "radius", "> 0"),
        (RobotSpec, {"restitution": 1.5}, "restitution", "<= 1"),
        (RobotSpec, {"massa": 2.0}, "massa", "unknown field"),
        (RobotSpec, {"center_to_dribbler": 0.1}, "center_to_dribbler", "smaller than radius"),
        (BallSpec, {"mass": -0.046}, "mass", "> 0"),
        (BallSpec, {"rolling_decel": math.nan}, "rolling_decel", "finite"),
        (BallSpec, {"switch_ratio": 1.0}, "switch_ratio", "< 1"),
    ],
)
def test_invalid_specs_are_rejected_with_a_clear_message(model, values, field, words) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValidationError) as info:
        model(**values)
    line = format_validation_error(info.value)
    assert "\n" not in line
    assert line.startswith(f"invalid {model.__name__}: ")
    assert field in line and words in line
    with pytest.raises(SpecError, match=field):
        model.build(**values)


def test_message_names_every_bad_field() -> None:
    with pytest.raises(SpecError) as info:
        RobotSpec.build(mass=-1, max_speed=math.nan)
    assert "mass" in str(info.value) and "max_speed" in str(info.value)


def test_specs_are_immutable() -> None:
    with pytest.raises(ValidationError):
        RobotSpec().mass = 3.0  # type: ignore[misc]


def test_world_uses_per_robot_specs() -> None:
    heavy = RobotSpec(mass=4.0, max_speed=2.0)
    b0, y0 = RobotId("blue", 0), RobotId("yellow", 0)
    w = SimWorld(Field.division("B"), {b0: (0, 0, 0), y0: (1, 1, 0)}, robot_specs={y0: heavy})
    assert w.robot_specs[b0] == RobotSpec() and w.robot_specs[y0] is heavy
    with pytest.raises(ValueError, match="yellow5"):
        SimWorld(Field.division("B"), {b0: (0, 0, 0)}, robot_specs={RobotId("yellow", 5): heavy})
