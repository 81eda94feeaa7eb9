"""Whole-body motion of a Pinocchio humanoid from a closed-loop run: robot, swing feet, IK.

Needs the ``viz`` extra (pin, example-robot-data)."""
