"""A meshcat server process that this process starts, owns and always stops.

``meshcat.Visualizer()`` would start the server with its stdout and stderr on pipes that nobody
reads; browsers that disconnect while the scene streams make it print tracebacks and, once the pipe
buffer is full, the server hangs for good (docs/visualization.md). Here the server
(:mod:`walkopt.viz.meshcat_serve`: meshcat's, bound to 127.0.0.1 only) writes to a log file, runs in
its own session (so Ctrl-C in a terminal reaches us, not it, and we stop it), and
:meth:`MeshcatServer.close` kills its whole process group: on ``with`` exit, on garbage collection
and at interpreter exit, whichever comes first. If this process dies without any of those (SIGKILL),
the server notices that its parent is gone and stops within a fraction of a second.

Without an explicit ``log_path`` the log is a temporary file that is unlinked as soon as the server
has started (it is still read through an open descriptor): no file is left behind, whatever happens.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

from walkopt.exceptions import WalkoptError


class MeshcatServerError(WalkoptError):
    """The meshcat server did not start (its log is quoted)."""


def _stop_group(proc: subprocess.Popen, log: io.BufferedReader) -> None:
    log.close()
    if proc.poll() is not None:
        return
    for sig, wait_s in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


class MeshcatServer:
    """``python -m walkopt.viz.meshcat_serve`` (meshcat's server, 127.0.0.1 only), its output in ``log_path``.

    Attributes:
        zmq_url: where visualizers connect (``tcp://127.0.0.1:6000`` or the next free port).
        web_url: meshcat's own page (``http://127.0.0.1:7000/static/`` or the next free port).
        page_url: walkopt's page on that port (``.../walkopt/``: paused at t = 0 once loaded, HUD).
        log_path: the server's stdout and stderr (unlinked at start when temporary).
        pid: the server's process id (also its process group id).
    """

    def __init__(self, log_path: Path | None = None, timeout_s: float = 30.0) -> None:
        temporary = log_path is None
        if temporary:
            fd, name = tempfile.mkstemp(prefix="walkopt-meshcat-", suffix=".log")
            os.close(fd)
            log_path = Path(name)
        self.log_path = Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        # the child imports this walkopt (a worktree or a checkout need not be the installed one)
        env = dict(os.environ)
        here = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
        with open(self.log_path, "wb") as log:
            self._proc = subprocess.Popen(
                [
                    sys.executable,
                    "-u",
                    "-m",
                    "walkopt.viz.meshcat_serve",
                    "--parent",
                    str(os.getpid()),
                ],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
                env=env,
            )
        self._log = open(self.log_path, "rb")  # noqa: SIM115 (closed in close())
        self.pid = self._proc.pid
        self._finalizer = weakref.finalize(self, _stop_group, self._proc, self._log)
        try:
            self.zmq_url, self.web_url = self._wait_for_urls(timeout_s)
        except BaseException:
            self.close()
            raise
        finally:
            if temporary:
                self.log_path.unlink(missing_ok=True)
        self.page_url = self.web_url.replace("/static/", "/walkopt/")

    def log_text(self) -> str:
        """The server's output so far."""
        self._log.seek(0)
        return self._log.read().decode(errors="replace")

    def _wait_for_urls(self, timeout_s: float) -> tuple[str, str]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            text = self.log_text()
            zmq = re.search(r"^zmq_url=(\S+)$", text, re.M)
            web = re.search(r"^web_url=(\S+)$", text, re.M)
            if zmq and web:
                return zmq.group(1), web.group(1)
            if self._proc.poll() is not None:
                break
            time.sleep(0.05)
        raise MeshcatServerError(
            f"meshcat server did not start (exit code {self._proc.poll()}); its log:\n"
            f"{self.log_text()[-2000:]}"
        )

    @property
    def running(self) -> bool:
        return self._proc.poll() is None

    def visualizer(self):
        """A ``meshcat.Visualizer`` connected to this server (its connection banner silenced)."""
        import meshcat

        with contextlib.redirect_stdout(io.StringIO()):
            return meshcat.Visualizer(zmq_url=self.zmq_url)

    def close(self) -> None:
        """Stop the server's process group (idempotent)."""
        self._finalizer()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
