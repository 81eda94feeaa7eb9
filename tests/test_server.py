"""The live meshcat server stays home: it listens on loopback only, and it goes away with the
``walkopt view`` that started it — on SIGTERM, on SIGINT, and when that process is SIGKILLed (its
cleanup never runs then). No file is left in the temporary folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import pytest

LOOPBACK = {"127.0.0.1", "::1"}
ARGV = [sys.executable, "-m", "walkopt", "view", "--scenario", "walk", "--compare", "linear"]
ARGV += ["--set", "gait.steps=2"]


def _temp_files() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("walkopt-meshcat-*")}


def _listening(pids: set[int]) -> list[tuple[int, str, int]]:
    """(pid, address, port) of every listening TCP socket of ``pids`` (those still alive)."""
    out = []
    for c in psutil.net_connections(kind="inet"):
        if c.status == psutil.CONN_LISTEN and c.pid in pids:
            out.append((c.pid, c.laddr.ip, c.laddr.port))
    return out


def _start(tmp_path: Path) -> tuple[subprocess.Popen, int]:
    """``walkopt view`` serving; returns the process and its meshcat server's pid."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(Path(__file__).resolve().parents[1]), env.get("PYTHONPATH")) if p
    )
    err = open(tmp_path / "stderr", "wb")  # noqa: SIM115 (closed below)
    proc = subprocess.Popen(ARGV, stdout=subprocess.PIPE, stderr=err, text=True, env=env)
    err.close()
    line = proc.stdout.readline()
    assert line.startswith("serving http://127.0.0.1:"), (tmp_path / "stderr").read_text()
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) == 1, children
    return proc, children[0].pid


def _gone(pid: int, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_server_on_loopback_and_gone_with_its_parent(tmp_path, sig) -> None:
    before = _temp_files()
    proc, server = _start(tmp_path)
    try:
        sockets = _listening({server})
        print(sig.name, sockets)
        ports = {port for _, _, port in sockets}
        assert len(ports) >= 2, sockets  # the web port and the zmq port
        assert {ip for _, ip, _ in sockets} <= LOOPBACK, f"not loopback only: {sockets}"
        proc.send_signal(sig)
        proc.wait(30)
        assert _gone(server), f"the server {server} outlived its parent ({sig.name})"
        assert not _listening({server})
        if sig != signal.SIGKILL:
            assert proc.returncode == 0, (tmp_path / "stderr").read_text()
        assert _temp_files() <= before, _temp_files() - before
    finally:
        for pid in (proc.pid, server):
            if psutil.pid_exists(pid):
                os.kill(pid, signal.SIGKILL)
        proc.wait()
