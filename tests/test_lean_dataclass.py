"""``lean_dataclass.record`` behaves as ``dataclasses.dataclass`` for what the compiler's classes use."""

from __future__ import annotations

import copy
import dataclasses
import pickle
import threading
from dataclasses import field
from typing import Any

import pytest

from tactic_dsl import lean_dataclass
from tactic_dsl.lean_dataclass import record

OPTIONS: list[dict[str, bool]] = [{}, {"frozen": True}, {"frozen": True, "slots": True},
                                  {"frozen": True, "slots": True, "kw_only": True}, {"slots": True}]


def _define(name: str, decorate: Any, options: dict[str, bool]) -> type:
    """A module-level class (so that pickle finds it) made by ``decorate(**options)``."""
    body = {"__annotations__": {"x": "float", "y": "float", "tags": "list[str]", "note": "str"}, "y": 0.0,
            "tags": field(default_factory=list), "note": field(default="", compare=False, repr=False),
            "__module__": __name__, "__qualname__": name}
    cls: type = decorate(**options)(type(name, (), body))
    globals()[name] = cls
    return cls


PAIRS = [(_define(f"Rec{i}", record, o), _define(f"Dc{i}", dataclasses.dataclass, o), o)
         for i, o in enumerate(OPTIONS)]


@pytest.mark.parametrize(("rec", "dc", "options"), PAIRS, ids=lambda x: ",".join(x) if isinstance(x, dict) else "")
def test_a_record_acts_as_the_dataclass_it_stands_for(rec: Any, dc: Any, options: dict[str, bool]) -> None:
    args: dict[str, Any] = {"x": 1.0, "tags": ["a"], "note": "n"}
    a, b = rec(**args), dc(**args)
    assert repr(a).removeprefix(rec.__name__) == repr(b).removeprefix(dc.__name__) == "(x=1.0, y=0.0, tags=['a'])"
    assert [f.name for f in dataclasses.fields(a)] == ["x", "y", "tags", "note"]
    assert dataclasses.asdict(a) == dataclasses.asdict(b)
    assert a == rec(**args | {"note": "other"}) and a != rec(**args | {"y": 2.0}) and a != b  # another class
    assert rec(x=1.0).tags == [] and rec(x=1.0).tags is not rec(x=1.0).tags  # a fresh default each time
    if not options.get("kw_only"):
        assert rec(3.0, 4.0) == rec(x=3.0, y=4.0)
    else:
        with pytest.raises(TypeError):
            rec(3.0)
    with pytest.raises(TypeError):
        rec(y=1.0)  # x is required
    with pytest.raises(TypeError):
        rec(x=1.0, z=2.0)
    assert dataclasses.replace(a, y=5.0) == rec(**args | {"y": 5.0})
    assert pickle.loads(pickle.dumps(a)) == a and copy.deepcopy(a) == a
    if options.get("frozen"):
        with pytest.raises(dataclasses.FrozenInstanceError):
            a.x = 2.0
        with pytest.raises(dataclasses.FrozenInstanceError):
            del a.x
        assert hash(rec(x=1.0, tags=("t",))) == hash(dc(x=1.0, tags=("t",)))
    else:
        a.x = 2.0
        assert a.x == 2.0
        with pytest.raises(TypeError):
            hash(a)
    if options.get("slots"):
        assert not hasattr(a, "__dict__")


def test_inheritance_post_init_and_an_own_init() -> None:
    @record
    class Base:
        span: int

    @record
    class Child(Base):
        name: str
        seen: list[str] = field(default_factory=list, init=False)

        def __post_init__(self) -> None:
            self.seen.append(self.name)

    @record
    class Own:
        v: int

        def __init__(self, text: str) -> None:
            self.v = int(text)

    assert Child(1, "c") == Child(span=1, name="c") and Child(1, "c").seen == ["c"]
    assert repr(Child(1, "c")) == "test_inheritance_post_init_and_an_own_init.<locals>.Child(span=1, name='c', " \
        "seen=['c'])"
    assert Own("7").v == 7


def test_the_first_records_of_several_threads_are_all_made() -> None:
    made: list[object] = []

    @record(frozen=True, slots=True)
    class Late:
        a: int
        b: int = 2

    assert Late in lean_dataclass._PENDING
    threads = [threading.Thread(target=lambda i=i: made.append(Late(i))) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(x.a for x in made) == list(range(8)) and Late not in lean_dataclass._PENDING  # type: ignore[attr-defined]


def test_equality_is_the_dataclass_tuple_equality() -> None:
    nan = float("nan")
    rec, dc = PAIRS[1][0], PAIRS[1][1]  # frozen
    for a, b in [((1.0, [1]), (1.0, [1])), ((nan, []), (nan, [])), ((1.0, [nan]), (1.0, [nan])),
                 ((1.0, []), (2.0, [])), ((0.0, []), (-0.0, []))]:
        assert (rec(x=a[0], tags=a[1]) == rec(x=b[0], tags=b[1])) == (dc(x=a[0], tags=a[1]) == dc(x=b[0], tags=b[1]))
    same = rec(x=float("nan"))
    assert same == same and rec(x=float("nan")) != rec(x=float("nan"))
