"""Local workers die with their parent: SIGINT, SIGTERM or SIGKILL of `walkopt sweep --workers 2`
leaves no worker running, and a sweep leaves nothing in the temporary folder."""

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")

SWEEP = ["-m", "walkopt", "sweep", "--grid", "weights.footstep=1e5,1e6,1e7,1e8,1e9,1e10",
         "--controllers", "adaptive", "--workers", "2"]  # fmt: skip


def children(pid: int) -> set[int]:
    """Child PIDs of ``pid`` (every thread's), from /proc."""
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            found |= {int(c) for c in (task / "children").read_text().split()}
    return found


def running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def start(tmp_path: Path, name: str) -> tuple[subprocess.Popen, Path]:
    tmp = tmp_path / f"tmp-{name}"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    proc = subprocess.Popen([sys.executable, *SWEEP, "--out", str(tmp_path / name)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    return proc, tmp


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL, signal.SIGINT])
def test_workers_die_with_the_parent(tmp_path, sig):
    proc, tmp = start(tmp_path, f"s{int(sig)}")
    try:
        deadline = time.monotonic() + 120
        workers: set[int] = set()
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            workers = children(proc.pid)
        assert len(workers) >= 2, (workers, proc.poll(), proc.stderr.read() if proc.poll() else "")
        time.sleep(1.0)  # the workers are computing
        proc.send_signal(sig)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 5
        while any(running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [w for w in workers if running(w)]
        assert not left, f"workers {left} still running 5 s after {sig.name} of their parent"
        if sig != signal.SIGKILL:  # the parent could clean up
            assert list(tmp.iterdir()) == []
    finally:
        for w in children(proc.pid) if proc.poll() is None else ():
            os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_sweep_leaves_nothing_in_the_temp_folder(tmp_path):
    proc, tmp = start(tmp_path, "done")
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    assert (tmp_path / "done" / "sweep.csv").is_file()
    assert list(tmp.iterdir()) == []


def test_workers_zero_is_one_line(tmp_path):
    for n in ("0", "-1"):
        out = subprocess.run([sys.executable, "-m", "walkopt", "sweep", "--grid",
                              "weights.footstep=1e5", "--workers", n, "--out", str(tmp_path)],
                             capture_output=True, text=True, timeout=300)  # fmt: skip
        assert out.returncode == 2, out.stderr
        assert out.stderr.count("\n") == 1 and "--workers" in out.stderr, out.stderr
