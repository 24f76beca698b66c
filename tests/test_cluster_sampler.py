"""DPM-IRL's parts against known answers: the CRP prior, MALA on a Gaussian, the vectorised likelihood."""

from math import exp, lgamma, log

import numpy as np
import pandas as pd
import pytest

from pingpong_irl.cluster import (
    PlayerLikelihood,
    cluster_count_distribution,
    expected_clusters,
    mala_step,
    reference_log_likelihood,
)
from pingpong_irl.cluster.likelihood import laplace_proposals
from pingpong_irl.cluster.mala import langevin_mean
from pingpong_irl.cluster.sampler import SamplerSettings, run_chain
from pingpong_irl.irl import CandidateSets
from pingpong_irl.testing.candidates import synthetic_candidate_sets


def stirling_first_kind(n: int) -> list[int]:
    """Unsigned Stirling numbers of the first kind |s(n, k)|, k = 0 … n, in exact integers."""
    row = [1]
    for m in range(n):
        row = [(m * (row[k] if k < len(row) else 0)) + (row[k - 1] if k >= 1 else 0) for k in range(m + 2)]
    return row


def crp_k_law(n: int, alpha: float) -> np.ndarray:
    s = stirling_first_kind(n)
    log_norm = lgamma(alpha) - lgamma(alpha + n)
    return np.array([s[k] * exp(k * log(alpha) + log_norm) if s[k] else 0.0 for k in range(n + 1)])


def uninformative_sets(n_players: int) -> CandidateSets:
    """One set per player whose candidates are all alike: every reward explains it equally."""
    d, c = 2, 4
    x = np.ones((n_players, c, d))
    names = ("a", "b")
    scale = pd.DataFrame({"mean": [0.0, 0.0], "std": [1.0, 1.0]}, index=pd.Index(names, name="feature"))
    return CandidateSets(x, np.ones((n_players, c), dtype=bool), [f"p{i}" for i in range(n_players)],
                         np.arange(n_players), names, scale)


def test_stirling_law_and_expected_clusters_match_the_closed_forms():
    for n, alpha in ((8, 1.0), (12, 0.5), (30, 3.0)):
        law = crp_k_law(n, alpha)
        assert np.allclose(cluster_count_distribution(n, alpha), law, atol=1e-12)
        assert expected_clusters(n, alpha) == pytest.approx(float(np.arange(n + 1) @ law), rel=1e-10)


@pytest.mark.slow
def test_sampler_without_data_reproduces_the_crp_law_of_the_number_of_clusters():
    n, alpha = 6, 1.5
    sets = uninformative_sets(n)
    lik = PlayerLikelihood(sets)
    modes, chol = laplace_proposals(lik, 1.0)
    trace = run_chain(lik, modes, chol, SamplerSettings(alpha=alpha, n_sweeps=2500, burn_in=100), seed=3)
    k = np.array([len(t) for t in trace.thetas])
    observed = np.bincount(k, minlength=n + 1) / len(k)
    law = crp_k_law(n, alpha)
    assert 0.5 * np.abs(observed - law).sum() < 0.06
    assert k.mean() == pytest.approx(sum(alpha / (alpha + i) for i in range(n)), abs=0.15)


@pytest.mark.slow
def test_sampler_without_data_keeps_the_gamma_prior_of_alpha():
    sets = uninformative_sets(5)
    lik = PlayerLikelihood(sets)
    modes, chol = laplace_proposals(lik, 1.0)
    shape, rate = 2.0, 1.0
    trace = run_chain(lik, modes, chol, SamplerSettings(alpha=1.0, alpha_prior=(shape, rate), n_sweeps=3000,
                                                       burn_in=100), seed=5)
    assert trace.alpha.mean() == pytest.approx(shape / rate, rel=0.12)


def test_mala_reproduces_the_mean_and_covariance_of_a_gaussian_target():
    mean = np.array([1.0, -2.0])
    cov = np.array([[1.0, 0.6], [0.6, 2.0]])
    precision = np.linalg.inv(cov)

    def target(x):
        diff = x - mean
        return -0.5 * np.einsum("ij,jk,ik->i", diff, precision, diff), -diff @ precision

    rng = np.random.default_rng(0)
    x = np.zeros((1, 2))
    log_f, grad = target(x)
    draws, accepted = [], 0
    for _ in range(20000):
        x, log_f, grad, ok = mala_step(x, log_f, grad, np.array([0.9]), target, rng)
        draws.append(x[0])
        accepted += int(ok[0])
    draws = np.array(draws[1000:])
    assert np.allclose(draws.mean(axis=0), mean, atol=0.1)
    assert np.allclose(np.cov(draws, rowvar=False), cov, atol=0.2)
    assert 0.3 < accepted / 20000 < 0.95


