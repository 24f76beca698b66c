"""Where RE loses the reward on simulated skilled play: oracle swaps, one ingredient at a time given its true value.

Two simulated subjects play a skilled opponent: a greedy one (H = 1) and a planning one
(H = 2), with the same reward. The default fit (RE, sampled alternatives, H = 1) is
repeated with one ingredient replaced by what the simulator knows:

* **alternatives' outcomes**: the planner's own P(won) and P(lost) of each alternative
  shot at the recorded state, instead of the cross-fitted outcome model;
* **proposal**: the planner's own candidate distribution (uniform aims, speeds up to the
  player's comfort-dependent cap), instead of the learned speed range;
* **execution noise**: every recorded shot as it was intended (the planner's target, no
  latent aims), instead of where the ball went;
* **observed shot's outcomes**: the planner's odds at the observed shot's aims, instead of
  the outcome model's expectation there;
* **the true horizon** (H = 2 for the planning subject);
* **all** of them together.

Every row is fitted at the default ε (Hoeffding's bound on the style features) and at
ε = 0: the tolerance zeroes small style weights and so hides a misspecified choice model,
which ε = 0 shows.

Each row gives the median cosines over seeds and the share of the default's gap (1 − cosine)
the swap closes. Writes the table into docs/rewards.md (between its markers).

    python analysis/reward_decomposition.py [--seeds 3] [--rallies 300] [--out docs/rewards.md]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from pingpong_irl import RelativeEntropyIRL, reward_cosine
from pingpong_irl.fileio import replace_block
from pingpong_irl.irl import ShotSampler, outcomes, shots
from pingpong_irl.irl import sampler as sampler_module
from pingpong_irl.sim import parse_scenario, simulate
from pingpong_irl.sim.planning import MAX_TOPSPIN, Situation, assess, shots_to, speed_cap
from pingpong_irl.studies.simulation_cache import _key, cache_folder

REPO = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- begin decomposition (analysis/reward_decomposition.py) -->", "<!-- end decomposition -->"
SCENARIO = """
[simulation]
seed = 0

[[players]]
id = "opponent"
horizon = 1
rationality = 5.0
execution_noise = 0.05
weights = { cell_long_mid = 0.3, opp_distance = 0.5, won = 3.0, lost = -3.0 }

[[players]]
id = "subject"
horizon = 1
rationality = 8.0
execution_noise = 0.045
max_speed = 26.0
weights = { cell_long_bh = 0.6, cell_short_fh = -0.5, opp_distance = 1.2, elbow_distance = -0.6, ball_speed = 0.08, \
            angle_elevation = -1.0, won = 3.0, lost = -3.0 }

[[matches]]
players = ["subject", "opponent"]
rallies = 450
"""


class Planner:
    """The simulated hitter's own outcome odds and candidate speeds at recorded strokes."""

    def __init__(self, hitter, receiver):
        self.hitter, self.receiver = hitter, receiver

    def situation(self, stroke_shots, rows) -> Situation:
        table = stroke_shots.strokes.iloc[rows]
        sign = stroke_shots.sign[rows]
        hit = stroke_shots.hit[rows]
        column = lambda c: table[c].to_numpy(dtype=float)  # noqa: E731
        return Situation(hit[:, 0], hit[:, 1], hit[:, 2], column("comfort"), sign * column("receiver_y"),
                         sign * column("receiver_vy"))

    def odds(self, stroke_shots, rows, candidates) -> tuple[np.ndarray, np.ndarray]:
        """Give (won, lost) of the candidate shots as the planner expects them."""
        situation = self.situation(stroke_shots, rows)
        speed = np.broadcast_to(candidates.speed, candidates.aim_x.shape)
        planned = shots_to(situation, candidates.aim_x, candidates.aim_y, np.nan_to_num(speed, nan=10.0), self.hitter)
        outlook = assess(situation, planned, self.hitter, self.receiver, look_ahead=False)
        return outlook.features["won"], outlook.features["lost"]

    def top_speed(self, stroke_shots, rows) -> np.ndarray:
        return speed_cap(self.hitter, stroke_shots.strokes.iloc[rows]["comfort"].to_numpy(dtype=float))


