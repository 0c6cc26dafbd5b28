"""How soon a real Neovim shows the diagnostic of an edit (a script, not a test): Neovim under tmux with the
documented set-up (editors/neovim/tactic.lua) opens a copy of tactics/attacker.tactic, and each edit, typed as
keys (`:%s/GetBall()/GetBal()/` and back), is timed from its Enter to the screen showing (or no longer showing)
the diagnostic's virtual text `unknown skill`, read with `tmux capture-pane` every 5 ms.

Needs nvim and tmux (scripts/setup installs Neovim; tmux: apt-get install tmux). Prints the median and the worst
of ``--edits`` edits in milliseconds (wall clock; includes tmux's and Neovim's own part). Goal (issue 27): 100 ms.

Usage: python benchmarks/neovim_latency.py [--edits N] [--file PATH] [--root DIR]   (--root: the source tree whose
`tactic lsp` runs, default this one)
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARK = "unknown skill"


def screen(session: str) -> str:
    return subprocess.run(["tmux", "capture-pane", "-p", "-t", session], capture_output=True, text=True,
                          check=True).stdout


def wait_for(session: str, shown: bool, timeout: float = 30.0) -> float:
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout:
        if (MARK in screen(session)) == shown:
            return time.perf_counter()
        time.sleep(0.005)
    raise SystemExit(f"no {'diagnostic' if shown else 'clearing'} within {timeout:.0f} s:\n{screen(session)}")


def keys(session: str, *k: str) -> None:
    subprocess.run(["tmux", "send-keys", "-t", session, *k], check=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edits", type=int, default=20)
    ap.add_argument("--file", type=Path, default=ROOT / "tactics" / "attacker.tactic")
    ap.add_argument("--root", type=Path, default=ROOT)
    args = ap.parse_args()
    for tool in ("nvim", "tmux"):
        if shutil.which(tool) is None:
            raise SystemExit(f"{tool} is not installed (apt-get install neovim tmux)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "pyproject.toml").write_text("")
        text = args.file.read_text(encoding="utf-8")
        if "GetBall()" not in text:
            raise SystemExit(f"{args.file} has no `GetBall()` to break")
        (work / "edit.tactic").write_text(text.replace("GetBall()", "GetBal()", 1), encoding="utf-8")
        session = f"tactic-nvim-{os.getpid()}"
        env = f"PYTHONPATH={args.root}"
        subprocess.run(["tmux", "new-session", "-d", "-s", session, "-x", "200", "-y", "50", "-c", str(work),
                        f"env {env} nvim -u {ROOT / 'editors' / 'neovim' / 'tactic.lua'} edit.tactic"], check=True)
        try:
            wait_for(session, True, 60.0)  # the server started and checked the file
            print(f"Neovim shows: {next(x.strip() for x in screen(session).splitlines() if MARK in x)}")
            ms = []
            for k in range(args.edits):
                mend = k % 2 == 0
                cmd = ":%s/GetBal()/GetBall()/" if mend else ":%s/GetBall()/GetBal()/"
                keys(session, "Escape")
                keys(session, cmd)
                t0 = time.perf_counter()
                keys(session, "Enter")
                ms.append((wait_for(session, not mend) - t0) * 1000)
                time.sleep(0.2)
            print(f"{args.file.name}: diagnostic shown or cleared after an edit: median {statistics.median(ms):.1f} ms,"
                  f" worst {max(ms):.1f} ms ({len(ms)} edits, Neovim {nvim_version()})")
        finally:
            subprocess.run(["tmux", "kill-session", "-t", session], check=False)
    return 0


def nvim_version() -> str:
    return subprocess.run(["nvim", "--version"], capture_output=True, text=True).stdout.split("\n")[0]


if __name__ == "__main__":
    sys.exit(main())
