"""Make docs/images/editor.png: what `tactic lsp` answers about a tactic with a typo, drawn as an editor page.

Starts the real server over stdio (tests/lsp_client.py), opens tactics/attacker.tactic with `GetBall`
misspelt, takes the diagnostics it publishes and its hover on `Kick`, colours the text with the extension's
TextMate grammar (editors/vscode/scripts/tokenize.js, needs `npm ci` there), writes an HTML page and has
headless Chromium photograph it. The page is ours, not VS Code's; everything on it is the server's answer.

    python3 editors/screenshot.py [-o docs/images/editor.png]
"""

from __future__ import annotations

import argparse
import html
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from lsp_client import LspClient, doc  # noqa: E402

COLOURS = [("comment", "#6a9955"), ("string", "#ce9178"), ("keyword.other.unit", "#4ec9b0"),
           ("constant.numeric.probability", "#d7ba7d"), ("constant.numeric", "#b5cea8"),
           ("entity.name.function.skill", "#dcdcaa"), ("support.function", "#dcdcaa"),
           ("entity.name.function.state", "#9cdcfe"), ("entity.name.type", "#4ec9b0"), ("storage.type", "#569cd6"),
           ("keyword.control", "#c586c0"), ("keyword.operator.logical", "#569cd6"), ("constant.language", "#569cd6"),
           ("keyword", "#d4d4d4"), ("variable.parameter", "#9cdcfe"), ("support.type", "#4ec9b0")]


def colour(scopes: list[str]) -> str | None:
    for prefix, c in COLOURS:
        if any(s.startswith(prefix) for s in scopes):
            return c
    return None


def markdown(text: str) -> str:
    """The little markdown the server's hover uses: code fences, `code`, lists, paragraphs."""
    out = []
    for block in text.split("\n\n"):
        if block.startswith("```"):
            code = "\n".join(block.split("\n")[1:-1])
            out.append(f'<pre class="sig">{html.escape(code)}</pre>')
            continue
        inline = re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(block))
        inline = re.sub(r"_([^_]+)_$", r"<em>\1</em>", inline)
        if block.startswith("- "):
            items = "".join(f"<li>{x[2:]}</li>" for x in inline.split("\n"))
            out.append(f"<ul>{items}</ul>")
        else:
            out.append(f"<p>{inline}</p>")
    return "".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "images" / "editor.png"))
    args = ap.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("screenshot: needs chromium (apt-get install chromium)", file=sys.stderr)
        return 1
    text = (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8").replace(
        "state get_ball = GetBall()", "state get_ball = GetBal()")
    lines = text.split("\n")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "pyproject.toml").write_text("")
        path = folder / "attacker.tactic"
        path.write_text(text)
        client = LspClient(folder)
        try:
            client.initialize(folder)
            uri = client.open(path)
            diags = client.next_diagnostics(uri)
            kick_line = next(i for i, x in enumerate(lines) if "= Kick(" in x)
            hover = client.result("textDocument/hover", doc(uri, kick_line, lines[kick_line].index("Kick") + 1))
            fixes = {d["range"]["start"]["line"]: client.result("textDocument/codeAction", {
                "textDocument": {"uri": uri}, "range": d["range"], "context": {"diagnostics": [d]}})
                for d in diags}
            client.shutdown()
        finally:
            client.kill()
        tokens = subprocess.run(["node", str(ROOT / "editors" / "vscode" / "scripts" / "tokenize.js"), str(path)],
                                capture_output=True, text=True, check=True).stdout
    by_line: dict[int, list[dict]] = {}
    for t in map(json.loads, tokens.splitlines()):
        by_line.setdefault(t["line"], []).append(t)
    marks = {d["range"]["start"]["line"]: d for d in diags}
    rows = []
    shown = range(0, min(len(lines), 31))
    for i in shown:
        line = lines[i]
        d = marks.get(i)
        parts = []
        for t in by_line.get(i, []):
            piece = html.escape(line[t["start"]:t["end"]])
            c = colour(t["scopes"])
            if d is not None and d["range"]["start"]["character"] <= t["start"] < d["range"]["end"]["character"]:
                piece = f'<span class="squiggle">{piece}</span>'
            parts.append(f'<span style="color:{c}">{piece}</span>' if c else piece)
        rows.append(f'<div class="row"><span class="num">{i + 1}</span><span class="code">{"".join(parts)}</span>'
                    "</div>")
        if d is not None:
            col = d["range"]["start"]["character"]
            msg = html.escape(d["message"]).replace("\n", "<br>")
            rows.append(f'<div class="diag" style="margin-left:{col + 5}ch"><b>{d["code"]}</b> {msg}'
                        + "".join(f'<div class="fix">Quick Fix: {html.escape(a["title"])}</div>' for a in fixes[i])
                        + "</div>")
        if i == kick_line:
            col = lines[kick_line].index("Kick")
            rows.append(f'<div class="hover" style="margin-left:{col + 5}ch">'
                        f'{markdown(hover["contents"]["value"])}</div>')
    page = f"""<!doctype html><html><head><meta charset="utf-8"><style>
body {{ background:#1e1e1e; color:#d4d4d4; font:14px/1.45 "DejaVu Sans Mono", monospace; margin:0; }}
.tab {{ background:#2d2d2d; color:#fff; padding:6px 14px; font-family:"DejaVu Sans", sans-serif; font-size:13px; }}
.row {{ white-space:pre; }} .num {{ color:#858585; display:inline-block; width:4ch; text-align:right;
  margin-right:1ch; }}
.squiggle {{ text-decoration: underline wavy #f14c4c; text-decoration-skip-ink:none; }}
.diag {{ background:#252526; border:1px solid #f14c4c; padding:4px 8px; width:max-content; max-width:80ch;
  font-family:"DejaVu Sans", sans-serif; font-size:13px; margin-top:2px; margin-bottom:2px; }}
.fix {{ color:#3794ff; margin-top:3px; }}
.hover {{ background:#252526; border:1px solid #454545; padding:2px 10px; max-width:88ch;
  font-family:"DejaVu Sans", sans-serif; font-size:13px; margin-bottom:4px; }}
.hover pre.sig {{ color:#dcdcaa; font-family:"DejaVu Sans Mono", monospace; white-space:pre-wrap; }}
.hover code {{ color:#ce9178; }} .hover ul {{ padding-left:18px; margin:4px 0; }} .hover p {{ margin:4px 0; }}
.note {{ color:#858585; font-family:"DejaVu Sans", sans-serif; font-size:12px; padding:6px 14px; }}
</style></head><body><div class="tab">attacker.tactic &mdash; answers of <code>tactic lsp</code></div>
{"".join(rows)}
<div class="note">Rendered from the language server's real diagnostics and hover (JSON-RPC over stdio),
coloured by the extension's TextMate grammar; drawn as a page by editors/screenshot.py, not by VS Code.</div>
</body></html>"""
    with tempfile.TemporaryDirectory() as tmp:
        page_path = Path(tmp) / "editor.html"
        page_path.write_text(page, encoding="utf-8")
        out = Path(args.output).resolve()
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--screenshot={out}", "--window-size=1000,915", page_path.as_uri()],
                       check=True, capture_output=True)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