@contextlib.contextmanager
def oracle_outcomes(planner: Planner, part: str, k: int, m: int, which: str = "both"):
    """Use the planner's odds for a ``part`` of every outcome query ("alternatives", "aims" or "all").

    The alternatives (k per stroke) and the latent aims (m) are predicted in one pass of width k + m,
    alternatives first; without latent aims the alternatives come in a pass of width k and the observed shot in
    one of width 1. ``which`` swaps "both" odds, or only "won" or "lost".
    """
    learned = outcomes.OutcomeModel.predict

    def predict(self, stroke_shots, rows, candidates):
        won, lost = learned(self, stroke_shots, rows, candidates)
        width = candidates.aim_x.shape[1]
        columns = {"all": slice(0, width),
                   "alternatives": slice(0, k) if width in (k, k + m) else slice(0, 0),
                   "aims": slice(k, k + m) if width == k + m else slice(0, width) if width in (1, m) else
                   slice(0, 0)}[part]
        if columns.stop > columns.start:
            their_won, their_lost = (np.asarray(a, dtype=float) for a in planner.odds(stroke_shots, rows, candidates))
            won, lost = won.copy(), lost.copy()
            if which in ("both", "won"):
                won[:, columns] = their_won[:, columns]
            if which in ("both", "lost"):
                lost[:, columns] = their_lost[:, columns]
        return won, lost

    outcomes.OutcomeModel.predict = predict
    try:
        yield
    finally:
        outcomes.OutcomeModel.predict = learned


@contextlib.contextmanager
def oracle_proposal(planner: Planner):
    """Draw the alternatives' speeds as the planner draws its candidates'."""
    fit, top = shots.ShotProposal.fit, shots.ShotProposal.top_speed

    def fitted(self, *args, **kwargs):
        out = fit(self, *args, **kwargs)
        self.speed_range_ = (planner.hitter.min_speed, planner.hitter.max_speed)
        return out

    shots.ShotProposal.fit = fitted
    shots.ShotProposal.top_speed = lambda self, stroke_shots, rows: planner.top_speed(stroke_shots, rows)
    try:
        yield
    finally:
        shots.ShotProposal.fit, shots.ShotProposal.top_speed = fit, top


def as_intended(strokes: pd.DataFrame, profile) -> pd.DataFrame:
    """Give the strokes with the player's shots landing where they were aimed, launched by the flight model."""
    from pingpong_irl.ballistics import launch_between

    out = strokes.copy()
    own = (out["hitter"] == profile.id).to_numpy() & (out["stroke_index"] > 0).to_numpy()
    t = out.loc[own]
    speed = np.sqrt(t["vx"] ** 2 + t["vy"] ** 2 + t["vz"] ** 2).to_numpy()
    spin = np.minimum(profile.topspin_per_speed * speed, MAX_TOPSPIN)
    flight = launch_between(t["hit_x"].to_numpy(), t["hit_y"].to_numpy(), t["hit_z"].to_numpy(),
                            t["target_x"].to_numpy(), t["target_y"].to_numpy(), speed, spin)
    ok = flight.feasible & np.isfinite(flight.velocity).all(axis=-1)
    index = t.index[ok]
    out.loc[index, "bounce_x"], out.loc[index, "bounce_y"] = t["target_x"][ok], t["target_y"][ok]
    out.loc[index, ["vx", "vy", "vz"]] = flight.velocity[ok]
    return out


def forget_fits() -> None:
    """Forget the sampler's memoised proposals and outcome models (a swap may change how they are fitted)."""
    sampler_module._FITTED.clear()


def fit(strokes, truth, horizon, *, n_aims=16) -> dict[str, float]:
    """Give the cosine and the style cosine (won and lost left out) of the fit at ε "auto" and at ε = 0."""
    out = {}
    for label, epsilon in (("", "auto"), (" ε=0", 0.0)):
        forget_fits()
        est = RelativeEntropyIRL(horizon=horizon, epsilon=epsilon, alternatives=ShotSampler(n_aims=n_aims),
                                 random_state=0).fit(strokes, "subject")
        std = est.feature_scale_["std"]
        out["cosine" + label] = reward_cosine(truth, est.raw_weights_, std)
        out["style" + label] = reward_cosine(truth, est.raw_weights_, std.drop(["won", "lost"], errors="ignore"))
    return out


