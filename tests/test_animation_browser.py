"""The animation page in a real headless browser (Debian's `chromium`, driven by Playwright): it loads without a
console error, plays, pauses on Space (without scrolling), steps a frame and a second with the arrow keys,
opens at `#t=4.2`, and its event list stays beside the field in a 1400 px window. For `tactic sim`, `tactic plan`
and `tactic run` pages alike.

Needs `chromium` (`apt-get install -y chromium`) and the `browser` extra (`playwright`): scripts/setup installs both."""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tactic_dsl.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
CHROMIUM = os.environ.get("TACTIC_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the browser test needs Playwright: pip install -e '.[browser]' (scripts/setup does)")
    if not Path(CHROMIUM).exists():
        pytest.fail(f"no Chromium at {CHROMIUM}: apt-get install -y chromium (scripts/setup does)")
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(str(profile), executable_path=CHROMIUM, headless=True,
                                                    args=FLAGS, viewport={"width": 1400, "height": 1000})
        yield ctx
        ctx.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("pages")
    out = {k: d / f"{k}.html" for k in ("sim", "plan", "run")}
    assert main(["sim", str(EXAMPLES / "pass_and_shoot.scene"), "-q", "--animation", str(out["sim"])]) == 0
    assert main(["plan", str(EXAMPLES / "attacker.scene"), "-q", "--iterations", "400",
                 "--animation", str(out["plan"])]) in (0, 1)
    assert main(["run", str(EXAMPLES / "attacker.scene"), "--lockstep", "--seconds", "2", "--iterations", "30",
                 "--animation", str(out["run"])]) in (0, 1)
    return out


def _open(browser: Any, path: Path, fragment: str = "") -> tuple[Any, list[str]]:
    page = browser.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(path.as_uri() + fragment)
    page.wait_for_function("window.anim !== undefined && document.body.dataset.t !== undefined")
    return page, errors


def _state(page: Any) -> dict[str, Any]:
    return page.evaluate("({t: window.anim.t, frame: window.anim.frame, playing: window.anim.playing, "
                         "frames: window.anim.frames, scroll: window.scrollY, clock: "
                         "document.getElementById('clock').textContent})")


@pytest.mark.parametrize("kind", ["sim", "plan", "run"])
def test_page_loads_plays_pauses_on_space_and_steps(browser, pages, kind):
    page, errors = _open(browser, pages[kind])
    page.set_viewport_size({"width": 1400, "height": 500})  # the page scrolls now: Space must not scroll it
    assert page.evaluate("document.documentElement.scrollHeight") > 500
    s0 = _state(page)
    assert s0["frames"] > 60
    # it plays on opening; on a loaded machine the 2 s run page may have played to its end (and paused) already
    assert s0["playing"] or s0["frame"] == s0["frames"] - 1, s0
    if not s0["playing"]:
        page.keyboard.press("Space")  # from the end, play starts again at the beginning
        s0 = _state(page)
        assert s0["playing"] and s0["frame"] == 0
    page.wait_for_function(f"window.anim.t > {s0['t'] + 0.2}", timeout=10000)  # it plays
    page.keyboard.press("Space")
    s1 = _state(page)
    assert not s1["playing"] and s1["scroll"] == 0  # paused; Space did not scroll the page
    page.wait_for_timeout(400)
    assert _state(page)["t"] == s1["t"]  # stays paused
    page.keyboard.press("ArrowRight")
    assert _state(page)["frame"] == s1["frame"] + 1
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    assert _state(page)["frame"] == s1["frame"] - 1
    page.evaluate("window.anim.seek(D.t[0])")  # a loaded machine may have played the 2 s run past its first second
    before = _state(page)
    assert not before["playing"] and before["t"] == pytest.approx(0.0, abs=0.002)
    page.keyboard.press("Shift+ArrowRight")
    after = _state(page)
    assert after["t"] - before["t"] == pytest.approx(1.0, abs=0.002)
    page.keyboard.press("Shift+ArrowLeft")
    assert _state(page)["t"] == pytest.approx(before["t"], abs=0.002)
    page.keyboard.press("Space")
    assert _state(page)["playing"]
    # every robot's label stays inside the field in every frame (the keeper's was cut off at the right edge)
    outside = page.evaluate("""(() => { const bad = []; const w = D.w, h = D.h;
        for (let i = 0; i < window.anim.frames; i += 5) { window.anim.seek(D.t[i]);
          for (const t of document.querySelectorAll('#bodies g.robot text')) {
            if (t.closest('g').getAttribute('visibility') === 'hidden') continue;
            const b = t.getBBox();
            if (b.x < 0 || b.y < 0 || b.x + b.width > w || b.y + b.height > h) bad.push([D.t[i], t.textContent]);
          } }
        return bad; })()""")
    assert outside == []
    assert errors == []
    page.close()


