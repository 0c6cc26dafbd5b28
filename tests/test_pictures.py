"""Golden content of the pictures and the animation page (issue 13): events as numbered markers in time order
with the same numbered list beside the field, every label inside the view box, label colours against the field
colour at least 4.5:1, arrows and 1 s ticks along the paths, the per-robot timeline strip, the plan picture's
order of kicks; the animation page for sim, plan and run with a legend of what it draws."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from runtime.pictures.canvas import CHAR_W, FIELD_COLOUR, contrast
from tactic_dsl.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
SVG = "{http://www.w3.org/2000/svg}"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> None:
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, out + err


@pytest.fixture(scope="module")
def sim_pictures(tmp_path_factory: pytest.TempPathFactory) -> tuple[ET.Element, str]:
    d = tmp_path_factory.mktemp("sim")
    svg, html = d / "s.svg", d / "a.html"
    assert main(["sim", str(EXAMPLES / "pass_and_shoot.scene"), "-q", "--picture", str(svg),
                 "--animation", str(html)]) == 0
    return ET.fromstring(svg.read_text()), html.read_text()


def _texts(root: ET.Element) -> list[tuple[ET.Element, list[ET.Element]]]:
    """Every <text> with its ancestors (outermost first)."""
    out: list[tuple[ET.Element, list[ET.Element]]] = []

    def walk(e: ET.Element, up: list[ET.Element]) -> None:
        for ch in e:
            if ch.tag == SVG + "text":
                out.append((ch, up + [e]))
            walk(ch, up + [e])

    walk(root, [])
    return out


def _field_size(root: ET.Element) -> tuple[float, float]:
    bg = next(e for e in root.iter(SVG + "rect") if e.get("fill") == FIELD_COLOUR)
    return float(bg.get("width")), float(bg.get("height"))


def test_sim_picture_numbers_the_events_in_time_order_with_the_list_beside(sim_pictures):
    root, _ = sim_pictures
    marks = [e for e in root.iter(SVG + "g") if e.get("class") == "event"]
    nums = [int(e.get("data-n")) for e in marks]
    assert nums == list(range(1, len(nums) + 1)) and len(nums) >= 14
    times = [float(e.get("data-t")) for e in marks]
    assert times == sorted(times)
    kinds = [e.get("data-kind") for e in marks]
    assert kinds.count("switch") == 11  # the 11 state switches of the scene, each with its own number
    assert {"kick", "pass", "goal"} <= set(kinds)
    assert kinds.index("kick") < kinds.index("pass") < kinds.index("goal")
    for m in marks:  # each marker shows its number
        assert "".join(m.find(SVG + "text").itertext()) == m.get("data-n")
    discs = [next(c for c in m.findall(SVG + "circle") if c.get("r") == "9") for m in marks]
    centres = [(float(c.get("cx")), float(c.get("cy"))) for c in discs]
    for i, (x, y) in enumerate(centres):  # no marker hides another
        assert all((x - u) ** 2 + (y - v) ** 2 >= 18 ** 2 for u, v in centres[:i]), f"marker {i + 1} covers another"
    rows = ["".join(t.itertext()) for t in root.iter(SVG + "text") if t.get("class") == "event-row"]
    assert [int(re.search(r"(\d+)\. ", r).group(1)) for r in rows] == nums
    fw, _ = _field_size(root)
    assert all(float(t.get("x")) > fw for t in root.iter(SVG + "text") if t.get("class") == "event-row")
    assert any("kicks" in r for r in rows) and any("GOAL" in r for r in rows)


def test_every_label_is_inside_the_view_box_and_reads_on_the_field(sim_pictures):
    root, _ = sim_pictures
    vb = [float(v) for v in root.get("viewBox").split()]
    fw, fh = _field_size(root)
    checked = 0
    for t, up in _texts(root):
        text = "".join(t.itertext())
        size = float(t.get("font-size") or root.get("font-size") or 13)
        w = CHAR_W * size * len(text)
        x, y = float(t.get("x")), float(t.get("y"))
        anchor = t.get("text-anchor", "start")
        x0 = x - w / 2 if anchor == "middle" else (x - w if anchor == "end" else x)
        assert vb[0] <= x0 and x0 + w <= vb[0] + vb[2] + 0.5, f"{text!r} leaves the picture: {x0:.0f}..{x0 + w:.0f}"
        assert vb[1] <= y - size and y <= vb[1] + vb[3], f"{text!r} leaves the picture at y {y}"
        if x < fw and y < fh:  # on the field: readable against the field colour, or against its robot body
            fill = t.get("fill")
            body = next((e for e in reversed(up) if e.tag == SVG + "g" and e.find(SVG + "circle") is not None
                         and e.get("class") is None), None)
            under = body.find(SVG + "circle").get("fill") if body is not None else FIELD_COLOUR
            ratio = contrast(fill, under if under not in (None, "none") else FIELD_COLOUR)
            assert ratio >= 4.5, f"{text!r}: {fill} on {under} is {ratio:.2f}:1"
            checked += 1
    assert checked >= 20
    names = {"".join(t.itertext()) for t, _ in _texts(root)}
    assert {"blue0", "blue1", "yellow0", "yellow1"} <= names  # the start poses are named


def test_paths_carry_arrows_and_second_ticks_and_the_ball_is_drawn_over_the_robots(sim_pictures):
    root, _ = sim_pictures
    ticks = [e for e in root.iter() if e.get("class") == "tick"]
    arrows = [e for e in root.iter() if e.get("class") == "arrow"]
    assert len(ticks) >= 4 * 6 and len(arrows) >= 10
    labels = {"".join(t.itertext()) for g in root.iter(SVG + "g") if g.get("class") == "tick-label"
              for t in g.iter(SVG + "text")}
    assert {"1s", "2s", "5s"} <= labels
    lines = [e.get("stroke") for e in root.iter(SVG + "polyline")]
    assert lines.index("#ff7f00") > max(i for i, s in enumerate(lines) if s in ("#1f5fd6", "#e0b000"))


def test_the_timeline_strip_shows_each_robots_states_and_skills(sim_pictures):
    root, _ = sim_pictures
    strip = next(g for g in root.iter(SVG + "g") if g.get("class") == "timeline")
    spans = ["".join(r.find(SVG + "title").itertext()) for r in strip.iter(SVG + "rect") if r.get("class") == "span"]
    assert any(s.startswith("blue0 0.00-") and "get_ball (GetBall)" in s for s in spans)
    assert any(s.startswith("blue1") and "scored" in s for s in spans)
    rows = {"".join(t.itertext()) for t in strip.iter(SVG + "text")}
    assert {"blue0", "blue1", "yellow0"} <= rows and "0s" in rows and "7s" in rows


def test_the_plan_picture_shows_the_order_of_its_kicks(tmp_path, capsys):
    svg, html = tmp_path / "p.svg", tmp_path / "p.html"
    _run(capsys, "plan", str(EXAMPLES / "attacker.scene"), "-q", "--picture", str(svg), "--animation", str(html))
    root = ET.fromstring(svg.read_text())
    marks = [e for e in root.iter(SVG + "g") if e.get("class") == "event"]
    assert [int(m.get("data-n")) for m in marks] == list(range(1, len(marks) + 1))
    kinds = [m.get("data-kind") for m in marks]
    kicks = [float(m.get("data-t")) for m in marks if m.get("data-kind") == "kick"]
    assert len(kicks) >= 2 and kicks == sorted(kicks)  # the saved kick, then the one that scores
    assert kinds[-1] == "goal" or "goal" in kinds[kinds.index("kick"):]
    assert kinds.index("goal") > max(i for i, k in enumerate(kinds) if k == "kick")
    assert any(e.get("class") == "arrow" for e in root.iter())
    assert any(p.get("class") == "tree" for p in root.iter(SVG + "path"))
    page = html.read_text()
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    assert [e["kind"] for e in data["events"]].count("kick") == len(kicks)


def test_the_animation_legend_describes_what_the_page_draws(sim_pictures):
    _, page = sim_pictures
    legend = re.search(r'<ul id="legend">(.*?)</ul>', page).group(1)
    for gone in ("hover", "dashed", "dots"):
        assert gone not in legend
    for drawn in ("has the ball", "tactic state", "halo", "goal", "pass received", "kick"):
        assert drawn in legend
    assert "http://" not in page.replace("http://www.w3.org/2000/svg", "")  # self-contained
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    assert [e["n"] for e in data["events"]] == list(range(1, len(data["events"]) + 1))
    assert len(data["t"]) == len(data["pose"]) == len(data["ball"]) > 100


def test_tactic_run_writes_the_same_animation_page(tmp_path, capsys):
    html = tmp_path / "r.html"
    code = main(["run", str(EXAMPLES / "attacker.scene"), "--lockstep", "--seconds", "2", "--iterations", "30",
                 "--animation", str(html)])
    out = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in out.err  # 1: the goal is not reached in 2 s
    page = html.read_text()
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    assert len(data["t"]) > 100 and data["t"] == sorted(data["t"]) and data["t"][-1] == pytest.approx(2, abs=0.05)
    assert any(st.get("blue0") for st in data["states"])  # the tactic's states, as the planner committed them
    assert {r["name"] for r in data["robots"]} >= {"blue0", "yellow0"}
    assert "get_ball" in page and "GetBall" in page  # the timeline strip names states and skills
    assert main(["run", str(EXAMPLES / "attacker.scene"), "--animation", str(tmp_path / "r.svg")]) == 2


def _doc(ball: list[tuple[float, float]], robots: dict[str, list[tuple[float, float]]], **extra):
    from runtime.pictures.canvas import field_doc
    from runtime.world.field import Field

    frames = [{"t": k / 60, "ball": [bx, by, 0.0, 0.0, 0.0],
               "robots": {n: [p[k][0], p[k][1], 0.0, 0.0, 0.0, 0.0, False] for n, p in robots.items()}}
              for k, (bx, by) in enumerate(ball)]
    return {"field": field_doc(Field()), "frames": frames, "switches": [],
            "robots": [{"name": n, "team": "blue" if n.startswith("blue") else "yellow"} for n in robots], **extra}


def test_events_kick_pass_save_goal_and_fast_contacts_only():
    from runtime.pictures.events import find_events

    n = 120
    # blue0 at (0, 0) kicks at frame 10 toward blue1 at (1.2, 0) (3 m/s), who kicks it at frame 60 into the goal
    ball = [(0.09, 0.0)] * 10 + [(0.09 + 0.05 * k, 0.0) for k in range(1, 23)]
    ball += [ball[-1]] * (60 - len(ball))
    ball += [(ball[-1][0] + 0.06 * k, 0.0) for k in range(1, n - 60 + 1)]
    robots = {"blue0": [(0.0, 0.0)] * n, "blue1": [(1.2, 0.0)] * n, "yellow0": [(3.0, 2.0)] * n}
    ev = find_events(_doc(ball, robots, contacts=[
        {"t": 0.5, "a": "blue0", "b": "yellow0", "speed": 2.0}, {"t": 0.6, "a": "blue1", "b": "yellow0", "speed": 1.0},
        {"t": 0.7, "a": "blue1", "b": "wall", "speed": 3.0}]))
    kinds = [(e["kind"], e["robot"]) for e in ev]
    assert kinds[0] == ("kick", "blue0") and ("pass", "blue1") in kinds and ("kick", "blue1") in kinds
    assert [k for k, _ in kinds].count("contact") == 1  # over the foul speed, robot against robot only
    assert kinds[-1][0] == "goal" and "blue1's kick" in ev[-1]["text"]
    assert [e["n"] for e in ev] == list(range(1, len(ev) + 1)) and [e["t"] for e in ev] == sorted(e["t"] for e in ev)
    # the opponent stops it instead: a save, and no goal
    ball2 = ball[:40] + [ball[39]] * (n - 40)
    robots2 = {**robots, "yellow0": [(ball[39][0] + 0.05, 0.0)] * n, "blue1": [(0.0, 2.0)] * n}
    kinds2 = [(e["kind"], e["robot"]) for e in find_events(_doc(ball2, robots2))]
    assert kinds2 == [("kick", "blue0"), ("save", "yellow0")]


def test_a_runs_kick_speeds_are_the_worlds_whatever_the_loop_clocks_jitter() -> None:
    """`tactic run --animation` listed 8.4-10.6 m/s kicks (the limit is 6.5 m/s): its frames were timed by the
    loop's clock, whose jitter (a frame handled late, the next one early) divided a 1/60 s step of the ball by a
    few milliseconds. The frames now carry the world's time: a 5 m/s kick reads 5.0 m/s."""
    from types import SimpleNamespace

    from runtime.pictures.events import find_events
    from runtime.radio.capture import RunCapture
    from runtime.radio.loop import FrameRecord
    from runtime.world.field import Field
    from runtime.world.types import BallState, RobotId, RobotState, WorldState

    scene = SimpleNamespace(name="s", file="", line=0, division="B", seed=0, goal=None, goal_text="")
    planner = SimpleNamespace(tactic_states=dict, our_agents=list)
    cap = RunCapture(scene, SimpleNamespace(world=SimpleNamespace(field=Field(), robot_specs={})), planner)
    dt, jitter = 1 / 60, [0.0, 0.012, -0.012, 0.006, -0.006]
    bx = 0.0
    for k in range(40):
        speed = 0.0 if k < 20 else 5.0  # kicked at frame 20
        bx += speed * dt
        ws = WorldState(k * dt, BallState(bx, 0.0, speed, 0.0), {RobotId("blue", 0): RobotState(-0.1, 0.0, 0.0)})
        cap(FrameRecord(k, 100.0 + k * dt + jitter[k % len(jitter)], ws, [], None, None))
    kicks = [e for e in find_events(cap.doc()) if e["kind"] == "kick"]
    assert [e["text"] for e in kicks] == ["blue0 kicks (5.0 m/s)"]


