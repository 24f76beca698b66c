"""The continuation's fast algebra gives what the plain computation gives: scikit-learn's RidgeCV penalty and
coefficients, and the same predictions when a stroke's shots share its state terms."""

import numpy as np
import pytest
from sklearn.linear_model import RidgeCV

from pingpong_irl.irl.continuation import RIDGE_PENALTIES, _Quadratic, ridge_gcv


@pytest.mark.parametrize("n, q, t", [(400, 60, 5), (40, 90, 3), (300, 8, 1)])
def test_ridge_penalty_and_coefficients_equal_ridgecv(n, q, t):
    rng = np.random.default_rng(n + q)
    inputs = rng.normal(size=(n, q))
    targets = inputs[:, :3] @ rng.normal(size=(3, t)) + 2.0 * rng.normal(size=(n, t)) + 5.0
    reference = RidgeCV(alphas=RIDGE_PENALTIES).fit(inputs, targets)
    coef, intercept, penalty = ridge_gcv(inputs, targets, RIDGE_PENALTIES)
    assert penalty == reference.alpha_
    np.testing.assert_allclose(coef, reference.coef_.reshape(t, q).T, atol=1e-10)
    np.testing.assert_allclose(intercept, np.ravel(reference.intercept_), atol=1e-10)


def test_grouped_predictions_equal_the_plain_ones():
    rng = np.random.default_rng(3)
    n, k, s, a = 30, 7, 6, 4
    train = rng.normal(size=(500, s + a))
    train[:, 2] = 1.0  # a constant state input and a constant action input: left out of the terms
    train[:, s + 1] = 3.0
    model = _Quadratic().fit(train, rng.normal(size=(500, 4)) + train[:, :1] * train[:, s:s + 1])
    state, action = rng.normal(size=(n, s)), rng.normal(size=(n, k, a))
    state[:, 2] = 1.0
    plain = np.concatenate([np.broadcast_to(state[:, None], (n, k, s)), action], axis=-1).reshape(n * k, -1)
    np.testing.assert_allclose(model.predict_grouped(state, action), model.predict(plain).reshape(n, k, -1),
                               atol=1e-12)
