"""The language side of refereed play: playbooks, game-state predicates and a scene's scripted referee - parsed,
checked, compiled, formatted and drawn (the corpus files tests/corpus/playbook_*.tactic and referee_lines.tactic
pin each diagnostic's code and place)."""

from __future__ import annotations

import io
from contextlib import redirect_stdout

from tactic_dsl import compile_source, model
from tactic_dsl.cli import main
from tactic_dsl.compiler import compile_paths
from tactic_dsl.fmt import format_text
from tactic_dsl.game_states import GAME_STATES, STATE_PREDICATES
from tactic_dsl.registry import compiler_registry
from tactic_dsl.render import playbook_graph

SOURCE = """tactic hold(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { stay }
}
play stand() { role a = hold() }
play place(at: point) { role a = hold(spot = at) }
playbook standard {
  when halted -> stand() priority 100
  when our_ball_placement -> place(at = placement_target) priority 5 hold 0.5 s
  when running and x(ball) > 0 m -> stand() hold 1 s
  otherwise -> stand()
}
scene s {
  robot 0 at (-1 m, 0 m)
  playbook standard
  duration 40 s
  referee stop at 1 s
  referee ball_placement us (1 m, 0.5 m) at 2 s
  referee normal_start at 5 s
  expect no rule violations with probability >= 0.9 over 20 seeds
  expect placed within 0.15 m within 30 s
}
"""


def test_a_playbook_compiles_to_its_entries_in_the_model_and_back_from_json() -> None:
    lib = compile_source(SOURCE)
    book = lib.playbooks["standard"]
    assert [(e.play, e.priority, e.hold, e.otherwise) for e in book.entries] == [
        ("stand", 100.0, 0.0, False), ("place", 5.0, 0.5, False), ("stand", 0.0, 1.0, False),
        ("stand", 0.0, 0.0, True)]
    assert book.entries[1].args["at"] == model.Call(func="placement_target")
    assert book.entries[2].text == "running and x(ball) > 0 m"
    again = model.Library.model_validate_json(lib.model_dump_json())
    assert again == lib


def test_a_scene_s_referee_lines_and_rule_expectations_are_in_the_model() -> None:
    sc = compile_source(SOURCE).scenes["s"]
    assert sc.playbook == "standard"
    assert [(r.command, r.team, r.target, r.time) for r in sc.referee] == [
        ("stop", None, None, 1.0), ("ball_placement", "us", (1.0, 0.5), 2.0), ("normal_start", None, None, 5.0)]
    rules, placed = sc.expects
    assert (rules.kind, rules.probability, rules.seeds) == ("rules", 0.9, 20)
    assert (placed.kind, placed.tolerance, placed.time) == ("placed", 0.15, 30.0)


def test_every_game_state_predicate_is_registered_and_holds_in_known_states() -> None:
    reg = compiler_registry()
    for name, (states, _) in STATE_PREDICATES.items():
        assert reg.functions[name].returns == "bool"
        assert states and states <= set(GAME_STATES)
    assert reg.functions["placement_target"].returns == "point"
    assert reg.functions["game_state_time"].returns == "duration"


def test_a_playbook_covering_every_state_has_no_warning_and_an_uncovered_one_lists_the_states() -> None:
    res = _check(SOURCE)
    assert not res.diagnostics.items
    uncovered = SOURCE.replace("  otherwise -> stand()\n", "")
    warnings = [d for d in _check(uncovered).diagnostics.items]
    assert [d.code for d in warnings] == ["W120"]
    assert "stop, prepare_kickoff_us" in warnings[0].message and "halt," not in warnings[0].message


def test_a_higher_priority_entry_shadows_one_everywhere_it_could_apply() -> None:
    shadowed = SOURCE.replace("  otherwise -> stand()\n", "  otherwise -> stand()\n  when halted -> place(at = ball)\n")
    codes = [(d.code, d.span.line) for d in _check(shadowed).diagnostics.items]
    assert codes == [("W121", 12)]


def test_fmt_lays_a_playbook_and_referee_lines_out_and_keeps_their_meaning() -> None:
    messy = SOURCE.replace("priority 5 hold 0.5 s", "priority  5   hold 0.5s").replace(
        "us (1 m, 0.5 m)", "us(1 m,0.5 m)")
    out = format_text(messy)
    assert "  when our_ball_placement -> place(at = placement_target) priority 5 hold 0.5 s\n" in out
    assert "  referee ball_placement us (1 m, 0.5 m) at 2 s\n" in out
    assert format_text(out) == out
    assert compile_source(out) == compile_source(format_text(SOURCE))  # the same model, line for line


def test_render_draws_the_entries_in_the_order_they_are_tried() -> None:
    lib = compile_source(SOURCE)
    dot = playbook_graph(lib.playbooks["standard"], lib).source
    order = [dot.index(word) for word in ("halted", "our_ball_placement", "running and", "otherwise")]
    assert order == sorted(order)
    assert "priority 5, hold 0.5 s" in dot and "play place" in dot


def test_tactic_render_draws_a_file_s_playbook(tmp_path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "book.tactic"
    f.write_text(SOURCE.split("scene s")[0], encoding="utf-8")
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["render", str(f), "--playbook", "standard"]) == 0
    assert "cluster_playbook_standard" in out.getvalue()


def _check(text: str):  # type: ignore[no-untyped-def]
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "book.tactic"
        p.write_text(text, encoding="utf-8")
        return compile_paths([p])


def test_the_language_server_knows_playbooks(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import tactic_dsl.lsp_analysis as la

    path = tmp_path / "book.tactic"
    text = format_text(SOURCE)
    path.write_text(text, encoding="utf-8")
    a = la.analyze(path, {}, cache=la.ParseCache())
    assert not a.diagnostics and a.module is not None and [b.name for b in a.module.playbooks] == ["standard"]
    lines = text.split("\n")
    row = next(i for i, line in enumerate(lines) if "our_ball_placement ->" in line)
    # definition of an entry's play, hover on a game-state predicate
    (loc,) = la.definition(a, path, (row, lines[row].index("place(") + 1))
    assert lines[loc.range[0][0]].startswith("play place")
    shown = la.hover(a, path, (row, lines[row].index("our_ball") + 1))
    assert shown is not None and "BALL_PLACEMENT" in shown[0]
    # the scene's `playbook standard` leads to the playbook, whose hover lists its entries
    use = next(i for i, line in enumerate(lines) if line.strip() == "playbook standard")
    (loc,) = la.definition(a, path, (use, lines[use].index("standard") + 1))
    assert lines[loc.range[0][0]].startswith("playbook standard {")
    shown = la.hover(a, path, (use, lines[use].index("standard") + 1))
    assert shown is not None and "priority 5 hold 0.5 s" in shown[0]
    assert "standard" in [s.name for s in la.document_symbols(a.module, text)]
    # completion: the plays after `->` in a playbook, the commands after `referee`
    typed = text.replace("  otherwise -> stand()", "  otherwise -> ")
    at = next(i for i, line in enumerate(typed.split("\n")) if line.startswith("  otherwise -> "))
    assert [c.label for c in la.completions(typed, (at, 15), a.registry, a)] == ["place", "stand"]
    typed = text.replace("  referee stop at 1 s", "  referee ")
    at = next(i for i, line in enumerate(typed.split("\n")) if line == "  referee ")
    assert "ball_placement" in [c.label for c in la.completions(typed, (at, 10), a.registry, a)]
