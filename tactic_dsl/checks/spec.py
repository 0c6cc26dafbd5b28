"""Robot specs: a scene's `spec` fields and `spec "FILE"`, and the geometry (walls, body radii) checked against."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import field
from pathlib import Path

from .. import syntax as ast
from .. import units
from ..diagnostics import Diagnostics, Span, did_you_mean
from ..lean_dataclass import record
from ..registry import Registry
from ..types import NUMBER, VType
from .common import LENGTH, SPEED, constant

SPEC_FIELDS = {
    "max_speed": SPEED, "max_accel": VType("scalar", units.ACCEL), "max_decel": VType("scalar", units.ACCEL),
    "max_angular_speed": VType("scalar", units.ANGULAR_SPEED),
    "max_angular_accel": VType("scalar", units.ANGULAR_ACCEL), "max_kick_speed": SPEED,
    "max_chip_speed": SPEED,
    "radius": LENGTH, "mass": NUMBER,
}


def check_spec_fields(fields: list[ast.Arg], registry: Registry, diags: Diagnostics) -> dict[str, float]:
    """A scene's `spec name = value, ...`: known fields, constants of their dimension, positive."""
    spec: dict[str, float] = {}
    for a in fields:
        want = SPEC_FIELDS.get(a.name)
        if want is None:
            diags.error("E012", f"unknown robot spec field `{a.name}`", a.name_span,
                        did_you_mean(a.name, SPEC_FIELDS) or f"fields: {', '.join(SPEC_FIELDS)}")
            continue
        if a.sampled or not isinstance(a.value, ast.Expr):
            diags.error("E015", "spec values are constants", a.span)
            continue
        sv = constant(a.value, want, f"`{a.name}`", registry, diags)
        if isinstance(sv, float):
            if sv <= 0:
                diags.error("E017", f"`{a.name}` must be positive", a.value.span)
            spec[a.name] = sv
    return spec


def check_spec_file(file: str, name: str, span: Span, diags: Diagnostics, root: Path | None,
                    geometry: Geometry | None = None) -> tuple[str | None, tuple[float | None, float | None]]:
    """`spec "FILE"`: the path (from the scene file's folder), held to the rule of `use` (a regular .spec file
    inside the project root, E004/E005, at most MAX_FILE_BYTES read) and checked by parsing it (E050) with the
    geometry's spec reader; also the robot and ball radii it gives (None: the default)."""
    import os

    from ..loader import display, project_root, read_source, resolve_use

    importer = Path(os.path.realpath(file))
    real, code, problem, hint = resolve_use(importer, name, root or project_root(importer), (".spec",), "spec")
    if real is None:
        diags.error(code, problem, span, hint)
        return None, (None, None)
    path = display(real)
    text = read_source(real, path, diags, span)
    if text is None:
        return None, (None, None)
    read = (geometry or Geometry.default()).spec_radii
    try:
        radii = read(text, path)
    except ValueError as e:
        problems = getattr(e, "problems", None) or [(1, 1, str(e), None)]
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        diags.error("E050", f"spec file `{name}` cannot be used: {getattr(e, 'path', path)}:{first[0]}:{first[1]}: "
                    f"{first[2]}{more}", span, first[3] or "spec files are described in docs/calibration.md")
        return None, (None, None)
    return path, radii


def _runtime_spec_radii(text: str, path: str) -> tuple[float | None, float | None]:
    """The built-in world's spec reader (runtime.world.spec): the robot and ball radii a spec file gives, or
    its ``SpecFileError`` (a ValueError listing the problems). Imported only for a scene that names a file."""
    from runtime.world.spec import parse_spec_text

    spec = parse_spec_text(text, path)
    return spec.robot.radius, spec.ball.radius


@record(frozen=True)
class Geometry:
    """What the scene checks need of the world: the wall positions (x, y) of each division and the default
    body radii. Handed in by the runtime (``compile_paths(..., geometry=...)``); the default is the runtime's
    own, recorded in ``builtins_table.GEOMETRY`` (a test keeps it current), so checking imports no runtime."""

    walls: dict[str, tuple[float, float]]
    robot_radius: float
    ball_radius: float
    # reads a spec file's text: (robot radius, ball radius), raising ValueError (with ``problems``) when bad
    spec_radii: Callable[[str, str], tuple[float | None, float | None]] = field(
        default=lambda text, path: _runtime_spec_radii(text, path))

    @staticmethod
    def default() -> Geometry:
        from ..builtins_table import GEOMETRY

        return Geometry(dict(GEOMETRY["walls"]), GEOMETRY["robot_radius"], GEOMETRY["ball_radius"])
