"""Skill functions made from fixed text with constants filled in (``source_function``): the compiled tactics
write such a function's text (``__tactic_source__``) into a state's own function (runtime.stp.codegen)."""

from __future__ import annotations

from typing import Any

from ...world.types import RobotAction
from .common import (
    _PI,
    _TAU,
    DT,
    I_ANG_ZONE,
    I_POS_ZONE,
    KI_ANG,
    KI_POS,
    KP_ANG,
    KP_POS,
    _atan2,
    _copysign,
    _hypot,
    _new,
    _sqrt,
)
from .pose import _I_ANG_LIM, _I_POS_CAP, PI


def source_function(text: str, name: str) -> Any:
    """The function ``name`` defined by ``text`` (fixed text of this module with constants filled in, nothing from
    any file), in a namespace of this module's helpers; the text is kept as its ``__tactic_source__``."""
    key = (text, name)
    fn = _SOURCE_FUNCTIONS.get(key)
    if fn is None:
        ns = dict(_TEMPLATE_NS)
        exec(compile(text, f"<skills {name}>", "exec"), ns)
        fn = _SOURCE_FUNCTIONS[key] = ns[name]
        fn.__tactic_source__ = text
    return fn


_SOURCE_FUNCTIONS: dict[tuple[str, str], Any] = {}  # made once per text (they keep nothing between calls)


# what the functions made from this module's templates (source_function) read besides their own names
_TEMPLATE_NS: dict[str, Any] = {
    "__builtins__": {"abs": abs}, "_hypot": _hypot, "_sqrt": _sqrt, "_atan2": _atan2, "_copysign": _copysign,
    "_new": _new, "RobotAction": RobotAction, "PI": PI, "DT": DT, "KP_POS": KP_POS, "KI_POS": KI_POS,
    "I_POS_ZONE": I_POS_ZONE, "_I_POS_CAP": _I_POS_CAP, "KP_ANG": KP_ANG, "KI_ANG": KI_ANG, "I_ANG_ZONE": I_ANG_ZONE,
    "_I_ANG_LIM": _I_ANG_LIM, "_PI": _PI, "_TAU": _TAU}
