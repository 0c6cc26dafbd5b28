"""How soon `tactic lsp` publishes the diagnostics of an edit (a script, not a test), measured as an editor sees it:
a real client over stdio (tests/lsp_client.py) opens a document, then sends edits that alternately break and
mend a name (`GetBall()` -> `GetBal()`: an unknown skill, E0xx; and back: no diagnostic), and times each edit from
the `didChange` it writes to the `publishDiagnostics` that reflects it. The server runs with its own default
debounce (no `--debounce`), so the figure is what a user gets.

Files: tactics/attacker.tactic (34 lines) and a 2,000-line file of 60 copies of its tactic (edited in the middle).
Prints the median and the worst of ``--edits`` edits per file, in milliseconds (wall clock: run it on an idle
machine for the documented figures; on a loaded one it says how loaded). Goals (issue 27): 100 ms and 200 ms.

Usage: python benchmarks/lsp_latency.py [--edits N] [--root DIR]   (--root: the source tree to run, default this one)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.lsp_client import LspClient  # noqa: E402


def big_file(lines: int = 2000) -> str:
    """Copies of the attacker tactic (renamed attacker0, attacker1, ...) up to ``lines`` lines."""
    src = (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8")
    body = src[src.index("tactic attacker"):]
    parts: list[str] = []
    while sum(p.count("\n") for p in parts) < lines:
        parts.append(body.replace("tactic attacker(", f"tactic attacker{len(parts)}("))
    return "\n".join(parts)


def measure(client: LspClient, path: Path, text: str, edits: int, at: int) -> list[float]:
    """Milliseconds from each edit to its diagnostics; the edit breaks or mends the `GetBall()` nearest ``at``."""
    uri = client.open(path, text)
    client.next_diagnostics(uri)
    i = text.index("GetBall()", at)
    broken = text[:i] + "GetBal()" + text[i + len("GetBall()"):]
    out = []
    for k in range(edits):
        breaking = k % 2 == 0
        new = broken if breaking else text
        t0 = time.perf_counter()
        client.change(uri, new, version=k + 2)
        client.next_diagnostics(uri, accept=lambda ds, b=breaking: any("GetBal" in d["message"] for d in ds) == b)
        out.append((time.perf_counter() - t0) * 1000)
        time.sleep(0.15)  # a typist's pause: each edit is its own check
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edits", type=int, default=20)
    ap.add_argument("--root", type=Path, default=None, help="the source tree whose `tactic lsp` runs")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "pyproject.toml").write_text("")
        small = (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8")
        big = big_file()
        (work / "attacker.tactic").write_text(small, encoding="utf-8")
        (work / "big.tactic").write_text(big, encoding="utf-8")
        client = LspClient(work, debounce=None, root=args.root)
        try:
            client.initialize(work)
            for label, name, text, at in (("tactics/attacker.tactic", "attacker.tactic", small, 0),
                                         (f"{big.count(chr(10)) + 1}-line file", "big.tactic", big, len(big) // 2)):
                ms = measure(client, work / name, text, args.edits, at)
                print(f"{label:24s} diagnostics after an edit: median {statistics.median(ms):6.1f} ms, "
                      f"worst {max(ms):6.1f} ms ({len(ms)} edits)")
            client.shutdown()
        finally:
            client.kill()
    return 0


if __name__ == "__main__":
    sys.exit(main())
