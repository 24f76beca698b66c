"""Style clustering speed: fit times against players and strokes, and the vectorised likelihood's gain.

Prints JSON. On synthetic candidate sets (three known rewards, 32 alternatives per shot,
20 features, as RE builds them) it times

* each method (dpgmm, dpm-irl with one chain, em) for a grid of players × windows;
* DPM-IRL at the target size, 50 players × 500 windows, 1,000 sweeps, one chain;
* the (players × rewards) log-likelihood matrix a sweep needs, vectorised
  (:class:`pingpong_irl.cluster.PlayerLikelihood`, float32 and float64) against the
  straightforward loop over players and rewards
  (:func:`pingpong_irl.cluster.reference_log_likelihood`), in the same run.

The load average is recorded beside the figures: on a busy machine they are slower.

    python benchmarks/cluster.py [--quick] > cluster.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from pingpong_irl.cluster import DPMIRL, EMIRL, DPGMMClustering, PlayerLikelihood, reference_log_likelihood
from pingpong_irl.testing.candidates import synthetic_candidate_sets

D, CANDIDATES = 20, 33


def sets_of(players: int, windows: int, seed: int = 0):
    rewards = np.random.default_rng(seed).normal(0.0, 0.3, (3, D))
    per_group = -(-players // 3)
    sets, truth = synthetic_candidate_sets(rewards, per_group, windows, n_candidates=CANDIDATES, random_state=seed)
    keep = list(truth.index[:players])
    return sets.of_players(keep)


def timed(fn, repeat: int = 1) -> float:
    best = np.inf
    for _ in range(repeat):
        started = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - started)
    return best


def likelihood_ratio(players: int, windows: int, rewards: int = 6) -> dict:
    sets = sets_of(players, windows)
    theta = np.random.default_rng(1).normal(0.0, 0.3, (rewards, D))
    out = {"players": players, "windows_per_player": windows, "rewards": rewards}
    with threadpool_limits(limits=1, user_api="blas"):
        for dtype in ("float64", "float32"):
            lik = PlayerLikelihood(sets, dtype=np.dtype(dtype))
            out[f"vectorised_{dtype}_s"] = timed(lambda lik=lik: lik.evaluate(theta), repeat=5)
            out[f"vectorised_{dtype}_with_gradient_s"] = timed(lambda lik=lik: lik.evaluate(theta, gradient=True),
                                                                repeat=5)
        out["reference_loop_s"] = timed(lambda: reference_log_likelihood(sets, sets.players, theta))
    out["ratio_float64"] = out["reference_loop_s"] / out["vectorised_float64_s"]
    out["ratio_float32"] = out["reference_loop_s"] / out["vectorised_float32_s"]
    return out


def method_times(players: int, windows: int, sweeps: int) -> dict:
    sets = sets_of(players, windows)
    out = {"players": players, "windows_per_player": windows, "dpm_irl_sweeps": sweeps}
    out["dpgmm_s"] = timed(lambda: DPGMMClustering(random_state=0).fit(sets))
    model = DPMIRL(n_sweeps=sweeps, n_chains=1, n_jobs=1, progress=False, random_state=0)
    out["dpm_irl_s"] = timed(lambda: model.fit(sets))
    out["dpm_irl_chain_s"] = model.traces_[0].seconds
    out["dpm_irl_per_sweep_ms"] = 1e3 * model.traces_[0].seconds / sweeps
    out["em_s"] = timed(lambda: EMIRL(max_clusters=4, random_state=0).fit(sets))
    return out


def profile(sets, sweeps: int) -> dict:
    """Give the share of a chain's time in each part of the sweep (cProfile, cumulative, one chain)."""
    import cProfile
    import pstats

    from pingpong_irl.cluster.likelihood import PlayerLikelihood as Lik
    from pingpong_irl.cluster.likelihood import laplace_proposals
    from pingpong_irl.cluster.sampler import SamplerSettings, run_chain

    lik = Lik(sets, dtype=np.float32, coarsening=100.0)
    with threadpool_limits(limits=1, user_api="blas"):
        modes, chol = laplace_proposals(lik, 1.0)
    settings = SamplerSettings(n_sweeps=sweeps, burn_in=sweeps // 2)
    prof = cProfile.Profile()
    prof.enable()
    run_chain(lik, modes, chol, settings, 0)
    prof.disable()
    stats = pstats.Stats(prof).stats
    total = next(v[3] for k, v in stats.items() if k[2] == "_run")
    parts = {"_rewards": "MALA (members' proposals, then accepted rewards and auxiliaries for all)",
             "_gibbs": "Gibbs assignments (algorithm 8)", "_birth_death": "birth-death",
             "_split": "split proposals", "_merge": "merge proposals", "_open": "opening clusters (all players' fits)",
             "_softmax": "candidate products and exponentials (inside the above)"}
    out = {"sweeps": sweeps, "chain_s": total, "ms_per_sweep": 1e3 * total / sweeps}
    for name, label in parts.items():
        cum = sum(v[3] for k, v in stats.items() if k[2] == name and "cluster" in k[0])
        out[label] = cum / total
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small grid and 100 sweeps at the target size")
    args = parser.parse_args(argv)
    grid = [(10, 100), (25, 100), (50, 100)] if args.quick else [(10, 100), (25, 100), (50, 100), (10, 500),
                                                                 (25, 500), (50, 500)]
    load_before = os.getloadavg()
    report = {"machine": {"cpus": os.cpu_count(), "load_average_before": load_before},
              "likelihood": [likelihood_ratio(p, w) for p, w in [(10, 100), (50, 500)]],
              "methods": [method_times(p, w, 100) for p, w in grid]}
    target_sweeps = 100 if args.quick else 1000
    sets = sets_of(50, 500)
    model = DPMIRL(n_sweeps=target_sweeps, n_chains=1, n_jobs=1, progress=False, random_state=0)
    cpu = time.process_time()
    total = timed(lambda: model.fit(sets))
    report["target"] = {"players": 50, "windows_per_player": 500, "sweeps": target_sweeps, "fit_s": total,
                        "fit_cpu_s": time.process_time() - cpu, "chain_s": model.traces_[0].seconds,
                        "target_s": 60.0, "n_clusters_found": int(model.result_.n_clusters),
                        "load_average_during": os.getloadavg()}
    report["profile"] = profile(sets, 50 if args.quick else 200)
    report["machine"]["load_average_after"] = os.getloadavg()
    json.dump(report, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
