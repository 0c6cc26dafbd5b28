"""A body pair touching through several arbiters (a ball or robot in a field corner or a goal's corner) reports
one contact whose normal and impulse do not depend on the order Chipmunk's contact cache lists the arbiters in:
that order follows memory addresses, so it differs between processes, and the same seed must give the same run."""

import itertools

from hypothesis import given
from hypothesis import strategies as st

from runtime.world.physics import _canonical_pair

finite = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)
arbiter = st.tuples(st.floats(min_value=0.0, max_value=5.0), finite, finite, st.booleans())


@given(st.lists(arbiter, min_size=2, max_size=4), st.booleans(), st.floats(min_value=0.0, max_value=3.0))
def test_contact_of_a_pair_is_the_same_for_every_order_of_its_arbiters(arbs, ja_lo, start):
    results = set()
    for order in itertools.permutations(range(len(arbs))):
        imps: list[float] = []
        flts: list[float] = []
        entries = []
        for slot, i in enumerate(order):
            imp, nx, ny, flip = arbs[i]
            imps.append(imp)
            flts.extend((0.0, 0.0, nx, ny))
            entries.append((slot, flip))
        (pos, flip), *more = entries
        results.add(_canonical_pair(pos, flip, more, ja_lo, imps, flts, start))
    assert len(results) == 1


def test_two_arbiters_keep_the_sum_and_take_the_least_normal_seen_from_the_lower_body():
    imps = [0.25, 0.5]
    flts = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    # seen from the lower-index body the normals are (1, 0) and (0, 1): the least is (0, 1)
    assert _canonical_pair(0, False, [(1, False)], True, imps, flts) == (0.75, 0.0, 1.0)
    # the row's first body is the higher-index one: seen from the lower they are (-1, 0) and (0, -1)
    assert _canonical_pair(0, False, [(1, False)], False, imps, flts) == (0.75, 1.0, 0.0)
    # an arbiter listed b -> a is turned into the row's frame before the choice
    assert _canonical_pair(0, True, [(1, False)], True, imps, flts) == (0.75, -1.0, -0.0)
