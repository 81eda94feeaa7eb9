"""Sole polygons: convexity checks, half-spaces, rotation, safety margin, double-support hulls."""

from walkopt.geometry.sole import Sole, convex_hull, rotation, signed_distance

__all__ = ["Sole", "convex_hull", "rotation", "signed_distance"]
