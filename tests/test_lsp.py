"""`tactic lsp` driven over stdio as an editor drives it (tests/lsp_client.py): diagnostics on open and change,
across `use`, hover, definition, references, completion, symbols, rename, formatting, quick fixes; broken
documents and a failing handler never stop the server."""

from __future__ import annotations

import shutil
import signal
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from lsp_client import HANG, ROOT, LspClient, doc

ATTACKER = (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8")
BROKEN = ATTACKER.replace("state get_ball = GetBall()", "state get_ball = GetBal()")
LINE = ATTACKER.split("\n").index("  state get_ball = GetBall() {")  # 0-based
SCENE = textwrap.dedent("""\
    use "attacker.tactic"

    scene s {
      ball at (0 m, 0 m)
      robot 0 at (-1 m, 0 m) runs attacker(kick_speed = 4 m/s)
      duration 2 s
    }
""")


@pytest.fixture(scope="module")
def project(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("lsp")
    (root / "pyproject.toml").write_text("")
    (root / "attacker.tactic").write_text(ATTACKER)
    (root / "s.scene").write_text(SCENE)
    return root


@pytest.fixture(scope="module")
def client(project: Path) -> Iterator[LspClient]:
    c = LspClient(project)
    caps = c.initialize(project)["capabilities"]
    for cap in ("hoverProvider", "definitionProvider", "referencesProvider", "completionProvider",
                "documentSymbolProvider", "workspaceSymbolProvider", "renameProvider",
                "documentFormattingProvider", "codeActionProvider"):
        assert caps.get(cap), cap
    yield c
    c.kill()


def test_a_misspelt_skill_is_reported_where_it_is_and_cleared_when_fixed(client: LspClient, project: Path) -> None:
    path = project / "broken.tactic"
    path.write_text(BROKEN)
    uri = client.open(path)
    diags = client.next_diagnostics(uri)
    e010 = [d for d in diags if d["code"] == "E010"]
    assert len(e010) == 1
    col = BROKEN.split("\n")[LINE].index("GetBal")
    assert e010[0]["range"] == {"start": {"line": LINE, "character": col},
                                "end": {"line": LINE, "character": col + len("GetBal")}}
    assert e010[0]["severity"] == 1 and "unknown skill `GetBal`" in e010[0]["message"]
    assert "did you mean `GetBall`?" in e010[0]["message"]

    actions = client.result("textDocument/codeAction", {
        "textDocument": {"uri": uri}, "range": e010[0]["range"], "context": {"diagnostics": e010}})
    fix = next(a for a in actions if a["title"] == "replace `GetBal` with `GetBall`")
    assert fix["kind"] == "quickfix"
    assert fix["edit"]["changes"][uri] == [{"range": e010[0]["range"], "newText": "GetBall"}]

    client.change(uri, ATTACKER)
    assert client.next_diagnostics(uri) == []


def test_hover_shows_the_registry_signature_and_the_source(client: LspClient, project: Path) -> None:
    uri = client.open(project / "attacker.tactic")
    client.next_diagnostics(uri)
    col = ATTACKER.split("\n")[LINE].index("GetBall") + 2
    h = client.result("textDocument/hover", doc(uri, LINE, col))
    assert h["contents"]["kind"] == "markdown"
    assert "GetBall(speed: speed = 1.5 m/s, face: point = opponent_goal)" in h["contents"]["value"]
    assert "`speed`: speed (m/s), default `1.5 m/s`" in h["contents"]["value"]

    state = client.result("textDocument/hover", doc(uri, LINE, 10))["contents"]["value"]
    assert "state get_ball = GetBall()" in state and "`when has_ball: p_goal -> aim_goal" in state
    header = ATTACKER.split("\n").index(next(x for x in ATTACKER.split("\n") if x.startswith("tactic attacker")))
    param = client.result("textDocument/hover", doc(uri, header, ATTACKER.split("\n")[header].index("kick_speed")))
    assert "kick_speed: speed = 5 m/s" in param["contents"]["value"] and "in m/s" in param["contents"]["value"]
    assert client.result("textDocument/hover", doc(uri, 2, 0)) is None  # a blank line


def test_definition_and_references_of_a_state(client: LspClient, project: Path) -> None:
    uri = client.open(project / "attacker.tactic")
    lines = ATTACKER.split("\n")
    use_line = next(i for i, x in enumerate(lines) if "when not has_ball -> get_ball" in x)
    col = lines[use_line].index("-> get_ball") + 4
    defs = client.result("textDocument/definition", doc(uri, use_line, col))
    assert defs == [{"uri": uri, "range": {"start": {"line": LINE, "character": 8},
                                           "end": {"line": LINE, "character": 16}}}]
    refs = client.result("textDocument/references", {**doc(uri, use_line, col),
                                                     "context": {"includeDeclaration": True}})
    assert len(refs) == ATTACKER.count("get_ball") and all(r["uri"] == uri for r in refs)


def test_completion_inside_a_state_offers_skills_states_and_units(client: LspClient, project: Path) -> None:
    text = ATTACKER.replace("  success state scored\n", "  state extra = Ge\n  success state scored\n")
    path = project / "typing.tactic"
    path.write_text(text)
    uri = client.open(path, text)
    line = text.split("\n").index("  state extra = Ge")
    items = client.result("textDocument/completion", doc(uri, line, len("  state extra = Ge")))["items"]
    labels = {i["label"] for i in items}
    assert "GetBall" in labels and "Kick" in labels
    assert next(i for i in items if i["label"] == "GetBall")["detail"].startswith("GetBall(speed: speed")

    client.change(uri, text.replace("  state extra = Ge\n", "  state extra = GetBall() { when done -> \n"))
    items = client.result("textDocument/completion", doc(uri, line, len("  state extra = GetBall() { when done -> ")))
    assert {"get_ball", "aim_goal", "scored"} <= {i["label"] for i in items["items"]}

    client.change(uri, text.replace("  state extra = Ge\n", "  state extra = Kick(speed = 3 \n"), version=3)
    items = client.result("textDocument/completion", doc(uri, line, len("  state extra = Kick(speed = 3 ")))
    assert {"m/s", "cm", "deg"} <= {i["label"] for i in items["items"]}

    client.change(uri, text.replace("  state extra = Ge\n", "  state extra = Kick(\n"), version=4)
    items = client.result("textDocument/completion", doc(uri, line, len("  state extra = Kick(")))
    assert {i["label"] for i in items["items"]} == {"target", "speed", "tolerance"}

    typed = "  state extra = Kick(target = ball_crossing(own_goal), "
    client.change(uri, text.replace("  state extra = Ge\n", typed + "\n"), version=5)
    sig = client.result("textDocument/signatureHelp", doc(uri, line, len(typed)))
    assert sig["signatures"][0]["label"].startswith("Kick(target: point = opponent_goal, speed: speed")
    assert sig["activeParameter"] == 1
    assert sig["signatures"][0]["parameters"][1]["label"] == "speed: speed = 5 m/s"


def test_runs_completes_tactic_names_and_the_scene_sees_the_tactic(client: LspClient, project: Path) -> None:
    text = SCENE.replace("runs attacker(kick_speed = 4 m/s)", "runs ")
    uri = client.open(project / "s.scene", text)
    line = text.split("\n").index("  robot 0 at (-1 m, 0 m) runs ")
    items = client.result("textDocument/completion", doc(uri, line, len("  robot 0 at (-1 m, 0 m) runs ")))
    assert "attacker" in {i["label"] for i in items["items"]}
    client.change(uri, SCENE)
    assert client.next_diagnostics(uri, lambda d: not d) == []
    defs = client.result("textDocument/definition", doc(uri, 4, SCENE.split("\n")[4].index("attacker") + 1))
    assert defs[0]["uri"] == (project / "attacker.tactic").resolve().as_uri()
    use = client.result("textDocument/definition", doc(uri, 0, 5))
    assert use[0]["uri"] == (project / "attacker.tactic").resolve().as_uri()
    hover = client.result("textDocument/hover", doc(uri, 4, SCENE.split("\n")[4].index("kick_speed") + 1))
    assert "kick_speed: speed = 5 m/s" in hover["contents"]["value"]


def test_a_change_in_a_used_file_rechecks_the_documents_that_use_it(client: LspClient, project: Path) -> None:
    scene_uri = client.open(project / "s.scene", SCENE)
    client.next_diagnostics(scene_uri)
    tactic_uri = client.open(project / "attacker.tactic")
    client.change(tactic_uri, ATTACKER.replace("tactic attacker(", "tactic striker("), version=10)
    diags = client.next_diagnostics(scene_uri, lambda d: any(x["code"] == "E010" for x in d))
    assert any("unknown tactic `attacker`" in d["message"] for d in diags)
    client.change(tactic_uri, ATTACKER, version=11)
    assert client.next_diagnostics(scene_uri, lambda d: not d) == []


def test_a_used_file_changed_on_disk_rechecks_its_users(client: LspClient, project: Path) -> None:
    helper = project / "helper.tactic"
    helper.write_text("tactic helper() {\n  start a\n  state a = Stop() { when done -> a }\n}\n")
    text = 'use "helper.tactic"\n\nscene h {\n  ball at (0 m, 0 m)\n  robot 0 at (-1 m, 0 m) runs helper()\n}\n'
    uri = client.open(project / "h.scene", text)
    assert client.next_diagnostics(uri) == []
    helper.write_text("tactic renamed() {\n  start a\n  state a = Stop() { when done -> a }\n}\n")
    client.notify("workspace/didChangeWatchedFiles", {"changes": [{"uri": helper.resolve().as_uri(), "type": 2}]})
    diags = client.next_diagnostics(uri, lambda d: bool(d))
    assert any("unknown tactic `helper`" in d["message"] for d in diags)


def test_symbols_rename_and_formatting(client: LspClient, project: Path) -> None:
    uri = client.open(project / "attacker.tactic")
    syms = client.result("textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    assert [s["name"] for s in syms] == ["attacker"]
    kids = {c["name"] for c in syms[0]["children"]}
    assert {"get_ball", "aim_goal", "kick_goal", "pass", "scored", "kick_speed", "p_goal"} <= kids
    folds = client.result("textDocument/foldingRange", {"textDocument": {"uri": uri}})
    assert {"startLine": 0, "endLine": 1} in folds  # the header comment
    assert {"startLine": LINE, "endLine": LINE + 3} in folds  # state get_ball { ... }
    ws = client.result("workspace/symbol", {"query": "attack"})
    assert {"attacker"} <= {s["name"] for s in ws}

    edit = client.result("textDocument/rename", {**doc(uri, LINE, 10), "newName": "fetch"})
    assert len(edit["changes"][uri]) == ATTACKER.count("get_ball")
    scene_uri = client.open(project / "s.scene", SCENE)
    client.next_diagnostics(scene_uri)
    header = next(i for i, x in enumerate(ATTACKER.split("\n")) if x.startswith("tactic attacker"))
    col = ATTACKER.split("\n")[header].index("kick_speed")
    edit = client.result("textDocument/rename", {**doc(uri, header, col), "newName": "power"})
    assert len(edit["changes"][uri]) == 2  # the declaration and `speed = kick_speed`
    assert edit["changes"][scene_uri] == [{"range": {"start": {"line": 4, "character": 39},
                                                     "end": {"line": 4, "character": 49}}, "newText": "power"}]
    bad = client.request("textDocument/rename", {**doc(uri, LINE, 10), "newName": "when"})
    assert "error" in bad and "not a name" in bad["error"]["message"]
    assert "error" in client.request("textDocument/rename", {**doc(uri, LINE, 20), "newName": "x"})

    messy = ATTACKER.replace("  state get_ball = GetBall() {", "  state   get_ball=GetBall( ){")
    client.change(uri, messy, version=20)
    edits = client.result("textDocument/formatting", {"textDocument": {"uri": uri},
                                                      "options": {"tabSize": 2, "insertSpaces": True}})
    assert len(edits) == 1 and edits[0]["newText"] == ATTACKER
    client.change(uri, ATTACKER, version=21)
    assert client.result("textDocument/formatting", {"textDocument": {"uri": uri},
                                                     "options": {"tabSize": 2, "insertSpaces": True}}) == []


def test_quick_fixes_for_unreachable_states_and_states_with_no_way_out(client: LspClient, project: Path) -> None:
    text = "tactic t() {\n  start a\n  state a = GetBall() {\n    when done -> won\n  }\n" \
           "  state lonely = Wait()\n  state stuck = Stop()\n  success state won\n}\n"
    text = text.replace("when done -> won", "when done -> stuck")
    path = project / "fixes.tactic"
    path.write_text(text)
    uri = client.open(path)
    diags = client.next_diagnostics(uri)
    codes = sorted(d["code"] for d in diags)
    assert codes == ["W100", "W100", "W101", "W101"]  # lonely, won unreachable; lonely, stuck stuck
    w100 = next(d for d in diags if d["code"] == "W100" and "lonely" in d["message"])
    actions = client.result("textDocument/codeAction", {"textDocument": {"uri": uri}, "range": w100["range"],
                                                        "context": {"diagnostics": [w100]}})
    remove = next(a for a in actions if a["title"] == "remove the unreachable state `lonely`")
    assert remove["edit"]["changes"][uri] == [{"range": {"start": {"line": 5, "character": 0},
                                                         "end": {"line": 6, "character": 0}}, "newText": ""}]
    w101 = next(d for d in diags if d["code"] == "W101" and "stuck" in d["message"])
    actions = client.result("textDocument/codeAction", {"textDocument": {"uri": uri}, "range": w101["range"],
                                                        "context": {"diagnostics": [w101]}})
    add = next(a for a in actions if a["title"] == "add `when done -> a` to `stuck`")
    (e,) = add["edit"]["changes"][uri]
    lines = text.split("\n")
    fixed_line = lines[6][:e["range"]["start"]["character"]] + e["newText"] + lines[6][e["range"]["end"]["character"]:]
    assert fixed_line == "  state stuck = Stop() {\n    when done -> a\n  }"


def test_random_bytes_and_nonsense_positions_get_answers(client: LspClient, project: Path) -> None:
    import numpy as np

    rng = np.random.default_rng(14)
    for i in range(3):
        junk = rng.integers(0, 256, 300, dtype=np.uint8).tobytes().decode("latin-1")
        uri = client.open(project / f"junk{i}.tactic", junk)
        client.next_diagnostics(uri)
        for method, params in [("textDocument/hover", doc(uri, 0, 3)), ("textDocument/hover", doc(uri, 999, 999)),
                               ("textDocument/definition", doc(uri, 2, 1)),
                               ("textDocument/completion", doc(uri, 1, 5)),
                               ("textDocument/documentSymbol", {"textDocument": {"uri": uri}}),
                               ("textDocument/formatting", {"textDocument": {"uri": uri},
                                                            "options": {"tabSize": 2, "insertSpaces": True}}),
                               ("textDocument/codeAction", {"textDocument": {"uri": uri}, "range": {
                                   "start": {"line": 0, "character": 0}, "end": {"line": 5, "character": 0}},
                                   "context": {"diagnostics": []}})]:
            r = client.request(method, params)
            assert "result" in r or "error" in r
    assert client.proc.poll() is None
    assert "attacker" in {s["name"] for s in client.result("workspace/symbol", {"query": ""})}


def test_a_failing_handler_answers_with_an_error_and_the_server_goes_on(project: Path, tmp_path: Path) -> None:
    (tmp_path / "break_hover.py").write_text(textwrap.dedent("""
        import tactic_dsl.lsp_analysis as editor

        def hover(*args, **kwargs):
            raise RuntimeError("hover is broken on purpose")

        editor.hover = hover
    """))
    shutil.copy(project / "attacker.tactic", tmp_path / "attacker.tactic")
    (tmp_path / "pyproject.toml").write_text("")
    c = LspClient(tmp_path, ["--plugin", "break_hover"])
    try:
        c.initialize(tmp_path)
        uri = c.open(tmp_path / "attacker.tactic")
        c.next_diagnostics(uri)
        r = c.request("textDocument/hover", doc(uri, LINE, 22))
        assert "hover is broken on purpose" in r["error"]["message"]
        assert c.result("textDocument/definition", doc(uri, LINE, 10))
        assert c.shutdown() == 0
    finally:
        c.kill()


def test_shutdown_and_exit(project: Path) -> None:
    c = LspClient(project)
    try:
        c.initialize(project)
        assert c.shutdown() == 0
    finally:
        c.kill()


def test_ctrl_c_exits_130_as_every_command_does(project: Path) -> None:
    c = LspClient(project)
    try:
        c.initialize(project)  # the server is up and reading
        c.proc.send_signal(signal.SIGINT)
        assert c.proc.wait(timeout=HANG) == 130
        deadline = time.monotonic() + HANG  # the client's reader thread drains stderr
        while b"interrupted" not in b"".join(c.stderr) and time.monotonic() < deadline:
            time.sleep(0.05)
        err = b"".join(c.stderr).decode(errors="replace")
        assert "tactic: interrupted" in err and "Traceback" not in err, err
    finally:
        c.kill()


def test_completion_offers_distributions_after_a_tilde_and_the_files_tactics_after_state_equals(
        client: LspClient, project: Path) -> None:
    helper = "tactic helper() {\n  start a\n  state a = Stop() { when done -> ok }\n  success state ok\n}\n\n"
    text = helper + ATTACKER.replace("    let aim ~ uniform(opponent_goal_mouth)", "    let aim ~ ")
    path = project / "completing.tactic"
    path.write_text(text)
    uri = client.open(path, text)
    line = next(i for i, x in enumerate(text.split("\n")) if "let aim ~" in x)
    items = client.result("textDocument/completion", doc(uri, line, len("    let aim ~ ")))["items"]
    assert {i["label"] for i in items} == {"uniform", "normal", "choice"}
    assert "uniform(region)" in next(i for i in items if i["label"] == "uniform")["detail"]

    typed = text.replace("  success state scored\n", "  state sub = \n  success state scored\n")
    client.change(uri, typed)
    line = typed.split("\n").index("  state sub = ")
    labels = {i["label"] for i in client.result("textDocument/completion", doc(uri, line, len("  state sub = ")))[
        "items"]}
    assert {"helper", "GetBall", "Kick"} <= labels and "attacker" not in labels  # not itself


def _apply(text: str, edits: list[dict]) -> str:
    lines = text.split("\n")
    offsets = [0]
    for x in lines:
        offsets.append(offsets[-1] + len(x) + 1)
    out = text
    for e in sorted(edits, key=lambda e: (e["range"]["start"]["line"], e["range"]["start"]["character"]),
                    reverse=True):
        s, t = e["range"]["start"], e["range"]["end"]
        a, b = offsets[s["line"]] + s["character"], offsets[t["line"]] + t["character"]
        out = out[:a] + e["newText"] + out[b:]
    return out


def test_rename_of_a_memory_value_and_of_a_tactic_everywhere_it_is_used(client: LspClient, project: Path) -> None:
    from tactic_dsl import lsp_analysis as ed

    root = project / "renaming"
    root.mkdir()
    (root / "attacker.tactic").write_text(ATTACKER)
    (root / "s.scene").write_text(SCENE)
    uri = client.open(root / "attacker.tactic")
    scene_uri = client.open(root / "s.scene", SCENE)
    client.next_diagnostics(scene_uri)
    lines = ATTACKER.split("\n")
    let = next(i for i, x in enumerate(lines) if "let aim ~" in x)
    edit = client.result("textDocument/rename", {**doc(uri, let, lines[let].index("aim") + 1), "newName": "spot"})
    renamed = _apply(ATTACKER, edit["changes"][uri])
    assert "aim" not in renamed.replace("aim_", "")  # the `let` and both uses (`target = aim`), not aim_goal
    assert renamed.count("spot") == 3 and list(edit["changes"]) == [uri]
    clash = client.request("textDocument/rename", {**doc(uri, let, lines[let].index("aim") + 1),
                                                   "newName": "kick_speed"})
    assert "already declared" in clash["error"]["message"]

    header = next(i for i, x in enumerate(lines) if x.startswith("tactic attacker"))
    edit = client.result("textDocument/rename", {**doc(uri, header, len("tactic att")), "newName": "striker"})
    assert set(edit["changes"]) == {uri, scene_uri}
    new_tactic, new_scene = _apply(ATTACKER, edit["changes"][uri]), _apply(SCENE, edit["changes"][scene_uri])
    assert "tactic striker(" in new_tactic and "runs striker(kick_speed" in new_scene
    (root / "attacker.tactic").write_text(new_tactic)
    (root / "s.scene").write_text(new_scene)
    assert ed.analyze(root / "s.scene", {}).diagnostics == []
    skill = client.request("textDocument/rename", {**doc(uri, header, len("tactic att")), "newName": "Kick"})
    assert "is a skill" in skill["error"]["message"]


def test_an_edit_is_checked_with_the_default_debounce_and_parses_only_its_declaration(project: Path) -> None:
    """The server as editors start it (no --debounce): an edit's diagnostics come without waiting for more
    typing, and only the declaration the edit touched went through the parser again."""
    from tactic_dsl import lsp
    from tactic_dsl import lsp_analysis as ed

    assert lsp.DEFAULT_DEBOUNCE == 0.0
    c = LspClient(project, debounce=None)
    try:
        c.initialize(project)
        uri = c.open(project / "attacker.tactic")
        c.next_diagnostics(uri)
        c.change(uri, BROKEN)
        (d,) = c.next_diagnostics(uri, lambda ds: bool(ds))
        assert "GetBal" in d["message"]
    finally:
        c.kill()
    cache = ed.ParseCache()
    many = "\n".join(ATTACKER.replace("tactic attacker(", f"tactic attacker{k}(") for k in range(20))
    path = project / "many.tactic"
    ed.analyze(path, {str(path.resolve()): many}, cache=cache)
    before = cache.pieces_parsed
    i = many.index("GetBall()", len(many) // 2)
    a = ed.analyze(path, {str(path.resolve()): many[:i] + "GetBal()" + many[i + 9:]}, cache=cache)
    assert cache.pieces_parsed - before == 1
    assert [x.code for x in a.diagnostics] == [x.code for x in ed.analyze(
        path, {str(path.resolve()): many[:i] + "GetBal()" + many[i + 9:]}).diagnostics] != []
