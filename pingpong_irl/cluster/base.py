"""What every clustering method shares: checked parameters, the fitted result's attributes, new players' transfer."""

from __future__ import annotations

import pandas as pd
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from ..parameters import check_parameters
from .result import ClusterResult


class ClusterEstimator(BaseEstimator):
    """Base of the clustering methods: ``fit(sets, players=None)`` sets ``result_``, ``labels_``, ``n_clusters_``.

    Each subclass states its parameters' constraints in ``_parameter_constraints``; ``fit``
    checks them first (:func:`pingpong_irl.parameters.check_parameters`).
    """

    _parameter_constraints: dict = {}

    def transfer(self, sets) -> pd.DataFrame:
        """Give new players' probabilities over the fitted clusters (see :meth:`ClusterResult.transfer`)."""
        check_is_fitted(self, "result_")
        return self.result_.transfer(sets)

    def _check_parameters(self) -> None:
        check_parameters(self)

    def _keep(self, result: ClusterResult):
        """Store the fitted ``result`` and the attributes read from it; give ``self``."""
        self.result_ = result
        self.labels_ = result.labels
        self.n_clusters_ = result.n_clusters
        return self
