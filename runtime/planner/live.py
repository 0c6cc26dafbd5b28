"""The live loop's planner (`tactic run`): :class:`LivePlanner` keeps one BK-BGT tree while the world follows its
prediction and searches it in a thread (or inline, lockstep), publishing :class:`Plan` s the loop follows.
The planner's problem comes from a factory (runtime.planner.live_problem)."""

from __future__ import annotations

import contextlib
import gc
import math
import queue
import statistics
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..world.field import Field
from ..world.types import RobotAction, RobotId, Team, WorldState
from .live_problem import LiveProblem, ProblemFactory
from .planners import _Base
from .problem import Budget, Problem
from .tree import Tree


def _state_error(a: WorldState, b: WorldState, robots: tuple[RobotId, ...]) -> tuple[float, float, float]:
    """Largest difference of the ball and our robots between two states: position (m), velocity (m/s),
    heading (rad)."""
    dp = math.hypot(a.ball.x - b.ball.x, a.ball.y - b.ball.y)
    dv = math.hypot(a.ball.vx - b.ball.vx, a.ball.vy - b.ball.vy)
    dh = 0.0
    for rid in robots:
        ra, rb = a.robots.get(rid), b.robots.get(rid)
        if ra is not None and rb is not None:
            dp = max(dp, math.hypot(ra.x - rb.x, ra.y - rb.y))
            dv = max(dv, math.hypot(ra.vx - rb.vx, ra.vy - rb.vy))
            dh = max(dh, abs(math.remainder(ra.theta - rb.theta, math.tau)))
    return dp, dv, dh


def _possession_differs(ws: WorldState, expect: WorldState, robots: tuple[RobotId, ...]) -> bool:
    """Whether the observed ``ws`` and ``expect`` disagree on which of our robots has the ball: a real robot a
    centimetre behind the model's has not reached its kicker yet (the plan's turn and kick are lost), or a
    simulator's dribbler holds a ball where the model's would not (grSim: at 0.111 m, 4 cm off centre)."""
    for rid in robots:
        re, ro = expect.robots.get(rid), ws.robots.get(rid)
        if re is not None and ro is not None and re.has_ball != ro.has_ball:
            return True
    return False


# ------------------------------------------------------------------------------------------------------


_STUCK = "no node can be extended"  # how planners.stop_reason begins when the search found nothing to extend

_COLOUR_SWAP: dict[str, Team] = {"blue": "yellow", "yellow": "blue"}


def swap_colours(ws: WorldState) -> WorldState:
    """The same world with the team colours exchanged (our robots are blue inside the planner)."""
    return WorldState(ws.t, ws.ball, {RobotId(_COLOUR_SWAP[r.team], r.id): s for r, s in ws.robots.items()}, ws.game)


@dataclass(frozen=True, slots=True)
class PlanStep:
    action: dict[RobotId, RobotAction]
    ctrl: tuple[Any, ...]  # tactic states after the step
    expect: WorldState  # the state the step is planned to be applied from
    node: int


@dataclass(frozen=True, slots=True)
class Plan:
    """A path of the tree from the node matching the observation of loop frame ``frame0``: step i is
    planned for frame ``frame0 + i``."""

    tree: int  # serial number of the tree the nodes belong to
    frame0: int
    steps: tuple[PlanStep, ...]
    solved: bool
    root: int = 0  # the node the path starts from (its state matched frame ``frame0``)

    def node_at(self, frame: int) -> int | None:
        """The node the plan expects the world to be in at loop frame ``frame`` (None: outside the plan)."""
        i = frame - self.frame0
        if i == 0:
            return self.root
        return self.steps[i - 1].node if 0 < i <= len(self.steps) else None


@dataclass(slots=True)
class _Obs:
    """One loop frame as the search sees it: what was observed and what was sent from it."""

    ws: WorldState  # the observed world, restricted to the robots of ``key``
    frame: int
    ctrl: tuple[Any, ...] | None  # tactic states the frame's step was chosen from
    key: tuple[Any, ...]  # (field, robot ids) the planner's world should have
    extras: tuple[RobotId, ...]
    live: LiveProblem | None  # the loop's current problem (the worker may use its planning half)
    sent: dict[RobotId, RobotAction] | None = None  # our actions that went out (None: unknown or replaced)
    after: tuple[Any, ...] | None = None  # tactic states after the sent step
    tree: int | None = None  # the tree, start node and child node of the sent step (None: not a plan step)
    start: int | None = None
    node: int | None = None
    plan: Plan | None = None  # the plan the sent step came from


@contextlib.contextmanager
def live_interpreter() -> Iterator[None]:
    """Interpreter settings for a real-time loop beside a search thread (``tactic run``): the search tree holds
    tens of thousands of small objects with no reference cycles worth collecting mid-run, and full cyclic-GC
    passes over them stall frames (collect young objects only); the loop thread gets the interpreter back
    from the search within 1 ms."""
    thresholds = gc.get_threshold()
    switch = sys.getswitchinterval()
    gc.freeze()
    # young collections as usual (the middle generation every 10 young ones: a few thousand objects each),
    # never a full one. A middle threshold of 1000 made each middle collection traverse ~700,000 tree objects:
    # 0.7-0.9 s holding the interpreter, and a full team's loop sent nothing for up to 0.7 s
    gc.set_threshold(thresholds[0], 10, 10**9)
    sys.setswitchinterval(0.001)
    try:
        yield
    finally:
        sys.setswitchinterval(switch)
        gc.set_threshold(*thresholds)
        gc.unfreeze()


