"""Sole polygons: half-spaces, rows, the start/stop double-support polygon, signed distances."""

import numpy as np
import pytest

from walkopt.exceptions import ConfigError
from walkopt.geometry.sole import Sole, convex_hull, signed_distance


def test_rectangle_rows_are_two_sided():
    s = Sole.rectangle(0.2172, 0.138)
    assert s.n_rows == 2
    np.testing.assert_allclose(sorted(s.offsets), [0.069, 0.069, 0.1086, 0.1086])


def test_hexagon_has_three_two_sided_rows_and_a_triangle_none():
    a = np.linspace(0, 2 * np.pi, 7)[:-1]
    assert Sole.from_vertices(0.1 * np.column_stack([np.cos(a), np.sin(a)])).n_rows == 3
    tri = Sole.from_vertices(np.array([[0.1, 0.0], [-0.05, 0.08], [-0.05, -0.08]]))
    assert tri.n_rows == 3 and all(o == -1 for _, o in tri.rows)


def test_bad_polygons():
    with pytest.raises(ConfigError, match="clockwise"):
        Sole.from_vertices(np.array([[0.1, 0.1], [0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1]]))
    with pytest.raises(ConfigError, match="foot centre"):
        Sole.from_vertices(np.array([[0.1, 0.1], [0.2, 0.1], [0.2, 0.2], [0.1, 0.2]]))


def test_double_support_polygon_is_the_hull_side_by_side():
    s = Sole.rectangle(0.2, 0.1)
    v = np.array([0.0, 0.2])
    b = s.offsets + s.double_support_extension(v)
    mid = v / 2
    hull = convex_hull(np.vstack([s.world_vertices([0, 0], 0), s.world_vertices(v, 0)]))
    rng = np.random.default_rng(0)
    for p in rng.uniform(-0.2, 0.4, size=(500, 2)):
        inside_poly = np.all(s.normals @ (p - mid) <= b + 1e-12)
        assert inside_poly == (signed_distance(p, hull) <= 1e-12)


def test_double_support_polygon_is_conservative_otherwise():
    s = Sole.rectangle(0.2, 0.1)
    v = np.array([0.1, 0.2])  # diagonal: no extension, the sole around the midpoint
    np.testing.assert_array_equal(s.double_support_extension(v), 0)


def test_signed_distance():
    sq = Sole.rectangle(0.2, 0.2).vertices
    assert signed_distance(np.zeros(2), sq) == pytest.approx(-0.1)
    assert signed_distance(np.array([0.15, 0.0]), sq) == pytest.approx(0.05)
