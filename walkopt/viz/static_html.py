"""A meshcat scene recorded as commands, replayed to a live server or written as one light HTML file.

meshcat's own ``static_html`` embeds every mesh once per node that shows it (two Talos: 94 meshes
where 25 are distinct) and replays its commands through ``fetch`` promises, which resolve in any
order (the timeline may start before the meshes are in). Here:

- :class:`RecordingWindow` stands in for meshcat's ``ViewerWindow``: a ``meshcat.Visualizer`` on it
  keeps the lowered commands instead of sending them (no server needed to export);
- :func:`write_html` embeds each distinct mesh file once (the commands refer to it by index), the
  viewer's JavaScript and the commands, replayed synchronously and in order, then
  :data:`walkopt.viz.page.PAGE_JS` (paused at t = 0 once loaded, the head-up display);
- :func:`replay` sends the same commands to a live server.
"""

from __future__ import annotations

import base64
import hashlib
import json
from pathlib import Path

MESH_MARK = "walkopt-mesh:"


class RawCommand:
    """A command already lowered to meshcat's dict form (``type``, ``path``, ...)."""

    def __init__(self, data: dict) -> None:
        self.data = data

    def lower(self) -> dict:
        return self.data


class RecordingWindow:
    """Stand-in for ``meshcat.visualizer.ViewerWindow``: ``send`` keeps ``command.lower()``."""

    web_url = None

    def __init__(self) -> None:
        self.commands: list[dict] = []

    def send(self, command) -> None:
        self.commands.append(command.lower())


def recording_visualizer():
    """``(meshcat.Visualizer, RecordingWindow)``: draw with the first, read commands in the second."""
    import meshcat

    window = RecordingWindow()
    return meshcat.Visualizer(window=window), window


def replay(commands: list[dict], vis) -> None:
    """Send recorded ``commands`` through the meshcat visualizer ``vis`` (a live server's)."""
    for c in commands:
        vis.window.send(RawCommand(c))


def _mesh_payloads(obj: dict):
    """The dicts holding a mesh file's ``data`` inside a lowered ``set_object`` object."""
    for g in obj.get("geometries", []):
        if str(g.get("type", "")).startswith("_meshfile"):
            yield g
    inner = obj.get("object", {})
    if inner.get("type") == "_meshfile_object":
        yield inner


def dedupe_meshes(commands: list[dict]) -> tuple[list[dict], list[tuple[str, bytes]]]:
    """Commands whose mesh files are replaced by ``"walkopt-mesh:<i>"`` and the table of distinct
    files ``[(kind, bytes)]`` (kind ``bin``: an uint8 array, ``text``: a string)."""
    import copy

    import umsgpack

    table: list[tuple[str, bytes]] = []
    index: dict[str, int] = {}
    out = []
    for c in commands:
        if c.get("type") == "set_object":
            c = copy.copy(c)
            c["object"] = copy.deepcopy(c["object"])
            for holder in _mesh_payloads(c["object"]):
                data = holder["data"]
                if isinstance(data, umsgpack.Ext):
                    kind, raw = "bin", data.data
                elif isinstance(data, str):
                    kind, raw = "text", data.encode("utf-8")
                else:
                    continue
                key = hashlib.sha256(kind.encode() + raw).hexdigest()
                if key not in index:
                    index[key] = len(table)
                    table.append((kind, raw))
                holder["data"] = f"{MESH_MARK}{index[key]}"
        out.append(c)
    return out, table


_REPLAY_JS = r"""
(function () {
  function bytes(s) {
    const bin = atob(s); const a = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) { a[i] = bin.charCodeAt(i); }
    return a;
  }
  const cache = {};
  function mesh(i) {
    if (!(i in cache)) {
      const b = bytes(WALKOPT_MESHES[i][1]);
      cache[i] = WALKOPT_MESHES[i][0] === "text" ? new TextDecoder().decode(b) : b;
    }
    return cache[i];
  }
  function fill(h) {
    if (typeof h.data === "string" && h.data.startsWith(MARK)) { h.data = mesh(+h.data.slice(MARK.length)); }
  }
  const handle = viewer.handle_command.bind(viewer);
  viewer.handle_command = function (cmd) {
    if (cmd.type === "set_object" && cmd.object) {
      (cmd.object.geometries || []).forEach(fill);
      if (cmd.object.object) { fill(cmd.object.object); }
    }
    handle(cmd);
  };
  viewer.scene_tree.find(["meshcat"]).object.visible = false;
  for (const c of WALKOPT_COMMANDS) {
    try { viewer.handle_command_bytearray(bytes(c)); } catch (e) { console.error("walkopt:", e); }
  }
})();
""".replace("MARK", json.dumps(MESH_MARK))


def html_page(commands: list[dict], title: str = "walkopt playback") -> str:
    """One self-contained HTML page (no network) that replays ``commands``."""
    import umsgpack
    from meshcat.servers.zmqserver import VIEWER_ROOT

    from walkopt.viz.page import PAGE_JS

    commands, meshes = dedupe_meshes(commands)
    main_js = Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")
    packed = [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in commands]
    table = [[kind, base64.b64encode(raw).decode("ascii")] for kind, raw in meshes]
    return f"""<!DOCTYPE html>
<html><head><meta charset=utf-8><title>{title}</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head><body><div id="meshcat-pane"></div>
<script>{main_js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
const WALKOPT_MESHES = {json.dumps(table)};
const WALKOPT_COMMANDS = {json.dumps(packed)};
</script>
<script>{PAGE_JS}</script>
<script>{_REPLAY_JS}</script>
</body></html>
"""


def write_html(commands: list[dict], path: Path, title: str = "walkopt playback") -> Path:
    """Write :func:`html_page` of ``commands`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html_page(commands, title), encoding="utf-8")
    return path
