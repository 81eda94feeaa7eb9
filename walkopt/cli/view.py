"""``walkopt view``: the whole-body playback of a scenario in meshcat, served or as one HTML file.

    walkopt view --scenario lateral-push [--compare fixed,linear] [--robot talos]
                 [--html FILE] [--video FILE.mp4|FILE.gif] [--overlay] [--camera auto|behind|above|side]
                 [--follow] [--tolerance] [--config FILE] [--set SECTION.KEY=VALUE ...]

``--compare linear,nonlinear`` is the contrast of issue 12: with ``--scenario diagonal-push --set
push.time=2.15 --set push.dv=0.154`` (between the two push tolerances, measured 0.142 and
0.167 m/s) the linear MPC falls and the nonlinear one recovers with a turned foot (Makefile's
``playback`` target, docs/visualization.md).

The robot model sets the MPC's ``robot.com_height``, ``robot.mass`` and sole (its half-sitting
posture and foot geometry, :func:`walkopt.wholebody.robot.lipm_robot_params`) unless ``--set
robot.KEY=...`` says otherwise. Without ``--html`` the scene is served on 127.0.0.1 until Ctrl-C.
Registered in :mod:`walkopt.cli.main` by :func:`add_view_parser`.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys
import time
from pathlib import Path

from walkopt.cli.arguments import bounded_float, float_list, output_file
from walkopt.cli.output import progress
from walkopt.config import Params, load_params
from walkopt.exceptions import ConfigError, WalkoptError
from walkopt.simulation.run_files import write_json
from walkopt.simulation.scenarios import SCENARIOS, get_scenario

# run name -> footsteps.mode: ``linear`` is the linear MPC (adaptive footsteps, orientations fixed
# by the planner), ``nonlinear`` frees the orientations too; ``adaptive`` names the same run as
# ``linear``, ``fixed`` keeps the planned footsteps.
MODES = {"fixed": "fixed", "linear": "adaptive", "adaptive": "adaptive", "nonlinear": "nonlinear"}
DESCRIPTIONS = {
    "fixed": "linear MPC, fixed footsteps",
    "linear": "linear MPC: footsteps free, yaw planned",
    "adaptive": "linear MPC: footsteps free, yaw planned",
    "nonlinear": "nonlinear MPC: footsteps and yaw free",
}


def parse_compare(value: str) -> list[str]:
    """``"linear,nonlinear"`` -> ``["linear", "nonlinear"]`` (run names, mapped to modes by
    :data:`MODES`); raises ConfigError on anything else (an unknown name, a run twice)."""
    names = [m.strip() for m in value.split(",")]
    modes = [MODES.get(n) for n in names]
    if not names or None in modes or len(set(modes)) != len(modes):
        raise ConfigError(
            "--compare",
            value,
            "a comma-separated list of distinct runs: fixed | linear (= adaptive) | nonlinear",
        )
    return names


def view_params(
    config: str | None, overrides: list[str], humanoid, scenario: str | None = None
) -> Params:
    """``scenario``'s settings + ``config`` + ``overrides`` with the robot model's LIPM
    parameters, except the ``robot.*`` keys the user set explicitly."""
    from walkopt.simulation.scenarios import load_scenario_params
    from walkopt.wholebody.robot import lipm_robot_params

    user = (
        load_scenario_params(scenario, config, overrides)
        if scenario is not None
        else load_params(config, overrides)
    )
    robot = lipm_robot_params(humanoid, user.robot)
    explicit = {
        o.partition("=")[0].strip().partition(".")[2]
        for o in overrides
        if o.strip().startswith("robot.")
    }
    if explicit:
        kept = {f: getattr(user.robot, f) for f in explicit}
        if explicit & {"foot_length", "foot_width"} and "sole" not in explicit:
            kept["sole"] = ()  # a rectangle asked for: drop the model's polygon
        robot = dataclasses.replace(robot, **kept)
    return dataclasses.replace(user, robot=robot)


def parse_size(value: str) -> tuple[int, int]:
    """``"800x450"`` -> (800, 450); raises ConfigError on anything else."""
    try:
        w, h = (int(v) for v in value.lower().split("x"))
    except ValueError:
        w = h = 0
    if not (64 <= w <= 3840 and 64 <= h <= 2160):
        raise ConfigError("--video-size", value, "WIDTHxHEIGHT in pixels, e.g. 800x450")
    return w, h


def run_note(result, scenario: str | None = None) -> str:
    """The numbers shown beside a run: the yaw it used beyond the plan, its CoP margin and, with
    ``scenario``, its push tolerance at this push's time and direction (a bisection)."""
    import numpy as np

    n = min(len(result.theta), len(result.reference_theta))
    yaw = float(np.abs(result.theta[:n] - result.reference_theta[:n]).max()) if n else 0.0
    s = result.summary
    inside = -s["cop_sole_violation_max_m"] * 1e3
    note = f"yaw off plan {yaw:.3f} rad, CoP >= {inside:.1f} mm inside"
    if result.push is not None and scenario is not None:
        import math

        from walkopt.analysis.push_tolerance import push_tolerance

        d = math.degrees(math.atan2(result.push.dv[1], result.push.dv[0]))
        tol = push_tolerance(result.params, d, result.push.time, tol=0.002)
        note += f", tolerance {tol.max_dv_mps:.3f} m/s"
    if s.get("fell"):
        t = s.get("fall_time_s")
        note += f": FELL at {t:.2f} s" if t is not None else ": FELL"
    else:
        note += ": walked to the end"
    return note


