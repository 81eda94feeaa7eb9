"""Drive a headless Chromium (Debian's ``chromium`` + ``chromium-driver``) on a meshcat page.

Used by the browser tests, ``walkopt view --video`` / ``--stills`` and docs/visualization.md's
pictures. walkopt's page (:mod:`walkopt.viz.page`) keeps the scene hidden until it is loaded
(software WebGL would re-render it after every mesh) and sets ``window.walkoptReady``. WebGL renders in
software (SwiftShader); root needs ``--no-sandbox``; ``--disable-software-rasterizer`` would kill
WebGL. The page's ``viewer`` global is meshcat's ``Viewer``.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--hide-scrollbars",
)

# Pixel coordinates of points given in the frame of a scene node, through the page's camera.
_PROJECT_JS = """
const pts = arguments[0];
const root = viewer.scene_tree.find(arguments[1].split("/").filter(s => s.length)).object;
const cam = viewer.camera;
root.updateMatrixWorld(true); cam.updateMatrixWorld(true);
const V = cam.position.constructor;
const canvas = viewer.renderer.domElement;
const r = canvas.getBoundingClientRect();
return pts.map(p => {
  const v = new V(p[0], p[1], p[2]).applyMatrix4(root.matrixWorld).project(cam);
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
});
"""


class Browser:
    """A Selenium-driven headless Chromium with a fresh profile; ``close`` always quits it."""

    def __init__(self, width: int = 800, height: int = 600) -> None:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        for exe in (CHROMIUM, CHROMEDRIVER):
            if not Path(exe).exists():
                raise FileNotFoundError(
                    f"{exe} is missing: apt-get install -y chromium chromium-driver (.ci/run does)"
                )
        self._profile = tempfile.mkdtemp(prefix="walkopt-chromium-")
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for flag in FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={self._profile}")
        options.add_argument(f"--window-size={width},{height}")
        self.driver = webdriver.Chrome(options=options, service=Service(CHROMEDRIVER))
        self.driver.set_script_timeout(30)

    def open(self, url: str) -> None:
        self.driver.get(url)

    def js(self, script: str, *args):
        return self.driver.execute_script(script, *args)

    def wait_until_ready(self, timeout_s: float = 120.0) -> float:
        """Block until walkopt's page (:mod:`walkopt.viz.page`) has shown its scene, paused at
        t = 0, and one frame has been drawn; returns the page's time of that moment [s] since
        navigation started. Raises TimeoutError."""
        start = time.monotonic()
        while time.monotonic() - start < timeout_s:
            try:
                ready = self.js("return window.walkoptReady || 0;")
            except Exception:  # the page is not there yet
                ready = 0
            if ready:
                self.settle()
                return float(ready) / 1e3
            time.sleep(0.05)
        raise TimeoutError(f"walkopt's page not ready after {timeout_s} s")

    def duration(self) -> float:
        """The timeline's duration [s]."""
        return float(self.js("return viewer.animator.duration;"))

    def time(self) -> float:
        """The timeline's current time [s] (the largest action time)."""
        return float(self.js("return Math.max(0, ...viewer.animator.actions.map(a => a.time));"))

    def prepare(self) -> None:
        """Hide meshcat's control panel so that it does not cover pixels."""
        self.js("viewer.gui.domElement.style.display = 'none';")

    def seek(self, t: float) -> None:
        """Pause the timeline at ``t`` [s] and wait for two rendered frames."""
        self.js("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", t)
        self.settle()

    def set_visible(self, path: str, visible: bool) -> None:
        """meshcat ``set_property visible`` on ``path`` (e.g. ``/meshcat/playback``)."""
        self.js(
            "viewer.handle_command({type: 'set_property', path: arguments[0],"
            " property: 'visible', value: arguments[1]});",
            path,
            visible,
        )
        self.settle()

    def settle(self) -> None:
        """Mark the scene dirty and wait for two rendered frames."""
        self.driver.execute_async_script(
            "const done = arguments[0]; viewer.set_dirty();"
            " requestAnimationFrame(() => requestAnimationFrame(() => done(true)));"
        )

    def project(self, points: np.ndarray, frame: str = "/meshcat") -> np.ndarray:
        """Pixel coordinates (P, 2) of points (P, 3) [m] in the frame of scene node ``frame``."""
        return np.array(self.js(_PROJECT_JS, np.asarray(points, dtype=float).tolist(), frame))

    def screenshot(self, path: Path) -> np.ndarray:
        """Save a PNG at ``path`` and return it as an (H, W, 3) uint8 array."""
        from PIL import Image

        path.parent.mkdir(parents=True, exist_ok=True)
        self.driver.save_screenshot(str(path))
        return np.asarray(Image.open(path).convert("RGB"))

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def screenshot_page(
    url: str, pngs: dict[float, Path], width: int = 1000, height: int = 560
) -> list[Path]:
    """Screenshots of walkopt's page (file:// or the live server's ``/walkopt/``) paused at each
    time [s] of ``pngs`` (time -> PNG path), the control panel hidden. Used for docs/figures."""
    with Browser(width, height) as b:
        b.open(url)
        b.wait_until_ready()
        b.prepare()
        for t, png in pngs.items():
            b.seek(float(t))
            b.screenshot(Path(png))
    return [Path(p) for p in pngs.values()]
