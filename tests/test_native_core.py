"""The native core's building blocks give Python's numbers bit for bit: numpy's PCG64 stream and
``Generator.random()``, ``math.hypot`` and float ``%`` (native/src/rng.rs, pymath.rs); and the core choice."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core

native = core.native_module()
needs_native = pytest.mark.skipif(native is None, reason="the native core is not built (pip install -e .)")
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@needs_native
@given(st.integers(0, 2**63), st.integers(0, 50))
@settings(max_examples=200, deadline=None)
def test_pcg64_stream_is_numpys(seed: int, n: int) -> None:
    g = np.random.Generator(np.random.PCG64(seed))
    s = g.bit_generator.state["state"]
    got, after = native.pcg64_random(s["state"], s["inc"], n)
    assert got == [float(v) for v in g.random(n)]
    assert after == g.bit_generator.state["state"]["state"]


@needs_native
@given(floats, floats)
@settings(max_examples=2000, deadline=None)
def test_hypot_is_pythons(x: float, y: float) -> None:
    want = math.hypot(x, y)
    got = native.py_hypot(x, y)
    assert (math.isnan(want) and math.isnan(got)) or got.hex() == want.hex()


@needs_native
def test_hypot_of_subnormals_is_pythons() -> None:
    """Below 2^-1023 CPython 3.11 divides by the largest coordinate (3.12 rescales instead): 20,000 pairs."""
    rng = np.random.default_rng(3)
    for scale in (1e-310, 1e-320, 3e-308):
        for x, y in (rng.standard_normal((5000, 2)) * scale).tolist():
            assert native.py_hypot(x, y).hex() == math.hypot(x, y).hex(), (x, y)


@needs_native
@given(floats, floats.filter(lambda b: b != 0.0))
@settings(max_examples=2000, deadline=None)
def test_float_mod_is_pythons(a: float, b: float) -> None:
    want = a % b
    got = native.py_mod(a, b)
    assert (math.isnan(want) and math.isnan(got)) or got.hex() == want.hex()


def test_resolve_python_and_bad_names() -> None:
    assert core.resolve("python") == "python"
    with pytest.raises(core.CoreError, match="unknown core 'rust'"):
        core.resolve("rust")


@needs_native
def test_resolve_auto_takes_native_when_built(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(core.ENV, "auto")
    assert core.resolve() == "native"
    assert core.resolve("native") == "native"


def test_cli_core_option_sets_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    from tactic_dsl.cli import main

    monkeypatch.delenv(core.ENV, raising=False)
    assert main(["check", "--core", "python", "tactics"]) == 0
    import os

    assert os.environ[core.ENV] == "python"


def test_cli_native_core_missing_is_a_usage_error(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from tactic_dsl.cli import main

    monkeypatch.setattr(core, "native_module", lambda: None)
    monkeypatch.delenv(core.ENV, raising=False)
    assert main(["--core", "native", "check", "tactics"]) == 2
    assert "the native core is not usable" in capsys.readouterr().err


def test_stale_extension_is_refused(tmp_path: Path) -> None:
    """An extension built from other source than the checkout's native/ must not run (editable installs are
    not rebuilt by `git pull`): its stamp differs from the source's CRC as soon as one file changes."""
    crate = tmp_path / "native"
    (crate / "src" / "sub").mkdir(parents=True)
    (crate / "Cargo.toml").write_text("[package]\n")
    (crate / "src" / "lib.rs").write_text("fn a() {}\n")
    (crate / "src" / "sub" / "b.rs").write_text("fn b() {}\n")
    before = core.source_crc(crate)
    (crate / "src" / "sub" / "b.rs").write_text("fn b() { }\n")
    assert before is not None and core.source_crc(crate) not in (None, before)
    assert core.source_crc(tmp_path / "nothing") is None


@needs_native
def test_built_extension_matches_its_source() -> None:
    assert native.source_crc() == core.source_crc(Path(core.__file__).resolve().parent.parent / "native")


@needs_native
def test_first_calls_from_many_threads_all_see_the_extension(monkeypatch: pytest.MonkeyPatch) -> None:
    """A match's team loops ask for the core at once: none may see 'not built' while another is still loading
    it (the second thread got None and raised CoreError mid-match)."""
    import threading
    import time

    monkeypatch.setattr(core, "_tried", False)
    monkeypatch.setattr(core, "_native", None)
    real = core.source_crc

    def slow(src: Path) -> str | None:
        time.sleep(0.05)
        return real(src)

    monkeypatch.setattr(core, "source_crc", slow)
    seen: list[object] = []
    threads = [threading.Thread(target=lambda: seen.append(core.native_module())) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert seen == [native] * 4
