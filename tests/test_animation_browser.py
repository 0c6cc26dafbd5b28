"""The animation page in a real headless browser (Debian's `chromium`, driven by Playwright): it loads without a
console error, plays, pauses on Space (without scrolling), steps a frame and a second with the arrow keys,
opens at `#t=4.2`, and its event list stays beside the field in a 1400 px window. For `tactic sim`, `tactic plan`
and `tactic run` pages alike.

Needs `chromium` (`apt-get install -y chromium`, as .ci/run does) and the `browser` extra (`playwright`)."""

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
        pytest.fail("the browser test needs Playwright: pip install -e '.[browser]' (as .ci/run does)")
    if not Path(CHROMIUM).exists():
        pytest.fail(f"no Chromium at {CHROMIUM}: apt-get install -y chromium (as .ci/run does)")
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
    assert s0["playing"] and s0["frames"] > 60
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
