"""`skill NAME = primitive(...)`: configured skills (aliases of a primitive with some arguments given)."""

from __future__ import annotations

from .. import model as m
from ..diagnostics import Diagnostics, did_you_mean
from ..exprs import Scope
from ..lean_dataclass import record
from ..registry import Registry, SkillSig
from .common import check_skill_args
from .use import Symbols


@record
class SkillAlias:
    sig: SkillSig
    args: dict[str, m.Value | m.Sample]


def check_skill_defs(sym: Symbols, registry: Registry, diags: Diagnostics) -> dict[str, SkillAlias]:
    out: dict[str, SkillAlias] = {}
    for name, (_file, sd) in sym.skills.items():
        if sd.name in registry.skills:
            diags.error("E011", f"`{name}` is already a primitive skill", sd.name_span, "choose another name")
            continue
        sig = registry.skills.get(sd.primitive)
        if sig is None:
            diags.error("E010", f"unknown skill `{sd.primitive}`", sd.primitive_span,
                        did_you_mean(sd.primitive, registry.skills)
                        or "a configured skill is built from a primitive skill (see docs/skills.md)")
            continue
        args = check_skill_args(sig, sd.args, Scope(registry, where="in a skill definition"), sd.span, diags,
                                require=False)
        if args is not None:
            out[name] = SkillAlias(sig, args)
    return out
