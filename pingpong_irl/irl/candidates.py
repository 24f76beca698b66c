"""Candidate sets: every non-serve stroke of some players against alternatives drawn at its own state.

This is the interface the style clustering builds on (:mod:`pingpong_irl.cluster`). RE
with sampled alternatives (:class:`~pingpong_irl.irl.RelativeEntropyIRL`) turns each
stroke into a set: the observed H-window (mean features) first, then K alternatives
drawn at the stroke's state from the stated proposal, with their outcomes and later
window strokes estimated by the models of :mod:`pingpong_irl.irl.sampler`.
Under a reward θ (per std of the features) the conditional likelihood of the observed
shot is the softmax of θ·F over its set's valid candidates.

:func:`candidate_sets` builds the sets of several players at once, with one feature
scale and one regression shared by all of them, so that per-player likelihoods under
a common reward are comparable. The contract is the signature and the fields of
:class:`CandidateSets`; how the alternatives are drawn is RE's and may change with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..errors import FitError
from .data import prepare_strokes
from .scaling import FeatureScale, select_columns


@dataclass(frozen=True)
class CandidateSets:
    """n candidate sets of C = K + 1 candidates over d standardised features, the observed shot first.

    ``candidates`` (n, C, d) are (F − mean)/std under ``scale`` (invalid candidates hold
    0); ``valid`` (n, C) says which candidates are usable (column 0, the observed shot,
    always is); ``player`` (n,) is each set's hitter id and ``rally`` (n,) an integer code
    of its rally (for resampling whole rallies); ``names`` the d features; ``scale`` their
    raw-unit mean and std (a table with columns ``mean`` and ``std`` indexed by feature);
    ``diagnostics`` how the sets were made (proposal, regression, strokes used and left out).
    """

    candidates: np.ndarray
    valid: np.ndarray
    player: np.ndarray
    rally: np.ndarray
    names: tuple[str, ...]
    scale: pd.DataFrame
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        c, v = np.asarray(self.candidates, dtype=float), np.asarray(self.valid, dtype=bool)
        if c.ndim != 3 or v.shape != c.shape[:2]:
            raise FitError(f"candidates: expected (n, C, d) features with an (n, C) validity mask, got shapes "
                           f"{c.shape} and {v.shape}.")
        if len(c) and not v[:, 0].all():
            raise FitError("valid: the observed shot (column 0) of every set must be valid.")
        if not np.isfinite(c[v]).all():
            raise FitError("candidates: valid candidates hold NaN or infinite features; expected finite values.")
        if len(self.player) != len(c) or len(self.rally) != len(c):
            raise FitError(f"player, rally: expected one entry per set ({len(c)}), got {len(self.player)} and "
                           f"{len(self.rally)}.")
        if len(self.names) != c.shape[2] or list(self.scale.index) != list(self.names):
            raise FitError(f"names, scale: expected {c.shape[2]} feature names matching the scale's rows.")
        object.__setattr__(self, "candidates", np.where(v[..., None], c, 0.0))
        object.__setattr__(self, "valid", v)
        object.__setattr__(self, "player", np.asarray(self.player, dtype=object).astype(str))
        object.__setattr__(self, "rally", np.asarray(self.rally, dtype=np.int64))
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def players(self) -> tuple[str, ...]:
        """Give the players who have sets, in order of first appearance."""
        return tuple(pd.unique(self.player))

    def subset(self, rows) -> CandidateSets:
        """Give the sets on ``rows`` (positions or a boolean mask), same scale and names."""
        rows = np.asarray(rows)
        return CandidateSets(self.candidates[rows], self.valid[rows], self.player[rows], self.rally[rows],
                             self.names, self.scale, dict(self.diagnostics))

    def of_players(self, players) -> CandidateSets:
        """Give the sets of ``players`` (ids) only."""
        return self.subset(np.isin(self.player, list(players)))


def candidate_sets(strokes: pd.DataFrame, players, horizon: int = 1, *, baseline=None, features=None,
                   n_alternatives: int = 32, random_state=None) -> CandidateSets:
    """Give the candidate sets of every non-serve stroke of ``players`` (ids) in the FULL stroke table.

    As RE's sampled fit builds its sets (:mod:`.sampler`), but for all the players at
    once: one feature scale over the players' and the ``baseline`` players' windows
    (default: every other player who hits), one outcome model over those strokes, one
    continuation (H > 1) over the players' own strokes. The recorded shot is one
    candidate, scored where it came down with the same outcome model as its alternatives
    (RE's latent aims reduce to it for a small execution error); a failed ball whose
    landing is unknown is scored as the alternatives' expectation weighted by their
    chances of failing. Features constant over the strokes are left out (named in
    ``diagnostics["constant_features"]``).
    """
    from .sampler import ShotSampler
    from .shots import serves

    data = prepare_strokes(strokes, players, baseline, horizon, features, needs_baseline=False)
    serve = serves(data.strokes)
    own, other = data.expert_rows[~serve[data.expert_rows]], data.baseline_rows[~serve[data.baseline_rows]]
    if len(own) < 2:
        raise FitError(f"players: {len(own)} usable non-serve strokes of {', '.join(data.experts)}; expected at "
                       f"least two.")
    rows = np.concatenate([own, other])
    full = FeatureScale.of(data.windows[rows], data.names)
    constant = full.constant()
    keep = [i for i, n in enumerate(full.names) if n not in constant]
    if not keep:
        raise FitError("features: every feature is constant over these players' strokes; expected one that varies.")
    scale = full.select([full.names[i] for i in keep])
    rng = np.random.default_rng(random_state)
    sampler = ShotSampler(n_alternatives=int(n_alternatives), n_aims=0).fit(
        data.strokes, select_columns(data.values, keep), data.members, rows, own, int(horizon),
        int(rng.integers(2**31)))
    sets = sampler.choice_sets(data.strokes, own, scale.names, rng)
    valid = np.isfinite(sets.options_log_weight)
    candidates = scale.transform(np.nan_to_num(sets.options))
    diagnostics = {"horizon": int(horizon), "players": list(data.experts), "baseline": list(data.baseline),
                   "n_sets": len(sets.rows), "n_alternatives": int(n_alternatives),
                   "valid_alternatives": int(valid[:, 1:].sum()), "serves_left_out": int(serve[data.expert_rows].sum()),
                   "baseline_strokes_in_outcomes": len(other), "constant_features": constant,
                   "alternatives": {**sampler.describe(), **sets.info}, **data.info}
    hitter = data.strokes["hitter"].astype(str).to_numpy()[sets.rows]
    return CandidateSets(candidates, valid, hitter, data.rally[sets.rows], scale.names, scale.to_frame(), diagnostics)