def cmd_view(args: argparse.Namespace) -> int:
    from walkopt.analysis.scenario_run import run_scenario
    from walkopt.viz.meshcat_scene import (
        CAMERAS,
        SceneOptions,
        build_scene,
        prepare_playbacks,
        report_ik,
        save_html,
    )
    from walkopt.wholebody.robot import load_humanoid

    get_scenario(args.scenario)  # fail on a bad name before any work
    modes = parse_compare(args.compare)
    if args.camera not in CAMERAS:
        raise ConfigError("--camera", args.camera, " | ".join(CAMERAS))
    video = Path(args.video) if args.video else None
    if video is not None and video.suffix.lower() not in (".mp4", ".gif"):
        raise ConfigError("--video", args.video, "a file name ending in .mp4 or .gif")
    width, height = parse_size(args.video_size)
    stills = args.stills or []
    if any(t < 0 for t in stills) or (stills and not args.html):
        raise ConfigError("--stills", args.stills, "times >= 0 [s], comma-separated, with --html")
    humanoid = load_humanoid(args.robot)
    params = view_params(args.config, args.set, humanoid, args.scenario)
    r = params.robot
    progress(
        f"[view] {args.robot}: CoM height {r.com_height:.4f} m, mass {r.mass:.1f} kg, "
        f"sole {r.foot_length:.3f} x {r.foot_width:.3f} m"
    )
    results, notes = {}, {}
    for name in modes:
        progress(f"[view] {args.scenario}: {name} ({DESCRIPTIONS[name]}) ...")
        results[name] = run_scenario(params, args.scenario, MODES[name])
        notes[name] = run_note(results[name], args.scenario if args.tolerance else None)
        progress(f"[view] {name}: {notes[name]}")
    title = f"{args.scenario}: {' vs '.join(modes)}, {args.robot} (h {r.com_height:.3f} m, {r.mass:.1f} kg)"
    push = next((res.push for res in results.values() if res.push is not None), None)
    if push is not None:
        title += f", push {push.magnitude:.3f} m/s at {push.time:.2f} s"
    options = SceneOptions(
        robot=args.robot,
        rate_hz=args.rate,
        apex_height=args.apex,
        overlay=args.overlay,
        camera=args.camera,
        follow=args.follow,
        title=title,
        notes=notes,
    )
    if args.figure:
        from walkopt.viz.plots import plot_contrast

        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        print(f"wrote {plot_contrast(results, Path(args.figure), title)}")
    playbacks = prepare_playbacks(results, humanoid, options)
    for pb in playbacks:
        report_ik(pb, progress)
    if args.html or video is not None:
        if args.html:
            path = save_html(playbacks, humanoid, Path(args.html), progress, options)
            print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
            # the summaries of exactly the runs played (parameters included): one parameter set
            summary = path.with_name(f"{path.stem}.summary.json")
            runs = {n: {**res.summary, "note": notes[n]} for n, res in results.items()}
            print(f"wrote {write_json({'title': title, 'runs': runs}, summary)}")
            if stills:
                from walkopt.viz.browser import screenshot_page

                pngs = {t: path.with_name(f"{path.stem}_t{t:.2f}.png") for t in stills}
                for png in screenshot_page(path.resolve().as_uri(), pngs):
                    print(f"wrote {png}")
        if video is not None:
            from walkopt.viz.video import record_video

            frames = record_video(
                playbacks, humanoid, video, options, args.video_fps, width, height, progress
            )
            print(f"wrote {video} ({frames} frames, {video.stat().st_size / 1e6:.1f} MB)")
        return 0

    from walkopt.viz.meshcat_server import MeshcatServer

    # Ctrl-C and a plain kill both end the loop below, so the server is always stopped (a shell
    # starts background jobs with SIGINT ignored: restore it).
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.default_int_handler)
    with MeshcatServer() as server:
        build_scene(server.visualizer(), playbacks, humanoid, progress, options)
        try:  # the URL is printed inside: a signal right after it must still be caught here
            print(f"serving {server.page_url} (Ctrl-C to stop)", flush=True)
            print(
                f"[view] meshcat server pid {server.pid}, 127.0.0.1 only",
                file=sys.stderr,
                flush=True,
            )
            while server.running:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("stopped", file=sys.stderr)
            return 0
        log = server.log_text()
    raise WalkoptError(f"the meshcat server stopped by itself:\n{log[-2000:]}")


