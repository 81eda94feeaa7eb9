"""Closed-loop physical invariants: the unperturbed walk and the paper's lateral push."""

import numpy as np

from walkopt.config import load_params
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.metrics import (
    inward_deviations,
    margin_distances,
    sole_distances,
    summarize,
)
from walkopt.simulation.scenarios import with_mode


def test_unperturbed_walk(walk_adaptive):
    r, s = walk_adaptive, walk_adaptive.summary
    assert not s["fell"] and r.ticks == 111
    assert len(r.footsteps) == 13  # F_0, F_1, 10 steps and the stop step
    dev = np.linalg.norm(r.footsteps - r.reference_positions, axis=1)[2:-1]
    # The paper: steps move about 2 mm, toward the inside.
    assert np.all((dev > 1e-3) & (dev < 5e-3)), dev
    assert np.all(inward_deviations(r)[2:-1] > 0)
    assert margin_distances(r).max() <= 1e-6  # CoP in the shrunk sole at every sample
    assert sole_distances(r).max() <= 0  # in the true sole on the 5 ms grid
    assert r.params.simulation.fine_step <= 0.005


def test_fixed_walk_keeps_the_reference(cached_run):
    r = cached_run("walk", "fixed")
    np.testing.assert_allclose(r.footsteps, r.reference_positions, atol=1e-12)
    assert not r.summary["fell"]


def test_lateral_push_recovers_with_adaptive_steps(lateral_adaptive):
    r, s = lateral_adaptive, lateral_adaptive.summary
    assert not s["fell"], s["fall_detail"]
    assert s["steps_to_recover"] is not None and s["steps_to_recover"] <= 4
    assert s["cop_sole_violation_max_m"] <= 0
    # The first recovery step visibly moved, outward (the push is to the left), within (30).
    j = s["first_recovery_step_index"]
    assert r.footsteps[j, 1] - r.reference_positions[j, 1] > 0.01
    assert s["first_recovery_step_deviation_m"] <= s["first_recovery_step_lateral_bound_m"] + 1e-9


def test_same_push_topples_fixed_steps(cached_run):
    assert cached_run("lateral-push", "fixed").summary["fell"]


def test_swing_foot_respects_30(lateral_adaptive):
    """The swing foot never moves faster than v_max (forward/lateral, world = foot frame here)."""
    r = lateral_adaptive
    same_foot = np.diff(r.fine_swing_step) == 0
    v = np.abs(np.diff(r.fine_swing, axis=0))[same_foot] / r.params.simulation.fine_step
    assert v.max() > 0.1  # the feet do swing
    assert np.all(v <= np.array(r.params.robot.max_swing_speed) + 1e-9)


def test_arc_and_side_paths_walk():
    for overrides in (["gait.path=arc", "gait.turn_radius=1.0"],
                      ["gait.path=side", "gait.step_length=0.04"]):  # fmt: skip
        p = load_params(overrides=overrides)
        s = summarize(simulate(with_mode(p, "adaptive")))
        assert not s["fell"], (overrides, s["fall_detail"])
        assert s["cop_margin_violation_max_m"] <= 1e-6


def test_octagon_sole_walks():
    """Any convex sole: an octagon inside HRP-2's rectangle (4 two-sided rows per sample)."""
    a, b, c = 0.1086, 0.069, 0.03
    octagon = [[a, -b + c], [a, b - c], [a - c, b], [-a + c, b], [-a, b - c], [-a, -b + c],
               [-a + c, -b], [a - c, -b]]  # fmt: skip
    p = load_params(overrides=[f"robot.sole={octagon}"])
    r = simulate(p)
    s = summarize(r)
    assert not s["fell"], s["fall_detail"]
    assert s["cop_margin_violation_max_m"] <= 1e-6 and s["cop_sole_violation_max_m"] <= 0
