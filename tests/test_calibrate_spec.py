"""Spec files (issue 16): format round trip, diagnostics with file:line, scenes loading them, and the world
using every calibrated value (command delay, kick gain, held-ball distance)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from runtime.world import BallSpec, BallState, Field, RobotAction, RobotId, RobotSpec, SimWorld
from runtime.world.delay import DelayedWorld, make_world
from runtime.world.spec import (
    LoopSpec,
    SpecFileError,
    WorldSpec,
    dump_spec_text,
    load_spec_file,
    parse_spec_text,
)

B0 = RobotId("blue", 0)


def test_round_trip_exact(tmp_path: Path) -> None:
    spec = WorldSpec(
        robot=RobotSpec(max_speed=2.9, max_accel=3.1, max_decel=4.2, max_angular_accel=41.5, command_delay=0.073,
                        kick_gain=0.94, dribbler_hold_distance=0.111, possession_depth=0.02,
                        dribbler_max_accel=1234.5678901234567),
        ball=BallSpec(sliding_decel=11.8, rolling_decel=0.7, switch_ratio=0.62),
        loop=LoopSpec(vision_delay=0.012))
    text = dump_spec_text(spec, {"ball.sliding_decel": "residual 0.02 m/s, 140 samples"}, header="made by a test")
    assert "sliding_decel = 11.8  # residual 0.02 m/s, 140 samples" in text
    p = tmp_path / "field.spec"
    p.write_text(text)
    assert load_spec_file(p) == spec
    assert parse_spec_text(dump_spec_text(WorldSpec())) == WorldSpec()
    assert spec.total_delay == pytest.approx(0.085)


@pytest.mark.parametrize(("text", "where", "words"), [
    ("[bal]\nsliding_decel = 3\n", "f.spec:1:1", "did you mean `[ball]`"),
    ("[ball]\nsliding_decl = 3\n", "f.spec:2:1", "did you mean `sliding_decel`"),
    ("[robot]\ncommand_delay = 73 ms\n", "f.spec:2:17", "must be a number in SI units"),
    ("[ball]\n  rolling_decel = -0.5\n", "f.spec:2:19", "must be > 0"),
    ("[ball]\nswitch_ratio = 0.5\nswitch_ratio = 0.6\n", "f.spec:3:1", "given twice (first at line 2)"),
    ("max_speed = 2\n", "f.spec:1:1", "outside a section"),
    ("[robot]\njust words\n", "f.spec:2:1", "expected `name = number`"),
    ("format = 7\n[robot]\n", "f.spec:1:10", "unsupported spec format"),
    ("[robot]\n\n# held ball too far\ndribbler_hold_distance = 0.2\n", "f.spec:4:26", "possession box"),
])
def test_bad_files_point_at_the_line(text: str, where: str, words: str) -> None:
    with pytest.raises(SpecFileError) as e:
        parse_spec_text(text, "f.spec")
    msg = str(e.value)
    assert msg.startswith(where + ": error: "), msg
    assert words in msg


def test_every_problem_is_listed_in_line_order() -> None:
    with pytest.raises(SpecFileError) as e:
        parse_spec_text("[robot]\nmax_speed = -1\nmass = 0\n[ball]\nswitch_ratio = 2\n", "f.spec")
    assert [p[0] for p in e.value.problems] == [2, 3, 5]


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(SpecFileError, match=r"nothere.spec:1:1: error: cannot read"):
        load_spec_file(tmp_path / "nothere.spec")


def _scene(tmp_path: Path, spec_text: str) -> Path:
    (tmp_path / "field.spec").write_text(spec_text)
    (tmp_path / "pyproject.toml").write_text("")  # tmp_path is the project root: `spec` and `use` read inside it
    shutil.copy(Path(__file__).resolve().parents[1] / "tactics" / "attacker.tactic", tmp_path)
    p = tmp_path / "t.scene"
    p.write_text('use "attacker.tactic"\nscene s {\n  ball at (1 m, 0.5 m)\n  robot 0 at (-1 m, 0 m) runs attacker()\n'
                 '  opponent 1 at (2 m, 1 m)\n  spec "field.spec"\n  spec max_speed = 2 m/s\n}\n')
    return p


def test_scene_loads_its_spec_file(tmp_path: Path) -> None:
    from runtime.scene import build_scene
    from tactic_dsl.compiler import compile_paths

    p = _scene(tmp_path, "[ball]\nsliding_decel = 12\n[robot]\ncommand_delay = 0.07\nmax_decel = 4.2\n")
    res = compile_paths([str(p)])
    assert not res.diagnostics.errors
    run = build_scene(res.library.scenes["s"], res.library)
    assert isinstance(run.world, DelayedWorld)
    assert run.world.ball_spec.sliding_decel == 12
    ours, theirs = run.world.robot_specs[B0], run.world.robot_specs[RobotId("yellow", 1)]
    assert (ours.max_decel, ours.max_speed, ours.command_delay) == (4.2, 2.0, 0.07)  # inline spec on top
    assert (theirs.max_decel, theirs.max_speed) == (4.2, 3.0)
    plain = build_scene(res.library.scenes["s"], res.library, command_delay=False)
    assert not isinstance(plain.world, DelayedWorld) and plain.world.robot_specs[B0].command_delay == 0
    other = build_scene(res.library.scenes["s"], res.library, world_spec=WorldSpec())  # --spec wins
    assert other.world.ball_spec.sliding_decel == BallSpec().sliding_decel


def test_scene_with_a_bad_spec_file_is_a_diagnostic(tmp_path: Path) -> None:
    from tactic_dsl.compiler import compile_paths

    p = _scene(tmp_path, "[ball]\nsliding_decel = fast\n")
    errs = compile_paths([str(p)]).diagnostics.errors
    assert len(errs) == 1 and errs[0].code == "E050" and errs[0].span.line == 6
    assert "field.spec:2:17" in errs[0].message


def _drive(world: SimWorld, frames: int, act: RobotAction) -> list[float]:
    out = []
    for _ in range(frames):
        world.step({B0: act}, 1 / 60)
        out.append(world.robot_state(B0).vx)
    return out


def test_command_delay_holds_actions_back_exactly() -> None:
    f = Field()
    plain = SimWorld(f, {B0: (0.0, 0.0, 0.0)})
    zero = make_world(f, {B0: (0.0, 0.0, 0.0)}, robot_spec=RobotSpec())
    assert isinstance(zero, SimWorld) and not isinstance(zero, DelayedWorld)
    delayed = make_world(f, {B0: (0.0, 0.0, 0.0)}, robot_spec=RobotSpec(command_delay=0.05))
    assert isinstance(delayed, DelayedWorld)
    v0 = _drive(plain, 20, RobotAction(1.0))
    v1 = _drive(delayed, 20, RobotAction(1.0))
    assert v1[:3] == [0.0, 0.0, 0.0]  # 3 whole frames (50 ms) nothing happens
    assert v1[3:] == pytest.approx(v0[:17], abs=1e-9)  # then the same motion, 3 frames late
    # a fractional delay: motion starts inside the step, split there
    frac = make_world(f, {B0: (0.0, 0.0, 0.0)}, robot_spec=RobotSpec(command_delay=0.07))
    v2 = _drive(frac, 6, RobotAction(1.0))
    assert v2[3] == 0.0 and 0 < v2[4] < v0[0]
    assert v2[4] == pytest.approx(v0[0] * (5 / 60 - 0.07) * 60, rel=0.03)  # accelerating 0.0133 s of 1/60


def test_delayed_world_snapshots_are_exact() -> None:
    w = make_world(Field(), {B0: (0.0, 0.0, 0.0)}, robot_spec=RobotSpec(command_delay=0.07))
    _drive(w, 5, RobotAction(1.0, 0.0, 2.0))
    snap = w.snapshot()
    a = _drive(w, 10, RobotAction(-1.0))
    w.restore(snap)
    b = _drive(w, 10, RobotAction(-1.0))
    assert a == b


def test_kick_gain_and_a_delayed_kick_fires_once() -> None:
    spec = RobotSpec(kick_gain=0.8, kick_recharge_time=0.0, command_delay=0.04)
    w = make_world(Field(), {B0: (0.0, 0.0, 0.0)}, BallState(0.0945, 0.0), robot_spec=spec)
    kick = RobotAction(kick_speed=5.0)
    w.step({B0: kick}, 1 / 60)
    for _ in range(2):
        assert math.hypot(w.ball_state().vx, w.ball_state().vy) == 0.0
        w.step({B0: RobotAction()}, 1 / 60)
    v = w.ball_state().vx
    assert 3.9 < v <= 4.0  # 0.8 * 5 m/s, minus a little sliding
    w.set_ball(BallState(0.0945, 0.0))
    for _ in range(4):
        w.step({B0: RobotAction()}, 1 / 60)
    assert w.ball_state().vx == 0.0  # the kick pulse does not fire again


def test_held_ball_distance() -> None:
    spec = RobotSpec(dribbler_hold_distance=0.105)
    w = SimWorld(Field(), {B0: (0.0, 0.0, 0.0)}, BallState(0.1, 0.0), robot_spec=spec)
    for _ in range(60):
        w.step({B0: RobotAction(0.5, dribbler=True)}, 1 / 60)
    r, b = w.robot_state(B0), w.ball_state()
    assert w.holds_ball(B0)
    assert math.hypot(b.x - r.x, b.y - r.y) == pytest.approx(0.105, abs=1e-3)
    with pytest.raises(ValueError, match="possession box"):
        SimWorld(Field(), {B0: (0.0, 0.0, 0.0)}, robot_spec=RobotSpec(dribbler_hold_distance=0.12))
