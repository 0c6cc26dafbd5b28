"""The native field and regions (native/src/field.rs) are runtime/world/field.py's, bit for bit: the regions'
numbers, membership with any margin, anchors, and draws from numpy's PCG64 stream."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.world.field import REGION_NAMES, Circle, Field, Rect, Segment

native: Any = core.native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the native core is not built (scripts/build-native)")
FIELDS = {"A": Field.division("A"), "B": Field.division("B"), "odd": Field(length=7.3, width=5.1, goal_width=0.9,
                                                                          defense_depth=0.7, center_radius=0.45)}
coord = st.floats(-8.0, 8.0, allow_nan=False, width=64)
margin = st.one_of(st.just(0.0), st.floats(-0.5, 0.5, width=64), st.floats(0.0, 1e-8))


def _numbers(r: object) -> tuple[str, list[float]]:
    if isinstance(r, Rect):
        a = r.anchor_point or (math.nan, math.nan)
        return "Rect", [r.x0, r.y0, r.x1, r.y1, *a]
    if isinstance(r, Circle):
        return "Circle", [r.cx, r.cy, r.r]
    assert isinstance(r, Segment)
    return "Segment", [r.x0, r.y0, r.x1, r.y1]


def _hex(v: list[float]) -> list[str]:
    return [x.hex() for x in v]


@pytest.mark.parametrize("div", sorted(FIELDS))
def test_regions_read_and_computed_are_pythons(div: str) -> None:
    f = FIELDS[div]
    want = [(n, *_numbers(f.regions[n])) for n in REGION_NAMES]
    for nf in (native.NativeField(f), native.NativeField.computed(f)):
        got = nf.regions()
        assert [(n, k, _hex(v)) for n, k, v in got] == [(n, k, _hex(v)) for n, k, v in want]
        assert (nf.wall_x, nf.wall_y) == (f.wall_x, f.wall_y)


@given(st.sampled_from(sorted(FIELDS)), st.sampled_from(REGION_NAMES), coord, coord, margin)
@settings(max_examples=3000, deadline=None)
def test_contains_and_anchor_are_pythons(div: str, name: str, x: float, y: float, m: float) -> None:
    f = FIELDS[div]
    nf = native.NativeField(f)
    region = f.regions[name]
    assert nf.contains(name, x, y, m) is region.contains(x, y, m)
    # near the boundary too: the point snapped onto the region's anchor line
    ax, ay = region.anchor
    assert nf.contains(name, ax, y, m) is region.contains(ax, y, m)
    assert _hex(list(nf.anchor(name))) == _hex(list(region.anchor))


@given(st.sampled_from(REGION_NAMES), st.integers(0, 2**32))
@settings(max_examples=300, deadline=None)
def test_samples_are_pythons(name: str, seed: int) -> None:
    f = FIELDS["A"]
    g = np.random.Generator(np.random.PCG64(seed))
    s = g.bit_generator.state["state"]
    got, after = native.NativeField(f).sample(name, s["state"], s["inc"], 5)
    want = [f.regions[name].sample(g) for _ in range(5)]
    assert [_hex(list(p)) for p in got] == [_hex(list(p)) for p in want]
    assert after == g.bit_generator.state["state"]["state"]


def test_unknown_region_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match='unknown region "goal".*own_goal'):
        native.NativeField(Field()).anchor("goal")
