"""``python -m walkopt.viz.meshcat_serve --parent PID``: meshcat's server, kept at home.

meshcat 0.3.2's ``meshcat.servers.zmqserver`` prints ``127.0.0.1`` but its web port listens on
every interface (``0.0.0.0`` and ``[::]``: tornado's ``listen`` without an address), sends the
timeline *before* the meshes to a browser that connects (the robot plays while it streams in), and
lives on when the process that started it is killed. Here, before its ``main`` runs:

- tornado's ``Application.listen`` binds 127.0.0.1 only (zmq already does);
- the scene is sent to a new browser with the animations last;
- ``/walkopt/`` serves meshcat's page with :data:`walkopt.viz.page.PAGE_JS` (hidden until loaded,
  paused at t = 0, the head-up display);
- a thread polls the parent process id and ends this process as soon as the parent is gone
  (SIGKILL included: the parent's cleanup never runs then).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time

LOOPBACK = "127.0.0.1"


def _loopback_only() -> None:
    import tornado.web

    listen = tornado.web.Application.listen

    def listen_loopback(self, port, address=LOOPBACK, **kwargs):  # noqa: ARG001
        return listen(self, port, address=LOOPBACK, **kwargs)

    tornado.web.Application.listen = listen_loopback


def _page_html() -> bytes:
    from walkopt.viz.page import PAGE_JS

    return f"""<!DOCTYPE html>
<html><head><meta charset=utf-8><title>walkopt playback</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head><body><div id="meshcat-pane"></div>
<script type="text/javascript" src="/static/main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
viewer.connect("ws://" + location.host + "/");
</script>
<script>{PAGE_JS}</script>
</body></html>""".encode()


def _patch_bridge() -> None:
    import tornado.web
    from meshcat.servers import zmqserver
    from meshcat.servers.tree import walk

    page = _page_html()

    class PageHandler(tornado.web.RequestHandler):
        def get(self):
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(page)

    bridge = zmqserver.ZMQWebSocketBridge
    make_app = bridge.make_app

    def make_app_with_page(self):
        app = make_app(self)
        app.add_handlers(r".*", [(r"/walkopt/?", PageHandler)])
        return app

    def send_scene_animations_last(self, websocket):
        animations = []
        for node in walk(self.tree):
            if node.object is not None:
                websocket.write_message(node.object, binary=True)
            for p in node.properties:
                websocket.write_message(p, binary=True)
            if node.transform is not None:
                websocket.write_message(node.transform, binary=True)
            if node.animation is not None:
                animations.append(node.animation)
        for a in animations:
            websocket.write_message(a, binary=True)

    bridge.make_app = make_app_with_page
    bridge.send_scene = send_scene_animations_last


def _watch_parent(parent: int, period_s: float = 0.2) -> None:
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period_s)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parent", type=int, required=True, help="stop when this process ends")
    args = parser.parse_args(argv)
    if os.getppid() != args.parent:  # the parent is already gone
        sys.exit(1)
    _watch_parent(args.parent)
    _loopback_only()
    _patch_bridge()
    from meshcat.servers import zmqserver

    sys.argv = [sys.argv[0]]
    zmqserver.main()


if __name__ == "__main__":
    main()
