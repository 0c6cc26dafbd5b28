"""Which core runs the hot path: ``python`` (the reference, always there) or ``native`` (runtime._native, the
Rust extension built by ``pip install -e .``; issue 25). Both give bit-identical results; the native one is
faster. ``auto`` takes native when the extension is importable and says once, on stderr, when it is not.

The choice comes from ``--core`` where a command has it, else the environment variable ``TACTIC_CORE``
(``python``, ``native`` or ``auto``; CI runs the suite once with each).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import zlib
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Literal

__all__ = ["CORES", "Core", "CoreError", "native_module", "resolve"]

Core = Literal["python", "native"]
CORES = ("auto", "python", "native")
ENV = "TACTIC_CORE"

_native: ModuleType | None = None
_LOCK = threading.Lock()
_tried = False
_noticed = False
_why = ""


class CoreError(RuntimeError):
    """``native`` was asked for but the extension is missing or out of date (a usage problem: exit 2)."""


def source_crc(src: Path) -> str | None:
    """CRC-32 of the native core's source as native/build.rs stamps it (Cargo.toml, src/**/*.rs by sorted path),
    or None when ``src`` (the crate folder) is not there (an installed wheel has no source)."""
    if not (src / "Cargo.toml").is_file():
        return None
    files = [src / "Cargo.toml", *(src / "src").rglob("*.rs")]
    crc = 0
    for name, path in sorted((p.relative_to(src).as_posix(), p) for p in files):
        crc = zlib.crc32(name.encode() + b"\0", crc)
        crc = zlib.crc32(path.read_bytes() + b"\0", crc)
    return f"{crc:08x}"


def native_module() -> ModuleType | None:
    """The extension module, or None when it cannot be imported or was built from older source than the
    checkout's native/ (an editable install is not rebuilt by ``git pull``); the reason is kept for the notice."""
    global _tried
    if _tried:
        return _native
    with _LOCK:  # two threads' first calls at once (a match's team loops): the second waits for the first's answer
        if not _tried:
            _load()
            _tried = True
    return _native


def _load() -> None:
    global _native, _why
    try:
        from . import _native as mod  # type: ignore[attr-defined]
    except ImportError as e:
        _why = f"{e}"
        return
    built = getattr(mod, "source_crc", lambda: None)()
    here = source_crc(Path(__file__).resolve().parent.parent / "native")
    if here is not None and built != here:
        _why = "it was built from older source than native/ holds: rebuild it"
    else:
        _native = mod


def resolve(choice: str | None = None) -> Core:
    """The core to use for ``choice`` (``auto``/``python``/``native``; None: ``$TACTIC_CORE``, else auto)."""
    global _noticed
    if choice is None:
        choice = os.environ.get(ENV, "auto") or "auto"
    if choice not in CORES:
        raise CoreError(f"unknown core {choice!r}: use one of {', '.join(CORES)} (--core or ${ENV})")
    if choice == "python":
        return "python"
    if native_module() is not None:
        return "native"
    if choice == "native":
        raise CoreError(f"the native core is not usable ({_why}); build it with `pip install -e .` "
                        "(or scripts/build-native in a work tree), or use --core python")
    if not _noticed:
        _noticed = True
        print(f"tactic: the native core is not usable ({_why}); using the Python core (`pip install -e .` builds it)",
              file=sys.stderr)
    return "python"


@contextlib.contextmanager
def using(core: str | None) -> Iterator[None]:
    """$TACTIC_CORE set to ``core`` inside (None: left as it is), restored after: worlds, controllers and
    planners made inside resolve to it (benchmarks comparing the cores in one process)."""
    old = os.environ.get(ENV)
    if core is not None:
        os.environ[ENV] = core
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(ENV, None)
        else:
            os.environ[ENV] = old
