"""``walkopt view``: the whole-body playback of a scenario in meshcat, served or as one HTML file.

    walkopt view --scenario lateral-push [--compare fixed,adaptive] [--robot talos]
                 [--html FILE] [--config FILE] [--set SECTION.KEY=VALUE ...]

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

from walkopt.cli.output import progress
from walkopt.config import Params, load_params
from walkopt.exceptions import ConfigError, WalkoptError
from walkopt.simulation.scenarios import get_scenario

MODES = ("fixed", "adaptive", "nonlinear")


def parse_compare(value: str) -> list[str]:
    """``"fixed,adaptive"`` -> ``["fixed", "adaptive"]``; raises ConfigError on anything else."""
    modes = [m.strip() for m in value.split(",")]
    if not modes or any(m not in MODES for m in modes) or len(set(modes)) != len(modes):
        raise ConfigError(
            "--compare", value, "a comma-separated list of distinct fixed | adaptive | nonlinear"
        )
    return modes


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


def cmd_view(args: argparse.Namespace) -> int:
    from walkopt.analysis.scenario_run import run_scenario
    from walkopt.viz.meshcat_scene import (
        SceneOptions,
        build_scene,
        prepare_playbacks,
        report_ik,
        save_html,
    )
    from walkopt.wholebody.robot import load_humanoid

    get_scenario(args.scenario)  # fail on a bad name before any work
    modes = parse_compare(args.compare)
    if args.rate < 50:
        raise ConfigError("--rate", args.rate, "a frame rate >= 50 Hz")
    if not 0 <= args.apex <= 0.3:
        raise ConfigError("--apex", args.apex, "a swing apex height in [0, 0.3] m")
    options = SceneOptions(robot=args.robot, rate_hz=args.rate, apex_height=args.apex)
    humanoid = load_humanoid(args.robot)
    params = view_params(args.config, args.set, humanoid, args.scenario)
    r = params.robot
    progress(
        f"[view] {args.robot}: CoM height {r.com_height:.4f} m, mass {r.mass:.1f} kg, "
        f"sole {r.foot_length:.3f} x {r.foot_width:.3f} m"
    )
    results = {}
    for mode in modes:
        progress(f"[view] {args.scenario}: {mode} footsteps ...")
        results[mode] = run_scenario(params, args.scenario, mode)
    playbacks = prepare_playbacks(results, humanoid, options)
    for pb in playbacks:
        report_ik(pb, progress)
    if args.html:
        path = save_html(playbacks, humanoid, Path(args.html), progress)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
        return 0

    from walkopt.viz.meshcat_server import MeshcatServer

    # Ctrl-C and a plain kill both end the loop below, so the server is always stopped (a shell
    # starts background jobs with SIGINT ignored: restore it).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    with MeshcatServer() as server:
        build_scene(server.visualizer(), playbacks, humanoid, progress)
        try:  # the URL is printed inside: a signal right after it must still be caught here
            print(f"serving {server.web_url} (Ctrl-C to stop)", flush=True)
            while server.running:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("stopped", file=sys.stderr)
            return 0
    raise WalkoptError(f"the meshcat server stopped by itself; see {server.log_path}")


def add_view_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``view`` on ``subparsers`` (the result of ``parser.add_subparsers()``)."""
    p = subparsers.add_parser("view", help="whole-body playback in meshcat (served, or --html)")
    p.add_argument("--scenario", required=True, help="walk | lateral-push | diagonal-push")
    p.add_argument(
        "--compare",
        default="fixed,adaptive",
        help="footstep modes side by side (fixed, adaptive, nonlinear)",
    )
    p.add_argument("--robot", default="talos", help="example-robot-data humanoid (talos | romeo)")
    p.add_argument("--html", help="write one self-contained HTML file here and exit")
    p.add_argument("--rate", type=float, default=50.0, help="IK and animation rate [Hz]")
    p.add_argument("--apex", type=float, default=0.05, help="swing-foot apex height [m]")
    p.add_argument("--config", help="TOML file of parameters (partial is fine)")
    p.add_argument(
        "--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override"
    )
    p.set_defaults(func=cmd_view)
    return p
