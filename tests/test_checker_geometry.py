"""The scene checks use the geometry they are handed (checks.Geometry) and the bodies' sizes the run will give
them: a spec file's robot and ball radii, the scene's `spec radius` for our robots."""

from __future__ import annotations

from pathlib import Path

from tactic_dsl import compile_paths
from tactic_dsl.checks import Geometry

SCENE = """tactic t() {{
  start a
  state a = Stop() {{ after 1 s -> a }}
}}
scene s {{
  {spec}
  ball at (1 m, 1 m)
  robot 0 at (0 m, 0 m) runs t()
  opponent 0 at (0.2 m, 0 m)
}}
"""


def codes(tmp_path: Path, spec: str, **kw: object) -> list[str]:
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "wide.spec").write_text("[robot]\nradius = 0.11\n")
    f = tmp_path / "s.tactic"
    f.write_text(SCENE.format(spec=spec))
    return [d.code for d in compile_paths([f], **kw).diagnostics]  # type: ignore[arg-type]


def test_robots_are_as_wide_as_the_spec_file_makes_them(tmp_path: Path) -> None:
    assert codes(tmp_path, "") == []  # 0.2 m apart, 0.18 m wide by default
    assert codes(tmp_path, 'spec "wide.spec"') == ["E044"]  # 0.22 m wide with the file's radius
    assert codes(tmp_path, "spec radius = 0.1 m") == []  # ours 0.1 + theirs 0.09 < 0.2
    assert codes(tmp_path, "spec radius = 0.12 m") == ["E044"]


def test_the_checker_uses_the_geometry_handed_in(tmp_path: Path) -> None:
    small = Geometry({"A": (1.0, 1.0), "B": (0.9, 0.9)}, 0.09, 0.0215)
    assert codes(tmp_path, "", geometry=small) == ["E043"]  # the ball at (1 m, 1 m) is outside these walls
    seen = []

    def reader(text: str, path: str) -> tuple[float | None, float | None]:
        seen.append(path)
        return 0.05, None

    thin = Geometry({"A": (6.3, 4.8), "B": (4.8, 3.3)}, 0.09, 0.0215, spec_radii=reader)
    assert codes(tmp_path, 'spec "wide.spec"', geometry=thin) == []  # the reader's 0.05 m, not the file's 0.11 m
    assert len(seen) == 1 and seen[0].endswith("wide.spec")
