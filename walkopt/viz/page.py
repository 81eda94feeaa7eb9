"""The JavaScript that walkopt adds to meshcat's page, live (served by
:mod:`walkopt.viz.meshcat_serve`) or exported (:mod:`walkopt.viz.static_html`).

The page keeps ``/meshcat`` hidden until the timeline has arrived (the animation is always the
last command: the scene's meshes are in by then), then starts the timeline *paused at t = 0*
(``play`` + ``pause`` + ``seek(0)``: with the actions never played, ``seek`` would do nothing), shows
the scene and sets ``window.walkoptReady`` to the page time [ms] of its first rendered frame.

A head-up display (a DOM overlay, so it is in screenshots and videos) shows the time, the step
number and, per run, its name, whether and when it fell and its IK failures. Its data is the JSON
string property ``json`` of the scene node ``/walkopt_meta`` (a meshcat ``set_property``, so the
live server stores and replays it like any other command).
"""

from __future__ import annotations

META_PATH = "/walkopt_meta"

PAGE_JS = r"""
(function () {
  const hud = document.createElement("div");
  hud.id = "walkopt-hud";
  hud.style.cssText = "position:absolute;left:10px;top:8px;font:15px sans-serif;color:#111;" +
    "background:rgba(255,255,255,0.8);padding:4px 8px;border-radius:4px;pointer-events:none;" +
    "white-space:pre;z-index:10";
  document.body.appendChild(hud);
  const labels = [];
  let meta = null;
  function root() { return viewer.scene_tree.find(["meshcat"]).object; }
  function stepAt(t) {
    let n = 0;
    for (const s of meta.step_starts) { if (t + 1e-9 >= s) n += 1; }
    return n;
  }
  function now() {
    const a = viewer.animator;
    return a.actions.length ? Math.max(...a.actions.map(x => x.time)) : 0;
  }
  function tintAll() {  // before rendering: the frame drawn is the one of the current time
    if (!meta) { return; }
    const t = now();
    meta.runs.forEach(run => {
      if (run.tip_from !== null && t >= run.tip_from) { tint(run, "fell"); }
      else if (run.fell_at === null && run.ik_fail_from !== null && t >= run.ik_fail_from) { tint(run, "held"); }
      else { tint(run, null); }
    });
  }
  function drawHud() {
    if (!meta) { return; }
    const t = now();
    let text = meta.title + "\n" + "t = " + t.toFixed(2) + " s   step " + stepAt(t);
    if (meta.push_time !== null && t >= meta.push_time + meta.push_window[0] &&
        t <= meta.push_time + meta.push_window[1]) {
      text += "   PUSH";
    }
    meta.runs.forEach(run => { if (run.note) { text += "\n" + run.name + ": " + run.note; } });
    hud.textContent = text;
    const cam = viewer.camera;
    const r = viewer.renderer.domElement.getBoundingClientRect();
    meta.runs.forEach((run, k) => {
      const el = labels[k];
      let status = run.name;
      if (run.fell_at !== null && t >= Math.min(run.fell_at, run.tip_from)) {
        status += "  FELL at " + run.fell_at.toFixed(2) + " s";
      }
      if (run.ik_fail_from !== null && t >= run.ik_fail_from) {
        status += "  (IK lost at " + run.ik_fail_from.toFixed(2) + " s" +
          (run.fell_at === null ? ": pose held)" : ")");
      }
      el.textContent = status;
      const node = viewer.scene_tree.find(["meshcat"].concat(run.anchor_path));
      node.object.updateMatrixWorld(true);
      const V = cam.position.constructor;
      const v = new V(0, 0, 0).applyMatrix4(node.object.matrixWorld).project(cam);
      el.style.left = (r.left + (v.x + 1) / 2 * r.width) + "px";
      el.style.top = (r.top + (1 - v.y) / 2 * r.height) + "px";
      el.style.display = (v.z < 1) ? "block" : "none";
    });
  }
  function local(p) {  // meshcat's world (z up, /meshcat) -> the orbit camera's parent frame
    const V = viewer.camera.position.constructor;
    root().updateMatrixWorld(true);
    const w = root().localToWorld(new V(p[0], p[1], p[2]));
    return viewer.camera.parent.worldToLocal(w);
  }
  function meshes(path, f) {
    viewer.scene_tree.find(["meshcat"].concat(path)).object.traverse(o => { if (o.isMesh) f(o); });
  }
  function ghost(run) {
    meshes(run.robot_path, o => {
      o.material = o.material.clone();
      o.material.transparent = true; o.material.opacity = 0.35; o.material.depthWrite = false;
    });
  }
  function tint(run, on) {  // a fallen robot turns red, one whose IK is lost grey
    if (run.tinted === on) { return; }
    run.tinted = on;
    meshes(run.robot_path, o => {
      if (!o.material.color) { return; }
      if (o.userData.walkoptColor === undefined) {
        o.material = o.material.clone(); o.userData.walkoptColor = o.material.color.clone();
      }
      o.material.color.copy(o.userData.walkoptColor);
      const C = o.material.color.constructor;
      if (on === "fell") { o.material.color.lerp(new C(0.85, 0.1, 0.1), 0.6); }
      if (on === "held") { o.material.color.lerp(new C(0.55, 0.55, 0.55), 0.7); }
    });
  }
  function follow() {
    if (!meta || !meta.follow) { return; }
    const V = viewer.camera.position.constructor;
    const c = new V(0, 0, 0);
    meta.runs.forEach(run => {
      const o = viewer.scene_tree.find(["meshcat"].concat(run.anchor_path)).object;
      o.updateMatrixWorld(true);
      c.add(root().worldToLocal(new V(0, 0, 0).applyMatrix4(o.matrixWorld)));
    });
    c.multiplyScalar(1 / meta.runs.length);
    const g = local([c.x, c.y, meta.camera.target[2]]);
    const d = g.clone().sub(viewer.controls.target);
    viewer.camera.position.add(d); viewer.controls.target.copy(g);
  }
  function start() {
    const node = viewer.scene_tree.find(META_PATH_PARTS).object;
    meta = node.json ? JSON.parse(node.json) : null;
    const a = viewer.animator;
    a.play(); a.pause(); a.seek(0); a.display_progress(0);
    if (meta && meta.camera) {
      viewer.camera.position.copy(local(meta.camera.eye));
      viewer.controls.target.copy(local(meta.camera.target));
      viewer.controls.update();
    }
    if (meta) {
      meta.runs.forEach(run => { if (run.ghost) { ghost(run); } });
      const stacked = meta.runs.some(run => run.ghost);  // overlaid runs: labels one above the other
      meta.runs.forEach((run, k) => {
        const el = document.createElement("div");
        el.className = "walkopt-label";
        const up = -130 - (stacked ? 120 * k : 0);
        el.style.cssText = "position:absolute;transform:translate(-50%," + up + "%);font:bold 14px sans-serif;" +
          "padding:2px 6px;border-radius:3px;background:rgba(255,255,255,0.85);pointer-events:none;" +
          "white-space:nowrap;z-index:10;color:" + run.color;
        document.body.appendChild(el);
        labels.push(el);
      });
    }
    root().visible = true;
    viewer.set_dirty();
    const render = viewer.render.bind(viewer);
    viewer.render = function () {
      follow(); tintAll(); render(); drawHud();
      if (!window.walkoptReady) { window.walkoptReady = performance.now(); }  // the first frame drawn
    };
  }
  const hide = setInterval(() => {
    if (window.viewer && viewer.scene_tree) { root().visible = false; clearInterval(hide); }
  }, 1);
  const poll = setInterval(() => {
    if (window.viewer && viewer.animator && viewer.animator.duration > 0) {
      clearInterval(poll);
      start();
    }
  }, 20);
})();
""".replace("META_PATH_PARTS", str(META_PATH.strip("/").split("/")).replace("'", '"'))