def add_view_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``view`` on ``subparsers`` (the result of ``parser.add_subparsers()``)."""
    p = subparsers.add_parser("view", help="whole-body playback in meshcat (served, or --html)")
    p.add_argument("--scenario", required=True, help=" | ".join(SCENARIOS))
    p.add_argument(
        "--compare",
        default="fixed,linear",
        help="runs side by side: fixed, linear (= adaptive: linear MPC), nonlinear",
    )
    p.add_argument("--overlay", action="store_true", help="the runs on one spot, later ghosted")
    p.add_argument("--camera", default="auto", help="auto | behind | above | side")
    p.add_argument("--follow", action="store_true", help="the camera follows the robots")
    p.add_argument(
        "--tolerance", action="store_true", help="measure each run's push tolerance (bisection)"
    )
    p.add_argument(
        "--video",
        type=output_file(),
        help="render the playback in headless Chromium to FILE.mp4|.gif",
    )
    p.add_argument(
        "--figure",
        type=output_file(".png"),
        help="write the contrast figure (footprints, yaw, CoP margin) here",
    )
    p.add_argument(
        "--stills",
        metavar="T1,T2,...",
        type=float_list,
        help="with --html: screenshots at these times [s] (headless Chromium), FILE_t<T>.png",
    )
    p.add_argument(
        "--video-fps", type=bounded_float(1, 60, " Hz"), default=10.0, help="video frame rate [Hz]"
    )
    p.add_argument("--video-size", default="800x450", help="video WIDTHxHEIGHT [px]")
    p.add_argument("--robot", default="talos", help="example-robot-data humanoid (talos | romeo)")
    p.add_argument(
        "--html", type=output_file(".html"), help="write one self-contained HTML file here and exit"
    )
    p.add_argument(
        "--rate",
        type=bounded_float(50, 1000, " Hz"),
        default=50.0,
        help="IK and animation rate [Hz]",
    )
    p.add_argument(
        "--apex", type=bounded_float(0, 0.3, " m"), default=0.05, help="swing-foot apex height [m]"
    )
    p.add_argument("--config", help="TOML file of parameters (partial is fine)")
    p.add_argument(
        "--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override"
    )
    p.set_defaults(func=cmd_view)
    return p
