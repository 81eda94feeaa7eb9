"""From a configuration to the whole-body playback of a push, fixed vs adaptive footsteps.

    python examples/playback.py [CONFIG.toml] [OUT.html]

Talos' half-sitting CoM height, mass and sole become the MPC's robot; open the HTML file in any
browser (it plays offline): the controls' "Animations" folder plays, pauses and scrubs.
"""

import dataclasses
import sys

from walkopt.analysis.scenario_run import run_scenario
from walkopt.config import load_params
from walkopt.viz.meshcat_scene import write_playback_html
from walkopt.wholebody.robot import lipm_robot_params, load_humanoid

config = sys.argv[1] if len(sys.argv) > 1 and sys.argv[1] else None
out = sys.argv[2] if len(sys.argv) > 2 else "out/playback.html"

params = load_params(config)
params = dataclasses.replace(params, robot=lipm_robot_params(load_humanoid("talos"), params.robot))
runs = {mode: run_scenario(params, "lateral-push", mode) for mode in ("fixed", "adaptive")}
print("wrote", write_playback_html(runs, out))