def field_differences(seen: Field, planned: Field, tolerance: float = 0.01) -> list[str]:
    """The dimensions in which vision's field differs from the scene's by ``tolerance`` (m) or more, as
    ``name seen m (scene planned m)``; geometry packets round to millimetres and Division A's centre circle
    is 0.5 m in the rules but 0.495 m in some simulators, which is no difference to plan for."""
    import dataclasses

    out = []
    for f in dataclasses.fields(planned):
        a, b = getattr(seen, f.name), getattr(planned, f.name)
        if isinstance(a, int | float) and isinstance(b, int | float) and abs(a - b) >= tolerance:
            out.append(f"{f.name} {a:g} m (scene {b:g} m)")
    return out


class LivePlanner:
    """A loop controller ``(WorldState) -> our robots' actions`` that never waits for the search.

    The search (one BK-BGT tree kept while the world follows its prediction, as Zickler executed)
    runs beside the loop in a worker thread (``threaded=True``) or inline before each frame's choice
    (``threaded=False``: lockstep, tests). Each search cycle publishes a :class:`Plan`; each frame the loop
    follows the step of the newest plan whose predicted state matches the observed world (within
    ``follow_tolerance``), else the previous plan's, else the reactive tactic (the scene's controller
    applied to the observed world): robots are never stopped for a late search. The loop tells the planner
    what went out (:meth:`commit`): only a step actually sent advances the tactic states the next search
    starts from, and each search starts where that step leads (next frame's node; a new tree grafts the
    sent step onto the observed state) and searches below the node the robots will be in when its plan
    arrives (``lead`` frames along the plan they follow, measured from the search cycles). A plan step is
    followed only from the node the robots are in (same tree), so in a noiseless world the prediction is
    exact (``prediction_error``). While it has been exact of late (the median of the last 16 differences
    <= ``exact``) the tree is kept only within ``resync`` (m, m/s, rad) instead of ``tolerance``: a world that
    leaves it gets a new tree from the observed bodies with the prediction's hidden state, the rest of the
    followed plan re-simulated into it (``resyncs``).

    The planner's world is rebuilt (``make_problem``) whenever the field (from vision geometry) or the set
    of robots the planner keeps changes: the scene's robots that vision shows plus up to
    ``max_obstacles`` other robots inside the walls (nearest first), as short constant-velocity obstacles.
    ``team``: our colour in the loop's world (the planner's robots are blue). ``continuous``: threaded, the search
    goes on with more cycles on the newest frame while no goal node is known (False: one cycle per frame, which
    leaves the CPU to others - a simulator on the same cores - between frames).
    """

    def __init__(self, make_problem: ProblemFactory, planner: _Base, budget: Budget, *, seed: int = 0,
                 team: Team = "blue", field: Field, field_source: Callable[[], Field | None] | None = None,
                 tolerance: float = 0.03, follow_tolerance: float = 0.1, max_nodes: int = 40000,
                 max_obstacles: int = 22, threaded: bool = True, scene_ids: tuple[RobotId, ...] = (),
                 notify: Callable[[str], None] | None = None, free_chunk: int = 1000, min_plan: int = 30,
                 exact: float = 1e-6, resync: tuple[float, float, float] = (1e-4, 1e-3, 1e-3),
                 continuous: bool = True) -> None:
        self.make_problem = make_problem
        self.planner = planner
        self.budget = budget
        self.seed = seed
        self.swap = team != "blue"
        self.scene_field = field
        self.field_source = field_source
        self.tolerance = tolerance
        self.follow_tolerance = follow_tolerance
        self.max_nodes = max_nodes
        self.max_obstacles = max_obstacles
        self.scene_ids = frozenset(scene_ids)
        self.notify = notify
        self.free_chunk = free_chunk
        self.min_plan = min_plan
        self.exact = exact
        self.resync = resync
        self.threaded = threaded
        self.continuous = continuous
        # counters (status line, summary)
        self.frames = 0
        self.replans = 0  # trees started
        self.solved_replans = 0  # trees in which a goal node was found
        self.expansions = 0  # search expansions over the run (both cores count the same: bit-identical loops)
        self.search_time = 0.0  # seconds the searches took (their own clock: CPU or wall, as the budget counts)
        self.cycles = 0  # search cycles
        self.idle_cycles = 0  # cycles whose search found no node to extend below the robots' (then it waits)
        # searches by what ran their expansions (Stats.propagator: "native", or "python: why"; "python" on that core)
        self.propagators: dict[str, int] = {}
        self.planning_time = 0.0
        self.rebuilds = 0  # planner worlds built (field or robot set changed)
        self.followed = 0  # frames that followed a plan step
        self.reactive_frames = 0  # frames that ran the tactics on the observed world
        self.idle_frames = 0  # frames with nothing to command (no problem yet)
        self.drove_at: float | None = None  # the world time (ws.t) of the first frame our robots were driven
        self.committed = 0
        self.guarded = 0  # committed with some robots' commands changed by the referee guard
        self.discarded = 0
        self.freed_chunks = 0
        self.resyncs = 0  # new trees because the world left an exact prediction (see ``resync``)
        self.misses: dict[str, int] = {}  # why a frame could not follow a plan step
        # the largest difference between the observed world and the followed step's prediction (m, m/s, rad)
        self.prediction_error = (0.0, 0.0, 0.0)
        self._rng = np.random.default_rng(seed)
        self._frame = 0
        self._live: LiveProblem | None = None
        self._ctrl: tuple[Any, ...] | None = None  # tactic states after the last committed step
        # this frame's step: (tree, start node, child node, tactic states after, our actions); None: nothing
        self._pending: tuple[int | None, int | None, int | None, tuple[Any, ...], dict[RobotId, RobotAction]] \
            | None = None
        self._unposted: _Obs | None = None  # this frame, handed to the search when the loop commits it
        self.lead = 0 if not threaded else 1  # frames between an observation and the plan made from it
        self._cycle_avg = 0.0
        self._last_commit: tuple[int | None, int | None] = (None, None)
        self._plan: Plan | None = None  # newest published
        self._following: Plan | None = None  # the plan the last step came from
        self._field_said = False
        self._failed_key: tuple[Any, ...] | None = None
        # worker-side state
        self._tree: Tree | None = None
        self._tree_serial = 0
        self._steps: dict[int, PlanStep] = {}  # plan steps made from the current tree, by node
        self._steps_tree = 0  # the tree serial they belong to
        self._errs: deque[float] = deque(maxlen=16)  # recent differences between a search's start and its node
        self._made: tuple[tuple[int, int], int | None, int] | None = None  # (obs frame, tree), anchor, search root
        self._wlive: LiveProblem | None = None
        self._best = 0
        self._best_score = -math.inf
        self._solved = False
        self._score: Any = None
        self._score_goal: Any = None
        # errors of the search thread, handed to the loop in order (a single slot lost one written over another)
        self._errors: queue.SimpleQueue[BaseException] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._obs: _Obs | None = None
        self._closed = False
        self._thread: threading.Thread | None = None

    # ---- loop side ---------------------------------------------------------------------------------

    def _key_robots(self, ws: WorldState, field: Field) -> tuple[RobotId, ...]:
        """Robots the planner keeps: the scene's present ones and the nearest others, inside the walls."""
        wx, wy = field.wall_x - 0.05, field.wall_y - 0.05
        inside = {rid: s for rid, s in ws.robots.items() if abs(s.x) < wx and abs(s.y) < wy}
        keep = [rid for rid in inside if rid in self.scene_ids]
        others = [rid for rid in inside if rid not in self.scene_ids]
        if len(others) > self.max_obstacles:
            anchors = [(inside[r].x, inside[r].y) for r in keep] or [(ws.ball.x, ws.ball.y)]

            def dist(rid: RobotId) -> float:
                s = inside[rid]
                return min(math.hypot(s.x - ax, s.y - ay) for ax, ay in anchors)

            others = sorted(others, key=lambda r: (dist(r), r))[: self.max_obstacles]
        return tuple(sorted(others))

    def _field(self) -> Field:
        f = self.field_source() if self.field_source is not None else None
        if f is None:
            return self.scene_field
        if not self._field_said and self.notify is not None:
            differ = field_differences(f, self.scene_field)
            if differ:  # said only when a difference matters (>= 1 cm), in the dimensions that differ
                self._field_said = True
                self.notify(f"vision reports a {f.length:g} x {f.width:g} m field (goal {f.goal_width:g} m wide); "
                            f"the scene is planned for {self.scene_field.length:g} x {self.scene_field.width:g} m "
                            f"({'; '.join(differ)}): planning on the field vision reports")
        return f

    def __call__(self, ws: WorldState) -> dict[RobotId, RobotAction]:
        try:
            err = self._errors.get_nowait()
        except queue.Empty:
            pass
        else:
            raise err
        if self._unposted is not None:  # the previous frame was never committed: what went out is unknown
            self._post(self._unposted)
            self._unposted = None
        if self.swap:
            ws = swap_colours(ws)
        self.frames += 1
        self._frame += 1
        f = self._frame
        field = self._field()
        extras = self._key_robots(ws, field)
        ids = tuple(sorted({r for r in ws.robots if r in self.scene_ids} | set(extras)))
        key = (field, ids)
        live = self._live
        if live is None or live.key != key:
            new: LiveProblem | None = None
            if not self.threaded:
                if key != self._failed_key:
                    new = self._build(field, ws, extras)
                    self._failed_key = None if new is not None else key
            else:  # the worker builds the new world; meanwhile the current one keeps driving our robots
                with self._lock:
                    wl = self._wlive
                if wl is not None and wl.key == key:
                    new = wl
            if new is not None:
                self._ctrl = new.initial_ctrl(ws, self._rng, self._ctrl)
                self._live = live = new
        wkey = WorldState(ws.t, ws.ball, {r: s for r, s in ws.robots.items() if r in ids}, ws.game)
        if live is None:  # nothing to drive yet (the first world is being built, or none of ours is seen)
            self.idle_frames += 1
            self._pending = None
            self._post(_Obs(wkey, f, self._ctrl, key, extras, None))
            return {}
        if self._ctrl is None or len(self._ctrl) != len(live.reactive.agents):
            self._ctrl = live.initial_ctrl(ws, self._rng, self._ctrl)
        if self.drove_at is None:
            self.drove_at = ws.t
        self._unposted = _Obs(wkey, f, self._ctrl, key, extras, live)
        mine = live.key[1]
        wsp = wkey if mine == ids else WorldState(ws.t, ws.ball, {r: s for r, s in ws.robots.items() if r in mine},
                                                          ws.game)
        actions = self._choose(wsp, f, live)
        ours = set(live.problem.ours)
        return {self._out(rid): a for rid, a in actions.items() if rid in ours}

    def _post(self, obs: _Obs) -> None:
        """Hand a frame to the search: the worker's newest observation, or one inline cycle (lockstep)."""
        if self.threaded:
            self._ensure_thread()
            with self._wake:
                self._obs = obs
                self._wake.notify()
        else:
            self._cycle(obs)

    def _out(self, rid: RobotId) -> RobotId:
        return RobotId(_COLOUR_SWAP[rid.team], rid.id) if self.swap else rid

    # ---- what recorders and pictures read (runtime.radio.capture, mcaprec) ----------------------------

    def our_agents(self) -> list[tuple[Any, RobotId]]:
        """Our scene agents with their robots in the loop's colours (empty before the first planner world)."""
        live = self._live
        if live is None:
            return []
        return [(a, self._out(a.robot)) for a in live.reactive.agents[:live.scene_agents]
                if getattr(a, "ours", False)]

    def tactic_states(self) -> dict[RobotId, str]:
        """Our tactics' active states after the last step the loop sent, by robot (the loop's colours)."""
        live, ctrl = self._live, self._ctrl
        if live is None or ctrl is None:
            return {}
        out = {}
        for k, agent in enumerate(live.reactive.agents[:live.scene_agents]):
            tactic = getattr(agent, "tactic", None)
            if tactic is not None and getattr(agent, "ours", False) and k < len(ctrl) and ctrl[k] is not None:
                out[self._out(agent.robot)] = tactic.state_name(ctrl[k])
        return out

    def current_plan(self) -> Plan | None:
        """The plan the loop follows, else the newest one published (its states in the planner's colours:
        ours blue; :meth:`loop_robot` maps a robot to the loop's)."""
        return self._following or self._plan

    def loop_robot(self, rid: RobotId) -> RobotId:
        """A robot of the planner's world as the loop names it (our colour may be yellow)."""
        return self._out(rid)

    def _choose(self, ws: WorldState, f: int, live: LiveProblem) -> dict[RobotId, RobotAction]:
        ours = live.problem.ours
        with self._lock:
            newest = self._plan
        tree_c, node_c = self._last_commit  # the node the world should be in now, when last frame was a plan step
        why = "no-plan"
        for plan in (newest, self._following):
            if plan is None:
                continue
            i = f - plan.frame0
            if not 0 <= i < len(plan.steps):
                why = "ahead" if i < 0 else "exhausted"
                continue
            st = plan.steps[i]
            if len(st.ctrl) != len(self._ctrl or ()):
                why = "other-world"
                continue
            if st.expect.game != ws.game:
                why = "game-state"  # planned under another game state (the referee spoke since)
                continue
            if plan.tree == tree_c and node_c is not None and plan.node_at(f) != node_c:
                why = "other-branch"  # the plan leaves the path the robots are on before this frame
                continue
            err = _state_error(ws, st.expect, ours)
            if err[0] > self.follow_tolerance:
                why = "deviation"
                continue
            if _possession_differs(ws, st.expect, ours):
                why = "possession"  # e.g. the plan's robot has the ball, the real one not yet: its kick is lost
                continue
            self._following = plan
            self.prediction_error = tuple(max(x, y) for x, y in zip(self.prediction_error, err,  # type: ignore
                                                                  strict=True))
            start = plan.node_at(f)
            self._pending = (plan.tree, start, st.node, st.ctrl, st.action)
            self.followed += 1
            return st.action
        self.misses[why] = self.misses.get(why, 0) + 1
        # no plan step for this frame: the tactics themselves, on the observed world
        acts, ctrl, _, _ = live.reactive.act(ws, self._ctrl, self._rng)
        self._pending = (None, None, None, ctrl, {rid: a for rid, a in acts.items() if rid in ours})
        self.reactive_frames += 1
        return acts

    def commit(self, sent: bool, actions: Mapping[RobotId, RobotAction] | None = None) -> None:
        """The loop sent this frame's actions unchanged (``sent``) or replaced them (watchdog stops). With
        ``actions`` (not ``sent``): the referee guard changed these robots' commands (the loop's colours: what
        went out), the others went out as planned. The tactic states then advance with the step (the tactics
        keep running under STOP), the search learns the step that really went out, and the plan is left."""
        pend, self._pending = self._pending, None
        obs, self._unposted = self._unposted, None
        if pend is None:
            if obs is not None:
                self._post(obs)
            return
        tree_id, start, node, ctrl, acts = pend
        if not sent and actions is not None:
            self.committed += 1
            self.guarded += 1
            self._last_commit = (None, None)
            self._ctrl = ctrl
            if obs is not None:
                went = dict(acts)
                for rid, a in actions.items():
                    went[self._out(rid)] = a  # the colour swap is its own inverse
                obs.sent, obs.after, obs.tree, obs.start, obs.node, obs.plan = went, ctrl, None, None, None, None
                self._post(obs)
            return
        if sent:
            self.committed += 1
            self._last_commit = (tree_id, node)
            self._ctrl = ctrl
            if obs is not None:
                obs.sent, obs.after, obs.tree, obs.start, obs.node = acts, ctrl, tree_id, start, node
                obs.plan = self._following if tree_id is not None else None
        else:
            self.discarded += 1
            self._last_commit = (None, None)
        if obs is not None:
            self._post(obs)

    def reached(self, ws: WorldState) -> bool:
        """Whether the goal holds in the observed world (or our tactics all ended in a success state)."""
        live = self._live
        if live is None:
            return False
        wsp = swap_colours(ws) if self.swap else ws
        if live.problem.reached(wsp):
            return True
        ctrl = self._ctrl
        if ctrl is None:
            return False
        ends = [a.tactic.finished(s) for a, s in zip(live.reactive.agents, ctrl, strict=False)
                if a.ours and s is not None and hasattr(a, "tactic")]
        return bool(ends) and all(e == "success" for e in ends)

    def status(self) -> str:
        n = len(self._tree) if self._tree is not None else 0
        resynced = f", {self.resyncs} resynced" if self.resyncs else ""
        return (f"trees {self.replans} ({self.solved_replans} reached the goal{resynced}), tree {n} nodes, "
                f"followed {self.followed} reactive {self.reactive_frames}, planning {self.planning_time:.2f} s")

    def close(self, timeout: float = 30.0) -> None:
        """Stop the search thread and wait for it: ``_closed`` is the stop flag its cycle checks between its
        steps (compiling a new world, searching, continuing the plan), so it ends within a step."""
        with self._wake:
            self._closed = True
            self._wake.notify()
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                print(f"note: the planner's search thread was still running {timeout:g} s after close()",
                      file=sys.stderr)

    # ---- search side -------------------------------------------------------------------------------

    def _build(self, field: Field, ws: WorldState, extras: tuple[RobotId, ...]) -> LiveProblem | None:
        live = self.make_problem(field, ws, extras)
        self.rebuilds += 1
        return live

    def _ensure_thread(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="planner", daemon=True)
            self._thread.start()

    def _run(self) -> None:
        seen = 0
        searching = False
        while True:
            with self._wake:
                # a new frame, or more search for the newest one while no goal node is known
                while not self._closed and (self._obs is None or (self._obs.frame == seen and (
                        self._solved or not searching or not self.continuous))):
                    self._wake.wait(0.5)
                if self._closed:
                    return
                obs = self._obs
            assert obs is not None
            seen = obs.frame
            try:
                searching = self._cycle(obs)
            except BaseException as e:  # handed to the loop, which counts it and stops the robots
                self._errors.put(e)
                self._tree = None
                searching = False

    def _cycle(self, obs: _Obs) -> bool:
        """One search cycle on the newest observation; False when there is nothing to search.

        The steps: the planner's world for the observation (:meth:`_planning_world`); the tree, dropped when the
        game changed (:meth:`_tree_for_game`); where the search starts - more search for the same observation,
        on in the kept tree below the node the robots are in (:meth:`_follow_on`, :meth:`_search_root`), or a new
        tree (:meth:`_new_tree`); the search itself (:meth:`_search`); the plan's path (:meth:`_plan_path`) and
        its publication (:meth:`_publish`); the cycle's time (:meth:`_time_cycle`)."""
        t0 = time.perf_counter()
        self.cycles += 1
        live = self._planning_world(obs)
        if live is None:
            return False
        if obs.live is None:
            # the loop is not driving with this world yet (idle frames stop our robots): a plan from here would
            # assume its steps went out from the next frame on, and the loop would join it later, off by the
            # frames it idled (0.4-3 cm at start-up)
            return False
        p = live.problem
        tree = self._tree_for_game(obs.ws)
        # The search plans from the node the robots will be in when its plan arrives: the frame's sent step
        # leads to ``obs.node`` (next frame), and the loop goes on along the plan it follows meanwhile.
        started = self._made
        if tree is not None and started is not None and started[0] == (obs.frame, self._tree_serial):
            # more search for the observation this tree was started from
            anchor, cur = started[1], started[2]
            frame0 = obs.frame if anchor is None else obs.frame + 1
        else:
            anchor, diverged, hint = self._follow_on(obs, tree, p) if tree is not None else (None, False, None)
            if anchor is not None:
                assert tree is not None
                frame0 = obs.frame + 1
                cur = self._search_root(p, tree, anchor, frame0)
            else:
                tree, cur, anchor, frame0 = self._new_tree(obs, live, tree, hint, diverged)
        if self._closed:
            return False
        stuck = False
        if not self._solved:
            stuck = self._search(p, tree, cur)
        root = cur if anchor is None else anchor
        path = self._plan_path(tree, cur, root)
        self._publish(tree, path, frame0, root)
        self._time_cycle(t0, p)
        if stuck and not tree.selectable(path[-1]):
            # nothing below the robots' node can be extended and the plan's end cannot either: another cycle on
            # this observation would find nothing again (it spun, tens of thousands of empty cycles a run,
            # holding the interpreter and a core from the loop, the other team and the simulator); wait for
            # the next frame
            self.idle_cycles += 1
            return False
        return True

    def _planning_world(self, obs: _Obs) -> LiveProblem | None:
        """The planner's world for ``obs``: the worker's, the loop's, or a new one built for its field and robots
        (compiled here); a new world drops the tree. None when none can be built (or the planner is closing)."""
        live = self._wlive if self._wlive is not None else obs.live
        if live is None or live.key != obs.key:
            field, _ = obs.key
            new = obs.live if obs.live is not None and obs.live.key == obs.key else \
                self.make_problem(field, obs.ws, obs.extras)
            if new is None or self._closed:
                return None
            if new is not obs.live:
                # compiled here, before the loop drives with it: a full team's tactics take ~0.3 s, which
                # the loop's first frame with the new world would spend instead (a watchdog overrun)
                states = new.initial_ctrl(obs.ws, np.random.default_rng(0))
                new.problem.prepare(obs.ws, states)
                new.reactive.act(obs.ws, states, np.random.default_rng(0))  # the loop's agents compiled too
            self.rebuilds += new is not obs.live
            live = new
        if live is not self._wlive:
            self._release(self._tree)
            self._tree = None
            with self._lock:
                self._wlive = live
        return live

    def _tree_for_game(self, ws: WorldState) -> Tree | None:
        """The kept tree, or None when the referee changed the game (or the ball came into play) since it was
        started: its tactics ran under another state's rules, so a new tree from the observation."""
        tree = self._tree
        if tree is not None and len(tree) and tree.ws[0].game != ws.game:
            self._release(tree)
            tree = self._tree = None
        return tree

    def _follow_on(self, obs: _Obs, tree: Tree, p: Problem) -> tuple[int | None, bool, int | None]:
        """Where the kept tree goes on from after the step ``obs`` sent: (the node for the next frame or None: a
        new tree; whether the world left an exact prediction, so that the new tree re-simulates the followed plan;
        the node the world should be in when near, None: far - a new tree keeps that node's hidden state)."""
        anchor: int | None = None
        strict = self._exact()
        diverged = False
        hint: int | None = None
        ws = obs.ws
        if obs.tree == self._tree_serial and obs.node is not None and obs.start is not None:
            err = _state_error(ws, tree.ws[obs.start], p.ours)
            self._note_error(err)
            if self._agrees(err, strict):
                anchor = obs.node
            else:
                diverged = strict
            if err[0] <= self.tolerance:
                hint = obs.start
        else:  # the step came from elsewhere (an older tree's plan, the tactics) while this tree's plan
            # was on its way: go on if the world is where that plan expects it, along the plan when the step
            # that went out is the plan's own, else along that step grafted where the world is
            last = self._plan
            if last is not None and last.tree == self._tree_serial:
                n0, n1 = last.node_at(obs.frame), last.node_at(obs.frame + 1)
                if n0 is not None and n1 is not None:
                    err = _state_error(ws, tree.ws[n0], p.ours)
                    sent, after = obs.sent, obs.after
                    if self._agrees(err, strict):
                        if self._same_step(tree, n1, sent, p):
                            anchor = n1
                        elif sent is not None and after is not None and len(after) == len(p.controller.agents):
                            # the plan's next node is not where the robots go (e.g. the tactics drove until
                            # the first plan arrived): taking it anyway put predictions up to 3 cm off
                            g = tree.graft_sent(n0, sent, after)
                            if g is not None:
                                anchor = g
                            else:
                                diverged = strict
                        elif not strict:
                            anchor = n1
                        else:
                            diverged = True
                    else:
                        diverged = strict
                    if err[0] <= self.tolerance:
                        hint = n0
        if len(tree) >= self.max_nodes:  # a new tree, from where this one says the robots are
            anchor = None
        return anchor, diverged, hint

    def _search_root(self, p: Problem, tree: Tree, anchor: int, frame0: int) -> int:
        """The node the search goes on below in the kept tree: ``anchor`` (the next frame's), or ``lead`` frames
        further along the plan the loop follows (where the robots will be when the plan arrives); the best node
        is reset when the robots left its branch. ``frame0``: the frame the plan starts at (``anchor``'s)."""
        cur = anchor
        if self.lead:  # search below where the robots will be when the plan arrives; the plan starts at anchor
            for plan in (self._plan, self._following):  # the newest, or the one the loop is on
                if plan is not None and plan.tree == self._tree_serial and plan.node_at(frame0) == anchor:
                    ahead = plan.node_at(frame0 + self.lead)
                    if ahead is not None:
                        cur = ahead
                    break
        if not tree.descends(self._best, cur):  # the robots left the branch of the best node
            self._best, self._best_score = cur, self._score_of(p, tree, cur)
            self._solved = p.reached(tree.ws[cur])
        return cur

    def _new_tree(self, obs: _Obs, live: LiveProblem, tree: Tree | None, hint: int | None, diverged: bool
                  ) -> tuple[Tree, int, int | None, int]:
        """A new tree from the observed state (with ``hint``'s hidden state from the old ``tree``), the sent step
        and the followed plan's next steps grafted on (all of its rest when the world ``diverged`` from an exact
        prediction); -> (the tree, the search root, the node for the next frame or None, the plan's first frame)."""
        p = live.problem
        ws = obs.ws
        anchor: int | None = None
        frame0 = obs.frame
        observe = getattr(p.world, "observe", None)
        if tree is not None and hint is not None and observe is not None:
            # the observed bodies, and what no observation shows (dribbler holds, kick recharge, the ball's
            # rolling phase) from the prediction: a fresh hold or recharge would be another world
            p.world.restore(tree.snap[hint])
            observe(ws)
            p.set_start()
        else:
            p.set_start(ws)
        self._release(tree)
        ctrl = obs.ctrl
        if ctrl is None or len(ctrl) != len(p.controller.agents) or any(
                s is None and a.robot in ws.robots for a, s in zip(p.controller.agents, ctrl, strict=True)):
            ctrl = live.initial_ctrl(ws, np.random.default_rng(self.seed + self.replans), ctrl)
        # the planner's own tree type: stored natively (and searched by the native loop) on the native core
        new_tree = getattr(self.planner, "new_tree", None)
        rng = np.random.default_rng(self.seed + self.replans)
        tree = self._tree = new_tree(p, rng, root_ctrl=ctrl) if new_tree is not None else Tree(p, rng, root_ctrl=ctrl)
        self._tree_serial += 1
        self.replans += 1
        cur = 0
        self._solved = tree.root_goal
        sent, after = obs.sent, obs.after
        if sent is not None and after is not None and len(after) == len(ctrl) and not self._solved:
            g = tree.graft_sent(0, sent, after)  # the step that went out from the observed state
            if g is not None:
                cur, anchor, frame0 = g, g, obs.frame + 1
                cur = self._graft_followed(p, tree, obs.plan, frame0, cur, len(ctrl), diverged)
        self._best, self._best_score = cur, self._score_of(p, tree, cur)
        self._made = ((obs.frame, self._tree_serial), anchor, cur)
        return tree, cur, anchor, frame0

    def _graft_followed(self, p: Problem, tree: Tree, fp: Plan | None, frame0: int, cur: int, agents: int,
                        diverged: bool) -> int:
        """Graft onto ``cur`` the steps the robots will take along the plan they follow (``fp``) until this tree's
        plan arrives, so that the loop can join it where the robots really are; -> the search root."""
        k = frame0 - fp.frame0 if fp is not None else 0
        steps = fp.steps[k:] if fp is not None and k >= 0 else ()
        if not diverged:
            steps = steps[:self.lead]
        else:  # the whole rest of the plan from where the robots really are: the loop goes on
            # sending its actions, so their outcome is known exactly again (and whether it scores)
            self.resyncs += 1
        tip = cur
        for n, st in enumerate(steps):
            if len(st.ctrl) != agents or p.reached(tree.ws[tip]):
                break
            h = tree.graft_sent(tip, st.action, st.ctrl)
            if h is None:
                break
            tip = h
            if n < self.lead:
                cur = h  # the search goes on below where the robots will be when its plan arrives
        self._solved = p.reached(tree.ws[tip])
        if self._solved:
            cur = tip
            self.solved_replans += 1
        return cur

    def _search(self, p: Problem, tree: Tree, cur: int) -> bool:
        """One budget of BK-BGT search below ``cur``; keeps the best node (a goal node: solved). -> whether it
        ended because no node below ``cur`` can be extended (every one there is exhausted, past the horizon or
        refused)."""
        res = self.planner.solve(p, self.budget, self.seed + self.cycles, tree=tree, root=cur,
                                 score_from=len(tree))
        self.expansions += res.stats.iterations
        self.search_time += res.stats.elapsed
        how = res.stats.propagator or "python"
        self.propagators[how] = self.propagators.get(how, 0) + 1
        if res.solved:
            self._best, self._solved = res.best_node, True
            self.solved_replans += 1
        elif res.best_score > self._best_score:
            self._best, self._best_score = res.best_node, res.best_score
        return not res.solved and res.stop.startswith(_STUCK)

    def _plan_path(self, tree: Tree, cur: int, root: int) -> list[int]:
        """The plan's nodes from ``root``: toward the best node (else through ``cur``), continued along the tactics
        to at least ``min_plan`` frames; the search below the plan goes on from its end."""
        path = tree.path(self._best)
        if root not in path:  # no better node below the search root yet: the plan runs through it
            path = tree.path(cur)
        path = path[path.index(root):]
        # a plan shorter than ``min_plan`` frames is continued along the tactics (forced expansions, kept in
        # the tree), so the loop has the plan's own prediction to follow while the next search runs
        while len(path) <= self.min_plan and not (self._solved and path[-1] == self._best) and not self._closed:
            nxt = tree.first_child[path[-1]]
            if nxt >= 0:  # extended before (by an earlier cycle or the search): go on along it, no duplicate
                path.append(nxt)
                continue
            ex = tree.expand(path[-1])
            if ex.node is None:
                break
            path.append(ex.node)
        if len(path) > 1 and not self._solved:
            tree.resume(path[-1])  # the search below the plan goes on from its end
        return path

    def _publish(self, tree: Tree, path: list[int], frame0: int, root: int) -> None:
        """The path as the newest :class:`Plan` the loop follows (step i for frame ``frame0 + i``)."""
        # a node's step (its action, tactic states and the state it starts from, its parent's) never changes:
        # each is built once per tree, not on every cycle's plan (decoding the states of a path of a few
        # hundred nodes took more of a cycle than its search)
        if self._steps_tree != self._tree_serial:
            self._steps, self._steps_tree = {}, self._tree_serial
        made = self._steps
        out: list[PlanStep] = []
        for k, j in enumerate(path[1:]):
            made_step = made.get(j)
            if made_step is None:
                made_step = made[j] = PlanStep(tree.action[j] or {}, tree.ctrl[j], tree.ws[path[k]], j)
            out.append(made_step)
        steps = tuple(out)
        plan = Plan(self._tree_serial, frame0, steps, self._solved, root)
        with self._lock:
            self._plan = plan

    def _time_cycle(self, t0: float, p: Problem) -> None:
        """Count the cycle's time; threaded, how many frames ahead the next search should start (``lead``): what
        a cycle takes."""
        took = time.perf_counter() - t0
        self.planning_time += took
        if self.threaded:
            self._cycle_avg = took if self._cycle_avg == 0.0 else 0.8 * self._cycle_avg + 0.2 * took
            self.lead = max(1, min(5, math.ceil(self._cycle_avg / p.dt)))

    def _score_of(self, p: Problem, tree: Tree, j: int) -> float:
        if self._score is None or self._score_goal is not p.goal:
            from ..stp.registry import default_registry
            from .heuristic import robustness

            self._score = robustness(p.goal, p.registry or default_registry())  # type: ignore[arg-type]
            self._score_goal = p.goal
        return float(self._score(p.context(tree.ws[j])))

    def _note_error(self, err: tuple[float, float, float]) -> None:
        self._errs.append(max(err))

    def _exact(self) -> bool:
        """Whether the world has followed this loop's predictions exactly of late (the built-in world: no noise,
        no delay): then a tree is kept only while it agrees within ``resync``, not ``tolerance``."""
        errs = self._errs
        return len(errs) >= 8 and statistics.median(errs) <= self.exact

    def _agrees(self, err: tuple[float, float, float], strict: bool) -> bool:
        if not strict:
            return err[0] <= self.tolerance
        rp, rv, rh = self.resync
        return err[0] <= rp and err[1] <= rv and err[2] <= rh

    @staticmethod
    def _same_step(tree: Tree, node: int, sent: dict[RobotId, RobotAction] | None, p: Problem) -> bool:
        """Whether our actions that went out are the ones on the tree's edge into ``node``."""
        if sent is None:
            return False
        mine = tree.action[node] or {}
        return all(sent.get(rid) == mine.get(rid) for rid in p.ours)

    def _release(self, tree: Tree | None) -> None:
        """Free a dropped tree in bounded chunks: one big deallocation holds the GIL (40,000 nodes took
        131 ms), which would hold the loop thread for several frames."""
        if tree is None:
            return
        lists = [v for v in vars(tree).values() if isinstance(v, list) and len(v) > self.free_chunk]
        for lst in lists:
            while lst:
                del lst[-self.free_chunk:]
                self.freed_chunks += 1
                time.sleep(0)  # let the loop thread take the GIL between chunks
        # the kept records (tactic states, actions, the window of recent nodes' world states: ~100 objects each
        # on a full team) in chunks too, and the tree's columns let go of it: they held it in a reference cycle,
        # so what was left of every dropped tree waited for a cyclic collection of the whole heap
        for d in [v for v in vars(tree).values() if isinstance(v, dict) and len(v) > 100]:
            while d:
                for _ in range(min(100, len(d))):
                    d.popitem()
                self.freed_chunks += 1
                time.sleep(0)
        tree.release()
        self.planner.release(tree)
