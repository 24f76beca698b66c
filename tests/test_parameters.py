"""Every estimator takes keyword-only parameters, states their constraints in one table and checks it first in fit."""

from __future__ import annotations

import inspect

import pytest

from pingpong_irl.cluster import DPMIRL, EMIRL, DPGMMClustering, cluster_styles
from pingpong_irl.errors import FitError, ParameterError, PingPongIRLError
from pingpong_irl.irl import MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, ShotSampler
from pingpong_irl.parameters import check_parameters, float_dtype, make_from, positive, positive_or_none

ESTIMATORS = (MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, ShotSampler, DPGMMClustering, DPMIRL, EMIRL)

UNCHECKED = {"features", "random_state", "speed_range", "elevation_range", "solvers"}
"""Parameters whose values are checked against the data they meet (feature names, ranges) or by the generator."""

BAD_VALUES = [
    (MaxMarginGameIRL, "discount", 0.0), (MaxMarginStateIRL, "variant", "hard"), (RelativeEntropyIRL, "delta", 1.0),
    (DPGMMClustering, "reduce", "ica"), (DPGMMClustering, "n_components", 0), (DPGMMClustering, "noise_prior", 1),
    (EMIRL, "criterion", "aic"), (EMIRL, "dtype", "int8"), (EMIRL, "n_clusters", 0),
    (DPMIRL, "alpha", 0.0), (DPMIRL, "alpha_prior", (1.0, -1.0)), (DPMIRL, "n_sweeps", 1),
    (DPMIRL, "coarsening", float("nan")), (DPMIRL, "progress", "yes"),
]


def test_parameter_error_is_a_package_error_and_a_value_error():
    assert issubclass(ParameterError, PingPongIRLError) and issubclass(ParameterError, ValueError)


@pytest.mark.parametrize("estimator", ESTIMATORS, ids=lambda c: c.__name__)
def test_init_takes_keyword_only_parameters(estimator):
    parameters = list(inspect.signature(estimator.__init__).parameters.values())[1:]
    assert parameters and all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in parameters)
    with pytest.raises(TypeError):
        estimator(1)


@pytest.mark.parametrize("estimator", ESTIMATORS, ids=lambda c: c.__name__)
def test_the_constraint_table_names_every_parameter_and_accepts_the_defaults(estimator):
    names = set(estimator._get_param_names())
    table = estimator._parameter_constraints
    assert set(table) <= names, sorted(set(table) - names)
    assert names - set(table) <= UNCHECKED, sorted(names - set(table) - UNCHECKED)
    check_parameters(estimator())  # the defaults pass


@pytest.mark.parametrize(("estimator", "name", "value"), BAD_VALUES,
                         ids=[f"{c.__name__}-{n}" for c, n, _ in BAD_VALUES])
def test_fit_refuses_a_bad_parameter_before_reading_any_data(estimator, name, value):
    model = estimator(**{name: value})
    with pytest.raises(ParameterError, match=rf"^{estimator.__name__}: parameter '{name}' expected .+, got "):
        model.fit(None, None)  # the check comes first: the missing data is never reached


def test_dpm_irl_refuses_a_burn_in_as_long_as_the_chain():
    with pytest.raises(ParameterError, match="'burn_in' expected fewer than n_sweeps"):
        DPMIRL(n_sweeps=10, burn_in=10).fit(None)


def test_shared_rules_accept_what_they_say_and_refuse_the_rest():
    assert [positive(v) is None for v in (1, 0.5, 0, -1, float("inf"), True, "1")] == [True, True] + [False] * 5
    assert positive_or_none(None) is None and positive_or_none(0) is not None
    assert [float_dtype(v) is None for v in ("float32", "float64", "int64", "no such dtype")] == [
        True, True, False, False]


def test_make_from_names_an_unknown_method_and_an_unknown_parameter():
    methods = {"em": EMIRL}
    assert make_from(methods, "em", {"n_clusters": 2}).n_clusters == 2
    with pytest.raises(FitError, match="^method: expected one of em, got 'kmeans'"):
        make_from(methods, "kmeans", {})
    with pytest.raises(FitError, match="^n_sweeps: not a parameter of EMIRL"):
        make_from(methods, "em", {"n_sweeps": 10})


def test_cluster_styles_refuses_an_unknown_method_before_building_candidate_sets():
    with pytest.raises(FitError, match="^method: expected one of dpgmm, dpm-irl, em"):
        cluster_styles(None, "kmeans")


def test_cluster_styles_refuses_a_bad_parameter_before_building_candidate_sets():
    with pytest.raises(ParameterError, match="^EMIRL: parameter 'criterion'"):
        cluster_styles(None, "em", criterion="aic")
