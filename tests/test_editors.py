"""The editor set-ups the docs give, run for real: Neovim (Debian's, 0.7) with editors/neovim/tactic.lua starts
`tactic lsp` for a .tactic buffer and shows its diagnostic, and the diagnostic of an edit made in the buffer.
Needs `nvim` (scripts/setup installs Debian's neovim)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = ROOT / "editors" / "neovim" / "tactic.lua"
ATTACKER = (ROOT / "tactics" / "attacker.tactic").read_text(encoding="utf-8")
HANG = 60  # seconds: a guard against a hung editor, never a speed limit

PROBE = """
local function wait_for(pred)
  if not vim.wait(HANG_MS, pred, 10) then io.stdout:write("TIMEOUT\\n") vim.cmd("cquit 3") end
end
local function show(tag)
  for _, d in ipairs(vim.diagnostic.get(0)) do
    io.stdout:write(string.format("%s %d:%d %s\\n", tag, d.lnum + 1, d.col + 1, d.message:gsub("\\n", " | ")))
  end
end
wait_for(function() return #vim.diagnostic.get(0) > 0 end)
show("open")
io.stdout:write("filetype " .. vim.bo.filetype .. "\\n")
-- the edit: mend the skill's name and break a state's target, as a user would type it
local lines = vim.api.nvim_buf_get_lines(0, 0, -1, false)
for i, l in ipairs(lines) do
  lines[i] = l:gsub("GetBal%(%)", "GetBall()"):gsub("when done %-> kick_goal", "when done -> kick_gaol")
end
vim.api.nvim_buf_set_lines(0, 0, -1, false, lines)
wait_for(function()
  local ds = vim.diagnostic.get(0)
  return #ds > 0 and ds[1].message:find("kick_gaol", 1, true) ~= nil
end)
show("edit")
vim.cmd("qa!")
""".replace("HANG_MS", str(HANG * 1000))


@pytest.fixture()
def nvim() -> str:
    exe = shutil.which("nvim")
    if exe is None:
        pytest.fail("no nvim: apt-get install -y neovim (scripts/setup does)")
    return exe


def test_neovim_with_the_documented_setup_shows_the_diagnostics_of_open_and_of_an_edit(nvim: str,
                                                                                       tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "attacker.tactic").write_text(ATTACKER.replace("GetBall()", "GetBal()"), encoding="utf-8")
    (tmp_path / "probe.lua").write_text(PROBE, encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    bin_dir = tmp_path / "bin"  # `tactic` as the plugin calls it, from this source tree
    bin_dir.mkdir()
    (bin_dir / "tactic").write_text(f"#!/bin/sh\nexec {shutil.which('python3') or 'python3'} -m tactic_dsl \"$@\"\n")
    (bin_dir / "tactic").chmod(0o755)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    proc = subprocess.run([nvim, "--headless", "-n", "-i", "NONE", "-u", str(PLUGIN), "attacker.tactic",
                           "-c", "luafile probe.lua"], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=HANG * 3)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    line = ATTACKER.split("\n").index("  state get_ball = GetBall() {") + 1
    assert f"open {line}:20 unknown skill `GetBal` | help: did you mean `GetBall`?" in out
    assert "filetype tactic" in out
    edit = [x for x in out.splitlines() if x.startswith("edit ")]
    assert len(edit) == 1 and "kick_gaol" in edit[0] and "GetBal" not in edit[0], out
