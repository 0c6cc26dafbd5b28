"""`tactic calibrate` against the built-in world set up with other values (a fake simulator on a virtual clock,
with SSL-Vision packets and seeded noise): the fits recover those values, the watchdog stops a robot leaving the
safe box, and the world built from the written spec reproduces the fake simulator's trajectories."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("scipy")

from runtime.calibrate.rig import RigFault, SimRig  # noqa: E402
from runtime.calibrate.session import Calibration, CalibrationResult, SafeBox  # noqa: E402
from runtime.world import BallSpec, BallState, Field, RobotAction, RobotId, RobotSpec  # noqa: E402
from runtime.world.delay import make_world  # noqa: E402
from runtime.world.spec import WorldSpec, dump_spec_text, load_spec_file  # noqa: E402

B0 = RobotId("blue", 0)
BOX = SafeBox(-3.5, -2.2, 3.5, 2.2)
TRUTH = WorldSpec(
    robot=RobotSpec(command_delay=0.07, max_accel=3.3, max_decel=4.2, max_speed=2.8, max_angular_accel=40.0,
                    max_angular_speed=15.0, kick_gain=0.9, dribbler_hold_distance=0.1, dribbler_max_accel=12.0),
    ball=BallSpec(sliding_decel=12.0, switch_ratio=0.6, rolling_decel=0.7))


def _world(spec: WorldSpec, robot: tuple[float, float, float] = (0.0, 0.0, 0.0),
           ball: tuple[float, ...] = (1.0, 1.0)) -> object:
    return make_world(Field(), {B0: robot}, BallState(*ball), robot_spec=spec.robot, ball_spec=spec.ball)


@pytest.fixture(scope="module")
def calibrated() -> CalibrationResult:
    rig = SimRig(_world(TRUTH), noise=0.001, rng=np.random.default_rng(7))
    return Calibration(rig, BOX).run()


@pytest.mark.parametrize(("key", "true"), [
    ("robot.command_delay", 0.07), ("robot.max_accel", 3.3), ("robot.max_decel", 4.2), ("robot.max_speed", 2.8),
    ("robot.max_angular_accel", 40.0), ("robot.max_angular_speed", 15.0), ("robot.kick_gain", 0.9),
    ("robot.dribbler_hold_distance", 0.1), ("ball.sliding_decel", 12.0), ("ball.switch_ratio", 0.6),
    ("ball.rolling_decel", 0.7),
])
def test_fits_recover_the_fake_simulators_values(calibrated: CalibrationResult, key: str, true: float) -> None:
    fit = [f for f in calibrated.fits if f.key == key]
    assert fit, f"no fit for {key}"
    assert fit[-1].value == pytest.approx(true, rel=0.05), fit[-1].line()
    assert fit[-1].samples > 0 and math.isfinite(fit[-1].residual)
    sec, name = key.split(".")
    assert getattr(getattr(calibrated.spec, sec), name) == fit[-1].value
    assert not calibrated.skipped


def test_turn_rate_that_loses_the_ball(calibrated: CalibrationResult) -> None:
    """The world loses a held ball when the dribbler would need more than dribbler_max_accel; the fitted value
    puts the loss at the same turn rate (the value itself absorbs the spin-up's tangential share)."""
    fit = [f for f in calibrated.fits if f.key == "robot.dribbler_max_accel"][-1]
    assert "lost above" in fit.note
    w_true = math.sqrt(12.0 / 0.1)  # ~11 rad/s on the spot
    w_fit = float(fit.note.split("lost above ")[1].split(" ")[0])
    assert w_fit == pytest.approx(w_true, rel=0.05)


def test_calibrated_world_reproduces_a_recorded_trajectory(calibrated: CalibrationResult, tmp_path: Path) -> None:
    """Tolerance: robot within 2 cm and ball within 5 cm over a 3 s drive-turn-kick script, where the default
    spec is off by decimetres."""
    p = tmp_path / "field.spec"
    p.write_text(dump_spec_text(calibrated.spec, calibrated.notes()))
    spec = load_spec_file(p)

    def script(k: int) -> RobotAction:
        t = k / 60
        if t < 1.0:
            return RobotAction(2.0, 0.3, 0.0)
        if t < 1.5:
            return RobotAction(0.0, 0.0, 3.0)
        if t < 1.6:
            return RobotAction(0.0, 0.0, 0.0, kick_speed=5.0)
        return RobotAction(0.0, 0.0, 0.0)

    def run(s: WorldSpec) -> tuple[np.ndarray, np.ndarray]:
        w = _world(s, (-2.0, 0.0, 0.0), (-0.8, 0.06))
        rp, bp = [], []
        for k in range(180):
            w.step({B0: script(k)}, 1 / 60)  # type: ignore[attr-defined]
            r, b = w.robot_state(B0), w.ball_state()  # type: ignore[attr-defined]
            rp.append((r.x, r.y))
            bp.append((b.x, b.y))
        return np.array(rp), np.array(bp)

    r_true, b_true = run(TRUTH)
    r_fit, b_fit = run(spec)
    r_def, b_def = run(WorldSpec())
    err_r = np.max(np.hypot(*(r_fit - r_true).T))
    err_b = np.max(np.hypot(*(b_fit - b_true).T))
    assert err_r < 0.02 and err_b < 0.05, (err_r, err_b)
    assert np.max(np.hypot(*(r_def - r_true).T)) > 0.1


def test_done_when_figures_on_the_fake_simulator(calibrated: CalibrationResult) -> None:
    """The issue's checks, against the fake: a 5 m/s ball 1 s later within 0.1 m; stopping from 2 m/s within 5 cm."""
    def ball_after(spec: WorldSpec) -> float:
        w = _world(spec, (0.0, 2.0, 0.0), (-2.0, 0.0, 5.0, 0.0))
        for _ in range(60):
            w.step({}, 1 / 60)  # type: ignore[attr-defined]
        return float(w.ball_state().x)  # type: ignore[attr-defined]

    def stop_distance(spec: WorldSpec) -> float:
        w = _world(spec, (-2.0, 0.0, 0.0, 2.0, 0.0, 0.0))
        x0 = w.robot_state(B0).x  # type: ignore[attr-defined]
        for _ in range(90):
            w.step({B0: RobotAction()}, 1 / 60)  # type: ignore[attr-defined]
        return float(w.robot_state(B0).x - x0)  # type: ignore[attr-defined]

    assert abs(ball_after(calibrated.spec) - ball_after(TRUTH)) < 0.1
    assert abs(stop_distance(calibrated.spec) - stop_distance(TRUTH)) < 0.05


def test_a_robot_leaving_the_safe_box_stops_the_run() -> None:
    """Braking far weaker than assumed: the robot overshoots the box; it gets stop commands and the run ends."""
    weak = WorldSpec(robot=RobotSpec(max_decel=0.4))
    world = _world(weak)
    rig = SimRig(world)
    with pytest.raises(RigFault, match="left the safe box"):
        Calibration(rig, BOX, only={"robot"}).run()
    v = world.robot_state(B0)  # type: ignore[attr-defined]
    assert math.hypot(v.vx, v.vy) < 3.0  # braking under stop commands


def test_safe_box_parsing() -> None:
    assert SafeBox.parse("3,2,-3,-2") == SafeBox(-3, -2, 3, 2)
    with pytest.raises(ValueError, match="X0,Y0,X1,Y1"):
        SafeBox.parse("1,2")
    with pytest.raises(ValueError, match="too small"):
        SafeBox.parse("0,0,1,1")


def test_cli_writes_a_spec_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tactic_dsl.cli import main

    truth = tmp_path / "truth.spec"
    truth.write_text("[robot]\ncommand_delay = 0.05\nmax_decel = 4.2\n")
    out = tmp_path / "field.spec"
    code = main(["calibrate", "--sim", str(truth), "-o", str(out), "--only", "robot"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "command to first motion: 0.05" in text and "samples" in text and "residual" in text
    spec = load_spec_file(out)
    assert spec.robot.command_delay == pytest.approx(0.05, rel=0.05)
    assert spec.robot.max_decel == pytest.approx(4.2, rel=0.05)
    assert (tmp_path / "field-plots" / "braking.png").stat().st_size > 1000
    assert main(["calibrate", "--sim", str(truth), "-o", str(out), "--only", "wheels"]) == 2
    assert main(["calibrate", "-o", str(out)]) == 2
    assert main(["calibrate", "--sim", str(truth), "-o", str(tmp_path / "no" / "x.spec")]) == 2


def test_delay_with_a_capture_clock_running_slow() -> None:
    """grSim stamps 1/60 s of simulation time per 17 ms timer tick (its capture clock runs ~2 % slow): the fit
    maps capture to local time with a fitted rate, so a 70 ms delay (71.4 ms of local time) is still found within
    5 %, and the acceleration comes out in local seconds (3.3 / 1.02^2). An offset-only mapping biased it low."""
    rig = SimRig(_world(TRUTH), noise=0.001, rng=np.random.default_rng(3), tick=0.017)
    res = Calibration(rig, BOX, only={"robot"}).run()
    scale = 0.017 * 60
    delay = [f for f in res.fits if f.key == "robot.command_delay"][-1]
    accel = [f for f in res.fits if f.key == "robot.max_accel"][-1]
    assert delay.value == pytest.approx(0.07 * scale, rel=0.05), delay.line()
    assert accel.value == pytest.approx(3.3 / scale**2, rel=0.05), accel.line()
    seen = [f for f in res.fits if f.name.startswith("first motion seen")][-1]
    assert seen.value > delay.value + 0.02  # the stopwatch figure includes the ramp and the poll


def test_a_dribbler_that_outlasts_the_top_turn_rate_gives_a_lower_bound() -> None:
    """grSim keeps the ball up to its top turn rate (20 rad/s): the fit reports the rate vision saw the robot
    reach (not the 30 rad/s commanded), and the world built from the fitted value keeps the ball at that rate."""
    grsim_like = WorldSpec(robot=RobotSpec(max_angular_speed=20.0, max_angular_accel=50.0,
                                           dribbler_hold_distance=0.111, possession_depth=0.02,
                                           dribbler_max_accel=60.0))
    res = Calibration(SimRig(_world(grsim_like)), BOX, only={"dribbler"}).run()
    fit = [f for f in res.fits if f.key == "robot.dribbler_max_accel"][-1]
    assert "a lower bound" in fit.note, fit.line()
    w_seen = float(fit.note.split("kept up to ")[1].split(" ")[0])
    assert w_seen == pytest.approx(20.0, rel=0.05)
    assert math.sqrt(fit.value / 0.111) >= 0.95 * 20.0  # the fitted limit lets the world turn that fast with it
    assert WorldSpec().robot.dribbler_max_accel / 0.111 < 12.0**2  # the default loses it at 12 rad/s (issue 16)


def test_real_field_prompts_for_the_ball_and_kicks_the_shots() -> None:
    """A rig that cannot teleport (a real field): the robot is driven to each start pose by vision, a person is
    asked to put the ball down (here the callback does it, where the text says), and the ball shots are the
    robot's own kicks with each speed fitted - the ball model and the kick gain still come out within 5 %."""
    import re

    from runtime.calibrate.rig import PromptRig

    world = _world(TRUTH)
    asked: list[str] = []

    def person(text: str) -> None:
        asked.append(text)
        m = re.search(r"x = (-?[\d.]+) m, y = (-?[\d.]+) m", text)
        assert m, text
        world.set_ball(BallState(float(m.group(1)), float(m.group(2))))  # type: ignore[attr-defined]

    inner = SimRig(world, noise=0.001, rng=np.random.default_rng(5))
    res = Calibration(PromptRig(inner, person), BOX, only={"ball", "kick"}).run()
    assert inner.placements == 0  # nothing was teleported
    assert len(asked) >= 9  # 6 shots and 3 kicks
    for key, true in (("ball.sliding_decel", 12.0), ("ball.switch_ratio", 0.6), ("ball.rolling_decel", 0.7),
                      ("robot.kick_gain", 0.9)):
        fit = [f for f in res.fits if f.key == key][-1]
        assert fit.value == pytest.approx(true, rel=0.05), fit.line()
    assert not res.skipped
