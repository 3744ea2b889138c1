"""The Morris screening against a function whose effects are known in closed form."""

import numpy as np
import pytest

from tmflutter.errors import InputError
from tmflutter.study.screening import MAX_RUNS, morris_design, morris_effects


def test_morris_recovers_known_effects():
    """f = 40 a − 0.5 b + c d with a on [0, 0.1] and b on [2, 6], c, d on [0, 1] (plus an inert e):
    the elementary effects of a and b are exactly their slopes times their ranges (μ* = 4 and 2 per
    range width, μ = 4 and −2, σ = 0: linear, no interaction); c and d interact (each one's effect is
    the other's value: μ* between 0 and 1, σ > 0); e has none."""
    bounds = {"a": (0.0, 0.1), "b": (2.0, 6.0), "c": (0.0, 1.0), "d": (0.0, 1.0), "e": (-2.0, 3.0)}
    X = morris_design(bounds, trajectories=40, seed=1)
    assert X.shape == (40 * 6, 5)
    y = 40 * X[:, 0] - 0.5 * X[:, 1] + X[:, 2] * X[:, 3]
    s = morris_effects(bounds, X, y, seed=1)
    assert s.mu_star[0] == pytest.approx(4.0, rel=1e-9) and s.sigma[0] == pytest.approx(0.0, abs=1e-9)
    assert s.mu_star[1] == pytest.approx(2.0, rel=1e-9) and s.sigma[1] == pytest.approx(0.0, abs=1e-9)
    assert s.mu[0] == pytest.approx(4.0, rel=1e-9) and s.mu[1] == pytest.approx(-2.0, rel=1e-9)
    for k in (2, 3):  # the effect of c is Δc · d with d on the grid {0, 1/3, 2/3, 1}: mean 1/2
        assert 0.3 < s.mu_star[k] < 0.7 and s.sigma[k] > 0.1
    assert s.mu_star[4] == pytest.approx(0.0, abs=1e-12)
    assert s.ranking()[:2] == ["a", "b"] and s.ranking()[-1] == "e"


def test_bad_screenings_are_refused():
    """A range without width, too few trajectories, more runs than the limit: one line each."""
    with pytest.raises(InputError, match="has no width"):
        morris_design({"CLa": (6.5, 6.5)}, 4)
    with pytest.raises(InputError, match="at least 2 trajectories"):
        morris_design({"CLa": (6.0, 7.0)}, 1)
    with pytest.raises(InputError, match=f"more than the {MAX_RUNS}"):
        morris_design({f"p{k}": (0.0, 1.0) for k in range(9)}, MAX_RUNS)
    X = morris_design({"CLa": (6.0, 7.0)}, 4)
    with pytest.raises(InputError, match="one finite output per run"):
        morris_effects({"CLa": (6.0, 7.0)}, X, np.full(len(X), np.nan))
