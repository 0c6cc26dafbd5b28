"""Make docs/images/editor.png: `tactic lsp` answering about tactics/attacker.tactic with `GetBall` misspelt.

Two ways, both with the real server:

- ``--editor nvim`` (default): a real editor. Neovim (apt-get install neovim tmux) runs headless in a tmux
  pane with its built-in LSP client started on `python3 -m tactic_dsl lsp`; once the E010 diagnostic is shown,
  the cursor goes to `Kick` and asks for hover; the pane (with its colours) is captured, turned into HTML and
  photographed by headless Chromium. A few syntax rules for Neovim are set here (Neovim has no tactic syntax).
- ``--editor page``: the server's diagnostics and hover over JSON-RPC (tests/lsp_client.py) drawn as a page,
  coloured by the VS Code extension's TextMate grammar (editors/vscode/scripts/tokenize.js; `npm ci` there).

    python3 editors/screenshot.py [--editor nvim|page] [-o docs/images/editor.png]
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


def typo_text() -> str:
    return (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8").replace(
        "state get_ball = GetBall()", "state get_ball = GetBal()")


def page_screenshot(output: str, chromium: str) -> None:
    text = typo_text()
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
    photograph(page, output, chromium, "1000,915")


def photograph(page: str, output: str, chromium: str, size: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        page_path = Path(tmp) / "editor.html"
        page_path.write_text(page, encoding="utf-8")
        out = Path(output).resolve()
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--screenshot={out}", f"--window-size={size}", page_path.as_uri()],
                       check=True, capture_output=True)


NVIM_INIT = r"""
vim.o.termguicolors = true
vim.o.number = true
vim.o.swapfile = false
vim.o.shortmess = vim.o.shortmess .. "I"
vim.o.hlsearch = false
vim.o.signcolumn = "yes"
vim.cmd("colorscheme desert")
vim.cmd("syntax on")
vim.cmd("highlight SignColumn guibg=NONE")
vim.cmd("highlight NormalFloat guibg=#1c1c1c guifg=#e4e4e4")
vim.cmd("highlight FloatBorder guibg=#1c1c1c guifg=#909090")
vim.cmd([[autocmd BufRead,BufNewFile *.tactic,*.scene setfiletype tactic]])
vim.cmd([[autocmd FileType tactic syntax match tacticComment "#.*$"]])
vim.cmd([[autocmd FileType tactic syntax keyword tacticKeyword tactic state start when after otherwise]])
vim.cmd([[autocmd FileType tactic syntax keyword tacticKeyword success failure not and or done use play role scene]])
vim.cmd([[autocmd FileType tactic syntax match tacticUnit "\v<[0-9.]+\s*(m/s|deg|m|s)>"]])
vim.cmd("highlight link tacticComment Comment")
vim.cmd("highlight link tacticKeyword Statement")
vim.cmd("highlight link tacticUnit Number")
vim.diagnostic.config({ virtual_text = true, signs = true, underline = true })
vim.lsp.handlers["textDocument/hover"] = vim.lsp.with(vim.lsp.handlers.hover, { border = "single" })
function StartTactic()
  local id = vim.lsp.start_client({ name = "tactic", cmd = { "python3", "-m", "tactic_dsl", "lsp" },
                                    root_dir = vim.fn.getcwd() })
  vim.lsp.buf_attach_client(0, id)