def test_each_robot_has_its_own_colour_and_its_label_names_its_role(sim_pictures):
    """pass_and_shoot: two robots of each team; all blue robots shared one colour and no role was named."""
    from runtime.pictures.canvas import BALL_COLOUR, ROBOT_COLOURS, TEAM_COLOURS, robot_colours, role_of

    root, page = sim_pictures
    strokes = [e.get("stroke") for e in root.iter(SVG + "polyline")
               if e.get("stroke") not in (BALL_COLOUR, "#000000")]
    assert len(set(strokes)) == len(strokes) == 4  # one path each, four colours
    starts = {"".join(t.itertext()) for g in root.iter(SVG + "g") if g.get("class") == "label"
              for t in g.iter(SVG + "text")}
    assert {"blue0 passer", "blue1 receiver", "yellow0 goalkeeper", "yellow1"} <= starts  # tactics; a driven robot
    dots = [c.get("fill") for c in root.iter(SVG + "circle") if c.get("class") == "team-dot"]
    assert sorted(dots) == sorted([TEAM_COLOURS["blue"]] * 2 + [TEAM_COLOURS["yellow"]] * 2)
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    assert {r["name"]: r["role"] for r in data["robots"]}["blue1"] == "receiver"
    assert role_of({"behaviour": "play pass_and_shoot, role shooter (tactics receiver)"}) == "shooter"
    assert role_of({"role": "keeper", "behaviour": "tactic goalkeeper"}) == "keeper"
    assert len({r["colour"] for r in data["robots"]}) == 4
    many = [{"name": f"{t}{i}", "team": t, "id": i} for t in ("blue", "yellow") for i in range(6)]
    colours = list(robot_colours(many).values())
    assert len(set(colours)) == 12 and BALL_COLOUR not in colours and FIELD_COLOUR not in colours
    rgb = [tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for c in colours]
    for i, a in enumerate(rgb):  # far enough apart to tell apart, from the ball and the field (RGB distance; the
        for b in [*rgb[:i], (255, 127, 0), (46, 125, 50)]:  # closest: the yellow team's own yellow to the ball, 58)
            assert sum((x - y) ** 2 for x, y in zip(a, b, strict=True)) ** 0.5 > 55, (a, b)
    assert all(colours[i] == ROBOT_COLOURS["blue"][i] for i in range(6))


