"""Start the league's ssl-game-controller on loopback (for tests and ``tactic match --gc auto``).

The binary is looked up as ``$SSL_GAME_CONTROLLER``, then ``ssl-game-controller`` on PATH, then in
``$(go env GOPATH)/bin`` (where ``go install`` puts it: ``.ci/run`` installs it there). Every port is bound to
127.0.0.1 (the referee messages are sent to a loopback UDP port, not the multicast group), so tests never
disturb a real network or each other.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

GC_BINARY = "ssl-game-controller"


def find_game_controller() -> str | None:
    """The path of the ssl-game-controller binary, or None when it is not installed."""
    env = os.environ.get("SSL_GAME_CONTROLLER")
    if env:
        return env if os.access(env, os.X_OK) else None
    found = shutil.which(GC_BINARY)
    if found:
        return found
    gopath = os.environ.get("GOPATH") or str(Path.home() / "go")
    cand = Path(gopath) / "bin" / GC_BINARY
    return str(cand) if os.access(cand, os.X_OK) else None


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class GameControllerProcess:
    """A running game controller; ``ci=True``: its clock is the CI connection's (``-timeAcquisitionMode ci``)."""

    binary: str
    ci: bool = True
    publish: str | None = None  # HOST:PORT its Referee messages go to (default: a loopback port of its own)
    ports: dict[str, int] = field(default_factory=dict)
    workdir: str = ""
    proc: subprocess.Popen[bytes] | None = None
    _tmp: tempfile.TemporaryDirectory[str] | None = None

    def start(self, timeout: float = 10.0, setup: Callable[[str], None] | None = None) -> GameControllerProcess:
        """Start it; ``setup(workdir)`` runs first (e.g. writes ``config/ssl-game-controller.yaml`` there)."""
        names = ("autoref", "team", "remote", "ci", "publish", "vision", "tracker")
        self.ports = {k: free_port() for k in names}
        self._tmp = tempfile.TemporaryDirectory(prefix="ssl-gc-")
        self.workdir = self._tmp.name  # the controller writes config/ and its state store here
        if setup is not None:
            setup(self.workdir)
        p = self.ports
        args = [self.binary, "-backendOnly",
                "-autorefAddress", f"127.0.0.1:{p['autoref']}", "-teamAddress", f"127.0.0.1:{p['team']}",
                "-remoteControlAddress", f"127.0.0.1:{p['remote']}", "-ciAddress", f"127.0.0.1:{p['ci']}",
                "-publishAddress", self.publish or f"127.0.0.1:{p['publish']}",
                "-visionAddress", f"127.0.0.1:{p['vision']}",
                "-trackerAddress", f"127.0.0.1:{p['tracker']}"]
        if self.ci:
            args += ["-timeAcquisitionMode", "ci"]
        log = open(Path(self.workdir) / "gc.log", "wb")  # noqa: SIM115 - kept open for the process's life
        self.proc = subprocess.Popen(args, cwd=self.workdir, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"ssl-game-controller exited at once ({self.proc.returncode}): {self.log()[-800:]}")
            try:
                with socket.create_connection(("127.0.0.1", p["ci" if self.ci else "autoref"]), timeout=0.2):
                    pass
                return self
            except OSError:
                time.sleep(0.05)
        self.stop()
        raise RuntimeError("ssl-game-controller did not open its ports in time")

    def log(self) -> str:
        try:
            return (Path(self.workdir) / "gc.log").read_text(errors="replace")
        except OSError:
            return ""

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> GameControllerProcess:
        return self.start() if self.proc is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
