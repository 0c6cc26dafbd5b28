"""The compiled model: JSON round trip, what it holds for the library, `tactic compile`, the pretty-printer."""

from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tactic_strategies import exprs, files

from runtime.stp.registry import default_registry
from tactic_dsl import compile_condition, compile_file, compile_paths, compile_source
from tactic_dsl import model as m
from tactic_dsl.cli import main
from tactic_dsl.diagnostics import CompileError, Diagnostics
from tactic_dsl.exprs import Scope, check_expr
from tactic_dsl.parser import parse_expression
from tactic_dsl.pretty import format_arg, format_call, format_expr, format_quantity, key_args
from tactic_dsl.types import TYPE_NAMES

ROOT = Path(__file__).parent.parent
TACTICS = ROOT / "tactics"


@pytest.fixture(scope="module")
def library() -> m.Library:
    res = compile_paths([TACTICS])
    assert res.ok, [d.message for d in res.diagnostics]
    return res.library


def test_library_is_clean_under_strict() -> None:
    res = compile_paths([TACTICS])
    assert not res.diagnostics.items


def test_json_round_trip_of_the_whole_library(library: m.Library) -> None:
    assert library.tactics and library.plays
    again = m.Library.model_validate_json(library.model_dump_json())
    assert again == library
    assert m.Library.model_validate(json.loads(library.model_dump_json(indent=2))) == library


@pytest.mark.parametrize("path", sorted(TACTICS.glob("*.tactic")), ids=lambda p: p.stem)
def test_json_round_trip_per_file(path: Path) -> None:
    lib = compile_file(path)
    assert m.Library.model_validate_json(lib.model_dump_json()) == lib


def _assert_canonical(lib: m.Library) -> None:
    """The compiler builds its records without validation: what it builds must be what validating its JSON
    builds, value and type (a float field holding an int would print as `1`, a list for a tuple differs)."""
    text = lib.model_dump_json(indent=2)
    again = m.Library.model_validate_json(text)
    assert again.model_dump_json(indent=2) == text
    assert repr(again.model_dump()) == repr(lib.model_dump())