def test_no_marker_covers_a_robot_or_a_label_and_every_event_is_listed_in_full(sim_pictures):
    root, _ = sim_pictures
    discs = [next(c for c in m.findall(SVG + "circle") if c.get("r") == "9")
             for m in root.iter(SVG + "g") if m.get("class") == "event"]
    centres = [(float(c.get("cx")), float(c.get("cy"))) for c in discs]
    boxes = []
    for g in root.iter(SVG + "g"):
        if g.get("class") in ("label", "tick-label"):
            r = g.find(SVG + "rect")
            x, y, w, h = (float(r.get(k)) for k in ("x", "y", "width", "height"))
            boxes.append((x, y, x + w, y + h, "".join(g.find(SVG + "text").itertext())))
        c = g.find(SVG + "circle")
        if g.get("class") is None and c is not None and g.find(SVG + "text") is not None:  # an end pose
            cx, cy, r_ = float(c.get("cx")), float(c.get("cy")), float(c.get("r"))
            boxes.append((cx - r_, cy - r_, cx + r_, cy + r_, "".join(g.find(SVG + "text").itertext())))
    assert len(boxes) >= 8
    for x, y in centres:
        for x0, y0, x1, y1, what in boxes:
            nx, ny = min(max(x, x0), x1), min(max(y, y0), y1)  # the box's point nearest the disc's centre
            assert (nx - x) ** 2 + (ny - y) ** 2 >= 9 ** 2, f"a marker at ({x:.0f}, {y:.0f}) covers {what!r}"
    rows: list[str] = []
    for t in root.iter(SVG + "text"):
        if t.get("class") == "event-row":
            rows.append("".join(t.itertext()))
        elif t.get("class") == "event-row-more":
            rows[-1] += " " + "".join(t.itertext()).strip()
    assert not any("..." in r for r in rows)
    events = [e for e in root.iter(SVG + "g") if e.get("class") == "event"]
    titles = ["".join(e.find(SVG + "title").itertext()) for e in events]  # "n. t=... s TEXT"
    for row, title in zip(rows, titles, strict=True):
        text = title.split(" s ", 1)[1]
        assert " ".join(row.split()).endswith(" ".join(text.split())), (row, text)
