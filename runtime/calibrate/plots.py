"""One picture per fit of `tactic calibrate` (matplotlib, the ``calibrate`` extra): measured samples against the
fitted model, so a person can judge each fit."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from .fits import Fit

__all__ = ["write_plots"]


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def write_plots(fits: list[Fit], folder: str | Path) -> list[Path]:
    """Write ``<folder>/<fit>.png`` for every fit that has plot data; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for f in fits:
        p: dict[str, Any] = f.plot
        if not p:
            continue
        fig, ax = plt.subplots(figsize=(7, 4.2), dpi=100)
        kind = p.get("kind")
        if kind == "step":
            for lab, t, s, m in p["runs"]:
                ax.plot(t, s, ".", ms=2, label=f"{lab}: vision")
                ax.plot(t, m, "-", lw=1, label=f"{lab}: model")
            ax.set_xlabel("time since the first command (s)")
            ax.set_ylabel(f"distance ({p.get('unit', 'm')})")
        elif kind == "ball":
            for v0, t, s, m in p["shots"]:
                t0 = t[0] if len(t) else 0.0
                ax.plot(t - t0, s - s[0], ".", ms=2, label=f"{v0:g} m/s: vision")
                ax.plot(t - t0, m - s[0], "-", lw=1, label=f"{v0:g} m/s: model")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("distance along the shot (m)")
        elif kind == "hold":
            ax.plot(p["t"] - p["t"][0], p["d"], ".", ms=3, label="ball distance from the robot centre")
            ax.axhline(p["hold"], color="k", lw=1, label=f"fit {p['hold']:.4f} m")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("m")
        elif kind == "turn":
            ws = [w for w, _ in p["trials"]]
            ok = [1 if k else 0 for _, k in p["trials"]]
            ax.plot(ws, ok, "o")
            ax.axvline(p["w"], color="k", lw=1, label=f"threshold {p['w']:.2f} rad/s")
            ax.set_yticks([0, 1], ["lost", "kept"])
            ax.set_xlabel("turn rate with the ball (rad/s)")
        else:
            plt.close(fig)
            continue
        ax.set_title(f"{f.name}: {f.value:.4g} {f.unit} (residual {f.residual:.3g} {f.residual_unit}, "
                     f"{f.samples} samples)", fontsize=9)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"{_slug(f.name)}.png"
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}.png")
        fig.savefig(tmp)
        plt.close(fig)
        os.replace(tmp, path)
        written.append(path)
    return written
