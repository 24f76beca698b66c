"""Linear-cost fitting: the working-set soft margin and the quadratic continuation against their references."""

import warnings

import numpy as np
import pytest

from pingpong_irl import FitWarning, compute_features, window_members
from pingpong_irl.features import OUTCOME_CODES
from pingpong_irl.irl import ShotSampler, margins
from pingpong_irl.irl.continuation import _Quadratic, later_targets
from pingpong_irl.irl.shots import serves
from pingpong_irl.strokes import validate_strokes
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy
from pingpong_irl.windows import rally_codes


@pytest.mark.parametrize(("seed", "part_rows"), [(0, 800), (1, 800), (2, 150)])
def test_working_set_soft_margin_reaches_the_whole_programs_optimum(monkeypatch, seed, part_rows):
    """From a small part's optimum (150 rows: a poor start, the trust region must hold the steps back)."""
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=5)
    differences = rng.normal(size=(6000, 5)) + 0.3 * direction  # many rows on each side of the kink
    names = ["a", "b", "c", "won", "lost"]
    whole = margins.soft_margin(differences, names, ("CLARABEL", "SCS"), "test")
    rounds = []
    original = margins._soft_program
    monkeypatch.setattr(margins, "WORKING_SET_ROWS", part_rows)
    monkeypatch.setattr(margins, "_soft_program", lambda rows, *a: rounds.append(len(rows)) or original(rows, *a))
    part = margins.soft_margin(differences, names, ("CLARABEL", "SCS"), "test")
    assert len(rounds) >= 2 and max(rounds) < len(differences)  # solved on parts, never whole
    assert part[3] == pytest.approx(whole[3], abs=1e-7)
    np.testing.assert_allclose(part[0], whole[0], atol=1e-4)
    assert np.abs(part[0][:3]).sum() <= 1 + 1e-6


def test_quadratic_continuation_recovers_a_quadratic_surface_and_its_cost_is_per_query():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(3000, 4))
    x[:, 3] = 2.0  # a constant input carries nothing and is left out
    truth = np.column_stack([1 + x[:, 0] * x[:, 1] - 0.5 * x[:, 2] ** 2, x[:, 1]])
    model = _Quadratic().fit(x, truth + rng.normal(scale=0.1, size=truth.shape))
    test = rng.normal(size=(50_000, 4))
    test[:, 3] = 2.0
    expected = np.column_stack([1 + test[:, 0] * test[:, 1] - 0.5 * test[:, 2] ** 2, test[:, 1]])
    assert np.abs(model.predict(test) - expected).max() < 0.1  # predicted in blocks, larger than one block
    assert model.coef_.shape == (3 + 6, 2)


def test_quadratic_continuation_predicts_held_out_later_windows_as_well_as_the_neighbours():
    toy = boltzmann_toy(2000, random_state=2)
    strokes = validate_strokes(toy.strokes)
    names = list(TOY_FEATURES)
    values = compute_features(strokes).values[names].to_numpy(dtype=float)
    members = window_members(strokes, 2)
    rows = np.flatnonzero(~serves(strokes))
    expert = rows[strokes["hitter"].to_numpy()[rows] == "expert"]
    half = np.random.default_rng(0).random(rally_codes(strokes).max() + 1) < 0.5  # rallies held out at random
    train, test = expert[half[rally_codes(strokes)[expert]]], expert[~half[rally_codes(strokes)[expert]]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        fits = {model: ShotSampler(n_alternatives=8, n_aims=4, continuation=model).fit(
            strokes, values, members, rows, train, 2, 0) for model in ("quadratic", "neighbours")}
    shots = fits["quadratic"].shots_of(strokes)
    test = test[shots.outcome[test] == OUTCOME_CODES["in"]]
    realised = later_targets(values, members, test)
    error = {}
    for model, sampler in fits.items():
        a, b = sampler.continuation_.predict(shots, test, shots.observed(test))
        error[model] = float(((np.hstack([a, b[:, 0]]) - realised) ** 2).mean())
    spread = float(((realised - realised.mean(axis=0)) ** 2).mean())
    assert error["quadratic"] <= 1.05 * error["neighbours"]
    assert error["quadratic"] < spread  # better than the mean
    assert fits["quadratic"].describe()["continuation"].startswith("quadratic")
    assert fits["neighbours"].describe()["continuation_k_neighbors"] >= 10
