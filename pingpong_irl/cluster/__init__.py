"""Style clustering: which players share a reward, with the number of styles unknown.

Everything here consumes candidate sets (:func:`pingpong_irl.irl.candidate_sets`): each
player's non-serve shots, each against alternatives drawn at its state, under one
shared feature scale. Three methods give a :class:`ClusterResult`:

* :class:`DPGMMClustering` (``"dpgmm"``), the fast path: a Dirichlet-process Gaussian
  mixture over per-player RE weight vectors;
* :class:`DPMIRL` (``"dpm-irl"``): model-free DPM-IRL after Choi & Kim (2012), a
  Chinese-restaurant process over players with one RE reward per cluster, sampled by
  Gibbs (Neal's algorithm 8), birth–death moves and MALA;
* :class:`EMIRL` (``"em"``): an EM mixture of RE rewards with the number of clusters
  fixed or chosen by BIC or held-out likelihood, the baseline that shows what the DP
  prior adds.

:func:`cluster_styles` runs one of them from a stroke table.
"""

from .crp import cluster_count_distribution, crp_log_prior, expected_clusters, sample_alpha
from .dpgmm import DPGMMClustering
from .dpm_irl import DPMIRL
from .em import EMIRL
from .likelihood import PlayerLikelihood, reference_log_likelihood
from .mala import mala_step
from .metrics import adjusted_rand_index, anid, split_rhat
from .result import ClusterResult
from .styles import METHODS, cluster_styles, make_clusterer

__all__ = [
    "DPGMMClustering", "DPMIRL", "EMIRL", "ClusterResult", "METHODS", "cluster_styles", "make_clusterer",
    "PlayerLikelihood", "reference_log_likelihood",
    "cluster_count_distribution", "crp_log_prior", "expected_clusters", "sample_alpha", "mala_step",
    "adjusted_rand_index", "anid", "split_rhat",
]