end
vim.cmd([[autocmd FileType tactic lua StartTactic()]])
"""

_SGR = re.compile(r"\x1b\[([0-9;:]*)m")


def ansi_html(screen: str) -> str:
    """tmux's capture (-e) of a pane as HTML spans: 24-bit and 256 colours, bold, underline, reverse."""
    fg = bg = None
    bold = under = rev = False
    out = []
    for line in screen.split("\n"):
        pos = 0
        for m in [*_SGR.finditer(line), None]:
            chunk = line[pos:m.start()] if m else line[pos:]
            if chunk:
                f, b = (bg or "#333333", fg or "#ffffff") if rev else (fg, bg)
                style = (f"color:{f};" if f else "") + (f"background:{b};" if b else "") + \
                    ("font-weight:bold;" if bold else "") + ("text-decoration:underline wavy #ff4040;" if under else "")
                out.append(f'<span style="{style}">{html.escape(chunk)}</span>' if style else html.escape(chunk))
            if m is None:
                break
            pos = m.end()
            codes = [c for c in re.split("[;:]", m.group(1))] or ["0"]
            i = 0
            while i < len(codes):
                c = int(codes[i] or 0)
                if c == 0:
                    fg = bg = None
                    bold = under = rev = False
                elif c == 1:
                    bold = True
                elif c == 4:
                    under = True
                elif c == 7:
                    rev = True
                elif c in (22,):
                    bold = False
                elif c == 24:
                    under = False
                elif c == 27:
                    rev = False
                elif c in (38, 48, 58) and i + 1 < len(codes):
                    if codes[i + 1] == "2" and i + 4 < len(codes):
                        colour = "#" + "".join(f"{int(x or 0):02x}" for x in codes[i + 2:i + 5])
                        i += 4
                    else:
                        colour = _XTERM[int(codes[i + 2] or 0) % 16] if i + 2 < len(codes) else None
                        i += 2
                    if c == 38:
                        fg = colour
                    elif c == 48:
                        bg = colour
                elif c == 39:
                    fg = None
                elif c == 49:
                    bg = None
                elif 30 <= c <= 37 or 90 <= c <= 97:
                    fg = _XTERM[(c - 30) if c < 90 else (c - 82)]
                elif 40 <= c <= 47 or 100 <= c <= 107:
                    bg = _XTERM[(c - 40) if c < 100 else (c - 92)]
                i += 1
        out.append("\n")
    return "".join(out)


_XTERM = ["#000000", "#cd0000", "#00cd00", "#cdcd00", "#0000ee", "#cd00cd", "#00cdcd", "#e5e5e5",
          "#7f7f7f", "#ff0000", "#00ff00", "#ffff00", "#5c5cff", "#ff00ff", "#00ffff", "#ffffff"]


def nvim_screenshot(output: str, chromium: str) -> None:
    import os
    import time

    for tool in ("nvim", "tmux"):
        if shutil.which(tool) is None:
            raise SystemExit(f"screenshot: needs {tool} (apt-get install neovim tmux)")
    session = f"tactic-shot-{os.getpid()}"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "pyproject.toml").write_text("")
        (folder / "attacker.tactic").write_text(typo_text())
        (folder / "init.lua").write_text(NVIM_INIT)
        env = f"PYTHONPATH={ROOT}"
        subprocess.run(["tmux", "new-session", "-d", "-s", session, "-x", "112", "-y", "40", "-c", str(folder),
                        f"{env} nvim -u {folder / 'init.lua'} attacker.tactic"], check=True)
        try:
            def screen(escapes: bool = False) -> str:
                return subprocess.run(["tmux", "capture-pane", "-t", session, "-p", *(["-e"] if escapes else [])],
                                      capture_output=True, text=True, check=True).stdout

            def wait_for(text: str) -> None:
                for _ in range(300):  # at most 30 s
                    if text in screen():
                        return
                    time.sleep(0.1)
                raise SystemExit(f"screenshot: `{text}` never appeared in Neovim:\n{screen()}")

            wait_for("unknown skill `GetBal`")
            kick = next(i for i, x in enumerate(typo_text().split("\n")) if "= Kick(" in x) + 1
            for keys in (f":{kick}", "/Kick", ":lua vim.lsp.buf.hover()"):
                subprocess.run(["tmux", "send-keys", "-t", session, keys, "Enter"], check=True)
                time.sleep(0.3)
            wait_for("Kick(target: point")
            subprocess.run(["tmux", "send-keys", "-t", session, ":echo ''", "Enter"], check=True)
            time.sleep(0.3)
            captured = screen(escapes=True)
        finally:
            subprocess.run(["tmux", "send-keys", "-t", session, ":qa!", "Enter"], check=False)
            time.sleep(0.5)
            subprocess.run(["tmux", "kill-session", "-t", session], check=False, capture_output=True)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><style>
body {{ background:#333333; color:#ffffff; margin:0; }}
pre {{ font:14px/1.2 "DejaVu Sans Mono", monospace; margin:8px; }}
</style></head><body><pre>{ansi_html(captured.rstrip(chr(10)))}</pre></body></html>"""
    photograph(page, output, chromium, "1040,690")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--editor", choices=["nvim", "page"], default="nvim")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "images" / "editor.png"))
    args = ap.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("screenshot: needs chromium (apt-get install chromium)", file=sys.stderr)
        return 1
    (nvim_screenshot if args.editor == "nvim" else page_screenshot)(args.output, chromium)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
