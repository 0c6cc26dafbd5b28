"""The control loop against the built-in pymunk world (runtime.world.physics.SimWorld)."""

from __future__ import annotations

import pytest
from fake_clock import FakeClock

from runtime.radio import MockTransport, RefereeState, SimWorldSource, run_loop
from runtime.world.field import Field
from runtime.world.types import RobotAction, RobotId

physics = pytest.importorskip("runtime.world.physics")

B0, B1 = RobotId("blue", 0), RobotId("blue", 1)


def make_world():
    return physics.SimWorld(
        Field(), {B0: (-2.0, 0.0, 0.0), B1: (-2.0, 1.0, 0.0), RobotId("yellow", 0): (2.0, 0.0, 3.14)}
    )


def test_loop_drives_the_built_in_world_and_the_watchdog_stops_it():
    world = make_world()

    def ctl(w):
        ctl.calls += 1
        if ctl.calls > 45:
            raise RuntimeError("planner failure")
        return {B0: RobotAction(vx=1.0, frame="field")}

    ctl.calls = 0
    clk = FakeClock()
    tx = MockTransport()
    rep = run_loop(SimWorldSource(world), ctl, tx, team="blue", clock=clk, sleep=clk.sleep, max_frames=120)
    s = world.state()
    assert s.robots[B0].x > -2.0 + 0.3  # it drove toward +x
    assert abs(s.robots[B0].vx) < 0.05  # and was stopped by the watchdog after the failure
    assert abs(s.robots[B1].x + 2.0) < 0.01  # never commanded: held still
    assert rep.watchdog == {"controller-error": 120 - 45}
    assert all(c.is_stop for c in tx.frames[-1][1])


def test_halt_holds_the_built_in_world_still():
    world = make_world()

    class Halt:
        def poll(self):
            return RefereeState("HALT")

    clk = FakeClock()
    run_loop(
        SimWorldSource(world),
        lambda w: {B0: RobotAction(vx=2.0)},
        MockTransport(),
        team="blue",
        referee=Halt(),
        clock=clk,
        sleep=clk.sleep,
        max_frames=30,
    )
    assert abs(world.state().robots[B0].x + 2.0) < 0.01
