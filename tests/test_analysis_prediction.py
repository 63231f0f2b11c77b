"""The prediction of P(f_z) from P(f) (granstudy.analysis.prediction)."""

import numpy as np
import pytest

from granstudy.analysis import distributions as dist
from granstudy.analysis.prediction import per_realization_prediction, predict_fz, sin_cdf


def test_exponential_force_distribution_against_monte_carlo():
    rng = np.random.default_rng(0)
    n = 400_000
    f = rng.exponential(1.0, n)
    real = np.zeros(n, dtype=int)
    edges = dist.uniform_edges(4.0, 40)
    predicted = predict_fz(f, real, edges, dist.Bootstrap.draw(1, 2, seed=0)).density
    # direct Monte Carlo: draw independent uniform angles, rescale f sin(phi) by its own mean
    fz = f * np.sin(rng.uniform(0, np.pi, n))
    fz /= fz.mean()
    counts = np.histogram(fz, edges)[0]
    width = np.diff(edges)
    measured = counts / (n * width)
    sigma = np.sqrt(np.maximum(counts, 1)) / (n * width)
    assert np.all(np.abs(predicted - measured) < 5 * sigma + 2e-3 * measured)


def test_constant_force_gives_the_arcsine_law():
    # f = 1 for every contact: f sin(phi) has density (2/pi) / sqrt(1 - s^2); in units of its
    # mean 2/pi the bin [y0, y1] holds (2/pi) (arcsin(2 y1 / pi) - arcsin(2 y0 / pi))
    f = np.ones(10)
    edges = np.linspace(0, np.pi / 2, 11)
    binned = per_realization_prediction(f, np.zeros(10, dtype=int), 1, edges)[0] / 10
    expected = (2 / np.pi) * np.diff(np.arcsin(2 * edges / np.pi))
    np.testing.assert_allclose(binned, expected, rtol=1e-12)
    assert binned.sum() == pytest.approx(1.0)


def test_prediction_is_in_units_of_its_own_mean():
    rng = np.random.default_rng(1)
    f = 7.0 * rng.gamma(3.0, 1.0, 20_000)  # any units
    edges = dist.uniform_edges(6.0, 600)
    hist = predict_fz(f, np.zeros(f.size, dtype=int), edges, dist.Bootstrap.draw(1, 2, seed=0))
    centres = 0.5 * (edges[1:] + edges[:-1])
    width = np.diff(edges)
    assert np.sum(hist.density * width) == pytest.approx(1.0, abs=1e-3)
    assert np.sum(centres * hist.density * width) == pytest.approx(1.0, abs=5e-3)


def test_prediction_has_bootstrap_errors():
    rng = np.random.default_rng(2)
    r = 50
    f = rng.exponential(1.0, r * 100)
    real = np.repeat(np.arange(r), 100)
    hist = predict_fz(f, real, dist.uniform_edges(4.0, 20), dist.Bootstrap.draw(r, 200, seed=0))
    assert np.all(hist.error[:15] > 0) and np.all(hist.error < hist.density)


def test_sin_cdf_limits():
    f = np.array([0.0, 1.0, 2.0])
    np.testing.assert_allclose(sin_cdf(0.0, f), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(sin_cdf(1.0, f), [1.0, 1.0, 1 / 3])