def test_fragment_opens_at_a_time_and_the_layout_fits_1400_px(browser, pages):
    page, errors = _open(browser, pages["sim"], "#t=4.2")
    s = _state(page)
    assert not s["playing"] and s["t"] == pytest.approx(4.2, abs=1 / 60 + 1e-6) and s["clock"] == "4.20 s"
    page.evaluate("location.hash = '#t=1.5'")
    page.wait_for_function("Math.abs(window.anim.t - 1.5) < 0.02")
    box = page.evaluate("""(() => { const f = document.getElementById('field').getBoundingClientRect();
        const s = document.getElementById('side').getBoundingClientRect();
        const e = document.getElementById('events').getBoundingClientRect();
        return {fr: f.right, ft: f.top, sl: s.left, sr: s.right, st: s.top, et: e.top, w: document.body.scrollWidth};
        })()""")
    assert box["sl"] >= box["fr"] and box["sr"] <= 1400 and box["w"] <= 1400  # beside the field, not below
    assert abs(box["st"] - box["ft"]) < 40 and box["et"] < 1000
    # an event row jumps to its time; the goal shows its banner
    page.locator("#events div", has_text=re.compile("GOAL:")).click()
    s = _state(page)
    assert not s["playing"]
    assert page.evaluate("document.getElementById('banner').getAttribute('visibility')") == "visible"
    assert errors == []
    page.close()


def test_trails_by_default_the_whole_run_on_a_toggle_and_zoom_and_pan(browser, pages):
    """At t the page draws only the past: each path up to t (its last point where the robot or ball is now) and
    the events that happened by t; W (or the checkbox) shows the whole run; the wheel, +/-/0 and dragging zoom
    and pan the field."""
    page, errors = _open(browser, pages["sim"], "#t=2")
    got = page.evaluate("""(() => {
        const k = window.anim.frame, t = window.anim.t;
        const vis = (sel) => [...document.querySelectorAll(sel)].filter((m) => m.getAttribute('visibility') !==
                                                                           'hidden');
        const ball = document.querySelector('#trails polyline[data-robot="ball"]').getAttribute('points')
                       .trim().split(' ');
        const [lx, ly] = ball[ball.length - 1].split(',').map(Number);
        const [bx, by] = [(D.ball[k][0] + D.wx) * D.scale, (D.wy - D.ball[k][1]) * D.scale];
        return {t, whole: window.anim.whole,
                wholeShown: document.getElementById('whole-paths').getAttribute('visibility'),
                shown: vis('#markers g.event').map((m) => parseFloat(m.dataset.t)),
                all: D.events.map((e) => e.t), last: [lx - bx, ly - by], ballPoints: ball.length,
                trails: document.querySelectorAll('#trails polyline.trail').length};
    })()""")
    assert got["t"] == pytest.approx(2.0, abs=1 / 60 + 1e-6) and not got["whole"] and got["wholeShown"] == "hidden"
    assert got["shown"] == pytest.approx([t for t in got["all"] if t <= got["t"] + 1e-3], abs=1e-3)  # the past
    assert len(got["shown"]) < len(got["all"])  # the run has events after 2 s (the shot, the goal)
    assert abs(got["last"][0]) < 0.2 and abs(got["last"][1]) < 0.2  # the ball's trail ends at the ball
    assert got["trails"] >= 3 and got["ballPoints"] > 50

    page.keyboard.press("w")
    whole = page.evaluate("""({whole: window.anim.whole,
        wholeShown: document.getElementById('whole-paths').getAttribute('visibility'),
        trails: document.getElementById('trails').getAttribute('visibility'),
        hidden: [...document.querySelectorAll('#markers g.event')].filter((m) =>
                  m.getAttribute('visibility') === 'hidden').length,
        box: document.getElementById('whole').checked})""")
    assert whole == {"whole": True, "wholeShown": "visible", "trails": "hidden", "hidden": 0, "box": True}
    page.locator("#whole").click()  # the checkbox turns it off again
    assert page.evaluate("window.anim.whole") is False

    full = page.evaluate("window.anim.view")
    page.keyboard.press("+")
    zoomed = page.evaluate("window.anim.view")
    assert zoomed["w"] == pytest.approx(full["w"] / 1.5, rel=1e-3)
    box = page.locator("#field").bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.25, box["y"] + box["height"] * 0.5)
    page.mouse.wheel(0, -100)  # zoom in around the cursor
    wheeled = page.evaluate("window.anim.view")
    assert wheeled["w"] < zoomed["w"]
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.45, box["y"] + box["height"] * 0.5, steps=4)
    page.mouse.up()
    panned = page.evaluate("window.anim.view")
    assert panned["w"] == pytest.approx(wheeled["w"]) and panned["x"] < wheeled["x"]  # dragged right: view left
    assert page.evaluate("document.getElementById('field').getAttribute('viewBox')").startswith(
        f"{panned['x']:.1f} ")
    page.keyboard.press("0")
    assert page.evaluate("window.anim.view") == full
    assert errors == []
    page.close()
