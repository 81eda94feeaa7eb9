"""(5)-(8) against a step-by-step rollout of (1), and against the closed forms of FORMULATION.md §2."""

import numpy as np
import pytest

from walkopt.exceptions import ConfigError
from walkopt.model.dynamics import LIPM
from walkopt.model.predictions import prediction_matrices


@pytest.mark.parametrize("T,N,h", [(0.1, 15, 0.814), (0.05, 7, 0.6), (0.2, 1, 1.1), (0.1, 30, 0.9)])
def test_predictions_equal_rollout(T, N, h):
    rng = np.random.default_rng(N)
    P = prediction_matrices(T, N, h)
    model = LIPM(h)
    x0, jerks = rng.normal(size=3), rng.normal(size=N)
    x, rows = x0.copy(), []
    for j in jerks:
        x = model.step(x, j, T)
        rows.append(x.copy())
    rows = np.array(rows)
    np.testing.assert_allclose(P.Pps @ x0 + P.Ppu @ jerks, rows[:, 0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(P.Pvs @ x0 + P.Pvu @ jerks, rows[:, 1], atol=1e-12, rtol=0)
    np.testing.assert_allclose(P.Pas @ x0 + P.Pau @ jerks, rows[:, 2], atol=1e-12, rtol=0)
    np.testing.assert_allclose(P.Pzs @ x0 + P.Pzu @ jerks, model.cop(rows.T), atol=1e-12, rtol=0)


def test_closed_forms():
    T, N, h, g = 0.1, 15, 0.814, 9.81
    P = prediction_matrices(T, N, h, g)
    for i in range(1, N + 1):
        np.testing.assert_allclose(P.Pps[i - 1], [1, i * T, i**2 * T**2 / 2], atol=1e-14)
        np.testing.assert_allclose(P.Pzs[i - 1], [1, i * T, i**2 * T**2 / 2 - h / g], atol=1e-14)
        for j in range(1, N + 1):
            d = i - j
            ppu = (1 + 3 * d + 3 * d**2) * T**3 / 6 if j <= i else 0.0
            pvu = (1 + 2 * d) * T**2 / 2 if j <= i else 0.0
            pzu = ppu - T * h / g if j <= i else 0.0
            assert P.Ppu[i - 1, j - 1] == pytest.approx(ppu, abs=1e-14)
            assert P.Pvu[i - 1, j - 1] == pytest.approx(pvu, abs=1e-14)
            assert P.Pzu[i - 1, j - 1] == pytest.approx(pzu, abs=1e-14)


def test_bad_horizon():
    with pytest.raises(ConfigError, match="gait.horizon"):
        prediction_matrices(0.1, 0, 0.8)
    with pytest.raises(ConfigError, match="gait.sampling_period"):
        prediction_matrices(-0.1, 5, 0.8)