def test_langevin_proposal_moves_up_the_gradient_of_the_log_density():
    # Target N(0, 1) at x = 2: ∇log f = −2, so the proposal mean lies between 0 and 2.
    mean = langevin_mean(np.array([[2.0]]), np.array([[-2.0]]), np.array([0.5]))
    assert mean[0, 0] == pytest.approx(2.0 - 0.5 ** 2 / 2 * 2.0)


def test_vectorised_likelihood_and_gradient_match_the_plain_loop():
    rng = np.random.default_rng(1)
    sets, _ = synthetic_candidate_sets(rng.normal(size=(2, 5)), 3, 40, n_candidates=7, random_state=2)
    valid = sets.valid.copy()
    valid[::3, 4:] = False  # some sets with fewer candidates
    sets = CandidateSets(sets.candidates, valid, sets.player, sets.rally, sets.names, sets.scale)
    lik = PlayerLikelihood(sets)
    theta = rng.normal(size=(4, 5))
    value, grad = lik.evaluate(theta, gradient=True)
    assert np.allclose(value, reference_log_likelihood(sets, lik.players, theta), atol=1e-9)
    eps = 1e-6
    bumped = theta.copy()
    bumped[2, 3] += eps
    numeric = (reference_log_likelihood(sets, lik.players, bumped)[:, 2]
               - reference_log_likelihood(sets, lik.players, theta)[:, 2]) / eps
    assert np.allclose(grad[:, 2, 3], numeric, atol=1e-4)
    own = rng.normal(size=(lik.n_players, 2, 5))
    expected = np.array([reference_log_likelihood(sets, [p], own[i])[0] for i, p in enumerate(lik.players)])
    assert np.allclose(lik.evaluate_own(own), expected, atol=1e-9)


def test_coarsening_raises_each_players_likelihood_to_a_over_a_plus_n():
    rng = np.random.default_rng(4)
    sets, _ = synthetic_candidate_sets(rng.normal(size=(1, 3)), 2, 30, n_candidates=5, random_state=5)
    theta = rng.normal(size=(2, 3))
    exact = PlayerLikelihood(sets).evaluate(theta)
    coarse = PlayerLikelihood(sets, coarsening=10.0).evaluate(theta)
    assert np.allclose(coarse, exact * 10.0 / (10.0 + 30.0))


def test_float32_products_stay_within_a_thousandth_of_a_nat_per_player():
    rng = np.random.default_rng(6)
    sets, _ = synthetic_candidate_sets(rng.normal(size=(2, 6)), 2, 200, n_candidates=9, random_state=7)
    theta = rng.normal(size=(3, 6))
    exact = reference_log_likelihood(sets, sets.players, theta)
    assert np.abs(PlayerLikelihood(sets, dtype=np.float32).evaluate(theta) - exact).max() < 1e-3


def test_one_player_likelihood_matches_the_matrix_and_its_gradient():
    rng = np.random.default_rng(8)
    sets, _ = synthetic_candidate_sets(rng.normal(size=(2, 4)), 2, 30, n_candidates=6, random_state=9)
    lik = PlayerLikelihood(sets, coarsening=20.0)
    theta = rng.normal(size=(3, 4))
    value, grad = lik.evaluate(theta, gradient=True)
    for i in range(lik.n_players):
        one, one_grad = lik.player(i, theta, 2)
        assert np.allclose(one, value[i]) and np.allclose(one_grad, grad[i, :2])


def test_the_bound_of_each_players_penalised_optimum_holds_so_early_rejection_gives_the_full_answer():
    from pingpong_irl.cluster.sampler import _State

    rng = np.random.default_rng(10)
    sets, _ = synthetic_candidate_sets(rng.normal(size=(2, 4)), 3, 40, n_candidates=6, random_state=11)
    lik = PlayerLikelihood(sets, coarsening=100.0)
    modes, chol = laplace_proposals(lik, 1.0)
    state = _State(lik, SamplerSettings(), modes, chol, np.random.default_rng(0))
    players = np.arange(lik.n_players)
    for _ in range(40):
        theta = modes[players] + rng.normal(0.0, rng.choice([0.1, 1.0]), (lik.n_players, 4))
        fits = np.array([lik.player(i, theta[i])[0][0] for i in players])
        penalised = fits - (theta * theta).sum(axis=1) / 2.0
        assert (penalised <= state.top + 1e-6).all()  # no reward beats a player's own penalised optimum
        current = state.L[players, state.c]
        for log_u in rng.normal(0.0, 5.0, 3) + (fits - current).sum():
            assert state._gain_reaches(log_u, 0.0, players, theta, current) == ((fits - current).sum() > log_u)