@pytest.mark.parametrize("path", sorted(p for d in ("tactics", "examples", "benchmarks", "tests/corpus")
                                        for p in (ROOT / d).rglob("*") if p.suffix in (".tactic", ".scene")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_the_compiled_records_are_what_their_json_validates_to(path: Path) -> None:
    _assert_canonical(compile_paths([path]).library)  # files with errors too: what did compile


def test_validation_refuses_what_the_model_does_not_hold() -> None:
    from pydantic import ValidationError

    assert m.Num.model_validate({"kind": "num", "value": 1}) == m.Num(value=1.0)
    assert isinstance(m.Num.model_validate({"kind": "num", "value": 1}).value, float)
    assert m.Unary.model_validate({"op": "-", "operand": {"kind": "param", "name": "p"}}).operand == \
        m.ParamRef(name="p")  # `kind` picks the member of the union
    for bad in ({"kind": "num", "value": 1.0, "unit": "m"}, {"kind": "num", "value": "fast"}, {"kind": "nom"}):
        with pytest.raises(ValidationError):
            m.Num.model_validate(bad)
    with pytest.raises(ValidationError):
        m.Unary.model_validate({"op": "-", "operand": {"kind": "nope"}})
    with pytest.raises(ValidationError):
        m.Library.model_validate_json('{"version": 2}')


def test_records_are_immutable_values(library: m.Library) -> None:
    import copy
    import dataclasses
    import pickle

    t = library.tactics["attacker"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.name = "other"  # type: ignore[misc]
    renamed = t.model_copy(update={"name": "other"})
    assert renamed.name == "other" and t.name == "attacker" and renamed.states is t.states
    assert t.model_copy() == t and t.model_copy() is not t and t.model_copy(deep=True).states is not t.states
    assert pickle.loads(pickle.dumps(library)) == library and copy.deepcopy(t) == t
    assert hash(m.Num(value=2.0)) == hash(m.Num(value=2.0)) and m.Num(value=2.0) != m.Num(value=2.0, dim=(1, 0, 0))
    assert list(m.Scene.model_fields)[:3] == ["name", "division", "ball"]


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(files)
def test_json_round_trip_of_generated_programs(text: str) -> None:
    try:
        lib = compile_source(text)
    except CompileError:
        return
    assert m.Library.model_validate_json(lib.model_dump_json()) == lib
    _assert_canonical(lib)


def test_the_source_documents_attacker(library: m.Library) -> None:
    t = library.tactics["attacker"]
    assert t.start == "get_ball"
    get_ball = t.state("get_ball")
    assert get_ball.call is not None and get_ball.call.skill == "GetBall"
    clause = next(c for c in get_ball.clauses if c.text == "has_ball")  # found by text: the library evolves
    assert [b.target for b in clause.branches] == ["aim_goal", "aim_teammate"]
    assert t.state("scored").kind == "success"
    aim_goal = t.state("aim_goal")  # the aim is drawn on entry into memory and kept for the kick
    assert [x.name for x in aim_goal.lets] == ["aim"] and isinstance(aim_goal.lets[0].value, m.Sample)
    assert aim_goal.lets[0].value.dist == "uniform_in"
    ref = m.Value(expr=m.MemRef(name="aim", slot=aim_goal.lets[0].slot))
    assert aim_goal.call is not None and aim_goal.call.args["target"] == ref
    kick = t.state("kick_goal").call
    assert kick is not None and kick.args["target"] == ref


def test_zicklers_sampled_attacker(library: m.Library) -> None:
    t = library.tactics["sampled_attacker"]
    dribble = t.state("dribble")
    branching = next(c for c in dribble.clauses if len(c.branches) > 1)
    probs = {b.target: b.probability for b in branching.branches}
    assert {k: v.value for k, v in probs.items() if isinstance(v, m.Num)} == {
        "dribble": 0.8, "goal_kick": 0.1, "mini_kick": 0.1}
    kick = t.state("mini_kick").call
    assert kick is not None and isinstance(kick.args["speed"], m.Sample) and kick.args["speed"].dist == "normal"
    assert {s.name for s in t.states if s.terminal} == {"scored", "gave_up"}


def test_units_are_si_and_defaults_filled(library: m.Library) -> None:
    gk = library.tactics["goalkeeper"]
    clear = gk.state("clear").call
    assert clear is not None
    tol = clear.args["tolerance"]
    assert isinstance(tol, m.Value) and isinstance(tol.expr, m.Num)
    assert math.isclose(tol.expr.value, math.radians(10)) and tol.expr.dim == (0, 0, 1)
    # `after 4 s` is `elapsed >= 4 s`; every parameter of the primitive is present
    fetch = gk.state("fetch")
    after = next(c for c in fetch.clauses if c.text.startswith("after "))
    assert isinstance(after.condition, m.Compare) and after.condition.op == ">="
    assert format_expr(after.condition) == "elapsed >= " + after.text.removeprefix("after ")
    assert fetch.call is not None and set(fetch.call.args) == {"speed", "face"}


def test_play_and_imports(library: m.Library) -> None:
    play = library.plays["pass_and_shoot"]
    assert [(r.name, r.tactic, r.robot) for r in play.roles] == [("passer", "passer", None),
                                                                 ("shooter", "receiver", None)]
    assert play.roles[0].args["receiver"] == m.RoleRef(name="shooter")  # resolved once the roles are assigned
    lib = compile_file(TACTICS / "plays.tactic")
    assert set(lib.tactics) == {"passer", "receiver"} and len(lib.files) == 2


def test_compile_is_deterministic() -> None:
    assert compile_paths([TACTICS]).library == compile_paths([TACTICS]).library


def test_tactic_compile_cli(tmp_path: Path, library: m.Library) -> None:
    out = tmp_path / "attacker.json"
    with redirect_stderr(io.StringIO()):
        assert main(["compile", str(TACTICS / "attacker.tactic"), "-o", str(out)]) == 0
    lib = m.Library.model_validate_json(out.read_text())
    assert lib.tactics["attacker"] == library.tactics["attacker"]
    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["compile", str(TACTICS / "defender.tactic")]) == 0
    assert m.Library.model_validate_json(buf.getvalue()).tactics["defender"] == library.tactics["defender"]
    bad = tmp_path / "bad.tactic"
    bad.write_text("tactic t() { start a state a = Nope() }\n")
    err = io.StringIO()
    with redirect_stderr(err):
        assert main(["compile", str(bad), "-o", str(tmp_path / "bad.json")]) == 1
    assert "error[E010]" in err.getvalue() and not (tmp_path / "bad.json").exists()
    with redirect_stderr(io.StringIO()):
        assert main(["compile", str(TACTICS / "attacker.tactic"), "-o", str(tmp_path / "no" / "x.json")]) == 2


def test_compile_condition() -> None:
    e = compile_condition("ball_in(opponent_goal) and ball_speed < 0.5 m/s")
    assert isinstance(e, m.Logic) and format_expr(e) == "ball_in(opponent_goal) and ball_speed < 0.5 m/s"
    with pytest.raises(CompileError) as err:
        compile_condition("distance(ball, self) < 2")
    assert [d.code for d in err.value.diagnostics] == ["E016"]


def test_guards_are_trees_nothing_is_evaluated(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = f'tactic t() {{ start a state a = Stop() {{ when __import__("os").system("touch {marker}") -> a }} }}'
    with pytest.raises(CompileError):
        compile_source(text)
    assert not marker.exists()


# ---- the pretty-printer ---------------------------------------------------------------------------

def test_format_quantity_picks_the_unit_a_user_writes() -> None:
    assert format_quantity(5.0, (1, -1, 0)) == "5 m/s"
    assert format_quantity(0.02, (1, 0, 0)) == "2 cm"
    assert format_quantity(0.005, (1, 0, 0)) == "5 mm"
    assert format_quantity(1.2, (1, 0, 0)) == "1.2 m"
    assert format_quantity(0.05, (0, 1, 0)) == "50 ms"
    assert format_quantity(math.radians(10), (0, 0, 1)) == "10 deg"
    assert format_quantity(0.8, (0, 0, 0)) == "0.8"
    assert format_quantity(3.0, (0, -1, 1)) == "3 rad/s"


def test_format_arguments_and_calls(library: m.Library) -> None:
    kick = library.tactics["sampled_attacker"].state("goal_kick").call
    assert kick is not None
    assert format_arg(kick.args["speed"], "speed") == "speed ~ uniform(4 m/s, 6.5 m/s)"
    assert format_arg(kick.args["target"], "target") == "target ~ uniform(opponent_goal_mouth)"
    assert format_arg(kick.args["tolerance"], "tolerance") == "tolerance = 3 deg"
    assert format_arg(kick.args["tolerance"]) == "3 deg"
    assert format_arg(None, "face") == "face = (not given)"
    assert [n for n, _ in key_args(kick)] == ["target", "speed"]
    assert format_call(kick) == "Kick(target ~ uniform(opponent_goal_mouth), speed ~ uniform(4 m/s, 6.5 m/s))"
    att = library.tactics["attacker"]
    branches = next(c for c in att.state("get_ball").clauses if c.text == "has_ball").branches
    assert [format_expr(b.probability) for b in branches] == ["p_goal", "1 - p_goal"]
    assert "ball_in(opponent_goal)" in [format_expr(c.condition) for c in att.state("kick_goal").clauses]
    d = [format_expr(c.condition) for c in library.tactics["defender"].state("challenge_ball").clauses]
    assert "distance(ball, self) > 2 * challenge" in d and "elapsed >= 3 s" in d


@pytest.mark.parametrize("text", [
    "not (has_ball or ball_speed > 1 m/s)", "(1 m - (2 m - 3 m)) * 2 < 0 m", "-(-1 m) > 0 m",
    "distance(ball, self) / (2 * 1 s) > 1 m/s", "aimed_at(opponent_goal, 10 deg)", "has_ball(robot(1))",
    "aimed_at(opponent_goal, who = robot(2))", "not not done and true", "x(ball + (0.5 m, -1 m)) < 3 cm",
    "elapsed >= 250 ms or time > 1 s", "(has_ball or done) and ball_in(own_half)",
])
def test_format_expr_reads_back_to_the_same_tree(text: str) -> None:
    e = _compile_expr(text)
    assert e is not None
    printed = format_expr(e)
    assert printed == text or _compile_expr(printed) == e
    assert _compile_expr(printed) == e


def _compile_expr(text: str) -> m.Expr | None:
    diags = Diagnostics()
    tree = parse_expression(text, "<test>", diags)
    if tree is None:
        return None
    params = {"p": TYPE_NAMES["number"], "d": TYPE_NAMES["length"], "spot": TYPE_NAMES["point"],
              "speed_limit": TYPE_NAMES["speed"], "n": TYPE_NAMES["number"]}
    t = check_expr(tree, Scope(default_registry(), params, allow_done=True), diags)
    return None if t is None or diags.errors else t[1]


def _close(a: object, b: object) -> bool:
    """Trees equal up to float rounding of printed numbers."""
    if isinstance(a, m.Num) and isinstance(b, m.Num):
        return a.dim == b.dim and math.isclose(a.value, b.value, rel_tol=1e-5, abs_tol=1e-12)
    if type(a) is not type(b):
        return False
    if isinstance(a, m._M):
        return all(_close(getattr(a, f), getattr(b, f)) for f in type(a).model_fields)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))  # type: ignore[arg-type]
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)  # type: ignore[attr-defined,index]
    return a == b


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(exprs)
def test_format_expr_round_trips_generated_expressions(text: str) -> None:
    e = _compile_expr(text)
    if e is None:
        return
    printed = format_expr(e)
    again = _compile_expr(printed)
    assert again is not None, printed
    assert _close(again, e), (text, printed)
    assert format_expr(again) == printed


@given(st.floats(1e-6, 1e6), st.sampled_from([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, -1, 0), (0, -1, 1), (0, 0, 0)]))
def test_format_quantity_reads_back(value: float, dim: tuple[int, int, int]) -> None:
    text = format_quantity(value, dim)
    e = _compile_expr(text)
    assert isinstance(e, m.Num) and e.dim == dim
    assert math.isclose(e.value, value, rel_tol=1e-5)