def decompose(strokes: pd.DataFrame, profiles: dict, true_horizon: int) -> pd.DataFrame:
    """Give the cosines of each swap on one simulation (rows: swaps)."""
    truth = dict(profiles["subject"].weights)
    planner = Planner(profiles["subject"], profiles["opponent"])
    k, m = ShotSampler().n_alternatives, ShotSampler().n_aims
    intended = as_intended(strokes, profiles["subject"])
    out = {"default": fit(strokes, truth, 1)}
    with oracle_outcomes(planner, "alternatives", k, m):
        out["alternatives' outcomes"] = fit(strokes, truth, 1)
    with oracle_proposal(planner):
        out["proposal"] = fit(strokes, truth, 1)
    out["execution noise"] = fit(intended, truth, 1, n_aims=0)
    with oracle_outcomes(planner, "aims", k, m):
        out["observed shot's outcomes"] = fit(strokes, truth, 1)
    if true_horizon > 1:
        out["true horizon"] = fit(strokes, truth, true_horizon)
    # Everything at once: intended shots (one candidate each), the planner's odds and proposal, the true horizon.
    with oracle_outcomes(planner, "all", k, m), oracle_proposal(planner):
        out["all"] = fit(intended, truth, true_horizon, n_aims=0)
    return pd.DataFrame(out).T


def table(results: pd.DataFrame) -> list[str]:
    """Give the Markdown table of one subject: cosines per swap, and the share of the default's gap each closes."""
    lines = ["| swap (given its true value) | cosine | gap closed | style cosine | cosine, ε = 0 | gap closed, ε = 0 "
             "| style cosine, ε = 0 |", "|---|---|---|---|---|---|---|"]
    base = results.loc["default"]
    for swap, row in results.iterrows():
        closed = ["", ""] if swap == "default" else [
            f"{(row[c] - base[c]) / (1 - base[c]):+.0%}" for c in ("cosine", "cosine ε=0")]
        lines.append(f"| {swap} | {row['cosine']:.3f} | {closed[0]} | {row['style']:.3f} | {row['cosine ε=0']:.3f} "
                     f"| {closed[1]} | {row['style ε=0']:.3f} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--rallies", type=int, default=300)
    parser.add_argument("--cache", type=Path, default=cache_folder() / "decomposition")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "rewards.md")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    base = parse_scenario(tomllib.loads(SCENARIO))
    body = ["Generated by `analysis/reward_decomposition.py`; do not edit by hand.", "",
            f"A subject against a skilled opponent (rationality 5), {args.rallies} rallies per simulation, median "
            f"over {args.seeds} seeds; the default fit is RE with sampled alternatives at H = 1, at its default ε "
            f"and at ε = 0. Cosine over every feature; style cosine without won and lost. Gap closed = "
            f"(cosine − default) / (1 − default)."]
    for horizon in (1, 2):
        profiles = dict(base.players)
        profiles["subject"] = dataclasses.replace(profiles["subject"], horizon=horizon)
        scenario = dataclasses.replace(base, players=profiles,
                                       matches=(dataclasses.replace(base.matches[0], rallies=args.rallies),))
        runs, sizes = [], []
        for seed in range(args.seeds):
            key = _key(json.dumps(scenario.to_dict(), sort_keys=True, default=str).encode(), 200 + seed)[:12]
            path = args.cache / f"decomposition_h{horizon}_r{args.rallies}_s{200 + seed}_{key}.parquet"
            if not path.exists():  # simulations are cached outside the repository
                args.cache.mkdir(parents=True, exist_ok=True)
                simulate(scenario, seed=200 + seed).strokes.to_parquet(path)
            strokes = pd.read_parquet(path)
            sizes.append(int((strokes["hitter"] == "subject").sum()))
            runs.append(decompose(strokes, profiles, horizon))
        results = pd.concat(runs).groupby(level=0, sort=False).median()
        body += ["", f"**Subject with H = {horizon}** ({min(sizes)}–{max(sizes)} subject strokes per seed):", "",
                 *table(results)]
    replace_block(args.out, BEGIN, END, body)
    print("\n".join(body))


if __name__ == "__main__":
    main()
