"""Benchmark: IRL fit times against the number of windows, with straightforward references in the same run.

Prints JSON. For each method and size the estimators are fitted on synthetic windows
through their array-level entry (``fit_windows``, MMG's ``fit_game_values``), d = 20 features:

* RE, ``alternatives="players"``: n expert windows against 10 n baseline windows under
  one partition function; reference: the same L-BFGS-B run with the dual's value and
  gradient computed in a Python loop over the baseline samples.
* RE, ``alternatives="sampled"``: n expert windows with 9 alternatives each (10 n
  candidates); reference: the dual's value and gradient in a Python loop over the candidates.
* MMS (source objective): n expert against 10 n baseline windows with 15-d states;
  reference: brute-force neighbour search, one expert state at a time.
* MMG: n expert against 10 n baseline rallies of 10 players (no reference: the margin
  program has one constraint per player, whatever the data size).

References are run in full up to ``--reference-limit`` baseline windows; beyond, their
time per evaluation (RE) or per expert state (MMS) is measured on a part and scaled to
the whole run, marked ``"reference_estimated": true``. Then the end-to-end fit from a
stroke table at H = 2 (features, windows, states, sampled alternatives, their outcome model
and continuation, the solver) on Boltzmann-toy tables of 2,000 to 10⁵ strokes, wall and CPU
seconds and the cosine to the toy's true reward; RE sampled and MMS soft also through the
brute-force path they replaced (k-NN continuation, the whole soft-margin program) on the
same table, with the speed-up and both cosines, and the CPU-time ratio of each size to the
previous one (target: 4× the strokes in ≤ 5× the time).

    python benchmarks/irl.py [--sizes 1000 10000 100000 1000000] [--reference-limit 10000]
                             [--stroke-sizes 2000 8000 32000 100000] [--mms-reference-limit 32000]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
import warnings

import numpy as np
from scipy.optimize import minimize

from pingpong_irl import FitWarning, MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine
from pingpong_irl.ballistics import launch_table
from pingpong_irl.irl import ShotSampler, margins
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

D = 20
STATE_DIM = 15


def synthetic_windows(n_expert: int, n_baseline: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Give expert windows shifted from the baseline's along a fixed direction."""
    shift = np.linspace(-0.3, 0.3, D)
    return rng.normal(size=(n_expert, D)) + shift, rng.normal(size=(n_baseline, D))


def streaming_partition(samples: np.ndarray, theta: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Give (max score, Σ exp(score − max), Σ exp(score − max) · F), one sample at a time."""
    top, total, weighted = -math.inf, 0.0, np.zeros(len(theta))
    for row in samples:  # the straightforward loop: a streaming log-sum-exp
        score = float(row @ theta)
        if score > top:
            scale = math.exp(top - score) if top > -math.inf else 0.0
            total, weighted, top = total * scale, weighted * scale, score
        w = math.exp(score - top)
        total += w
        weighted += w * row
    return top, total, weighted


def reference_players_dual(expert: np.ndarray, baseline: np.ndarray, epsilon: np.ndarray):
    """Give the negative RE dual and its gradient in x = [θ⁺, θ⁻], one baseline sample at a time."""
    observed = expert.mean(axis=0)
    d = len(observed)

    def value_and_gradient(x):
        theta = x[:d] - x[d:]
        top, total, weighted = streaming_partition(baseline, theta)
        log_z = top + math.log(total) - math.log(len(baseline))
        g = observed - weighted / total
        value = -(theta @ observed - log_z) + epsilon @ (x[:d] + x[d:])
        return value, np.concatenate([-g + epsilon, g + epsilon])

    return value_and_gradient


def reference_sampled_dual(candidates: np.ndarray, epsilon: np.ndarray):
    """Give the negative conditional RE dual and its gradient, one candidate sample at a time."""
    n, k, d = candidates.shape
    observed = candidates[:, 0].mean(axis=0)

    def value_and_gradient(x):
        theta = x[:d] - x[d:]
        log_z_sum, expected = 0.0, np.zeros(d)
        for block in candidates:  # the straightforward loops: over expert strokes, then their candidates
            top, total, weighted = streaming_partition(block, theta)
            log_z_sum += top + math.log(total) - math.log(k)
            expected += weighted / total
        g = observed - expected / n
        value = -(theta @ observed - log_z_sum / n) + epsilon @ (x[:d] + x[d:])
        return value, np.concatenate([-g + epsilon, g + epsilon])

    return value_and_gradient


def run_reference_lbfgs(fun, d: int, evaluations: int | None):
    """Run the reference objective in the same L-BFGS-B, or time one evaluation and scale (evaluations given)."""
    start = time.perf_counter()
    if evaluations is None:
        result = minimize(fun, np.zeros(2 * d), jac=True, method="L-BFGS-B", bounds=[(0.0, None)] * (2 * d),
                          options={"maxiter": 1000, "gtol": 1e-9, "ftol": 1e-13})
        return time.perf_counter() - start, result.x[:d] - result.x[d:], False
    fun(np.full(2 * d, 0.01))
    return (time.perf_counter() - start) * evaluations, None, True


def bench_re(n_expert: int, n_baseline: int, variant: str, reference_limit: int, rng) -> dict:
    expert, baseline = synthetic_windows(n_expert, n_baseline, rng)
    if variant == "sampled":
        k = n_baseline // n_expert - 1
        baseline = baseline.reshape(n_expert, k + 1, D)[:, 1:]
    est = RelativeEntropyIRL(alternatives=variant, standardise=False, epsilon=0.01)
    start = time.perf_counter()
    est.fit_windows(expert, baseline)
    fast = time.perf_counter() - start
    epsilon = np.full(D, 0.01)
    if variant == "players":
        fun = reference_players_dual(expert, baseline, epsilon)
    else:
        fun = reference_sampled_dual(np.concatenate([expert[:, None, :], baseline], axis=1), epsilon)
    full = n_baseline <= reference_limit
    ref_time, ref_theta, estimated = run_reference_lbfgs(fun, D, None if full else est.diagnostics_["evaluations"])
    row = {"method": f"re_{variant}", "expert_windows": n_expert, "baseline_windows": n_baseline,
           "fit_s": round(fast, 4), "iterations": est.diagnostics_["iterations"],
           "evaluations": est.diagnostics_["evaluations"], "reference_s": round(ref_time, 3),
           "reference_estimated": estimated, "speedup_vs_reference": round(ref_time / fast, 1)}
    if ref_theta is not None:
        row["max_abs_weight_difference"] = float(np.max(np.abs(ref_theta - est.weights_.to_numpy())))
    return row


def reference_neighbours(expert_states: np.ndarray, baseline_states: np.ndarray, k: int) -> np.ndarray:
    """Give the k nearest baseline states of each expert state by brute force, one expert state at a time."""
    out = np.empty((len(expert_states), k), dtype=np.int64)
    for i, state in enumerate(expert_states):
        distance = ((baseline_states - state) ** 2).sum(axis=1)
        nearest = np.argpartition(distance, k - 1)[:k] if k < len(distance) else np.arange(len(distance))
        out[i] = nearest[np.argsort(distance[nearest])]
    return out


def bench_mms(n_expert: int, n_baseline: int, reference_limit: int, rng) -> dict:
    expert, baseline = synthetic_windows(n_expert, n_baseline, rng)
    e_states, b_states = rng.normal(size=(n_expert, STATE_DIM)), rng.normal(size=(n_baseline, STATE_DIM))
    est = MaxMarginStateIRL(standardise=False)
    start = time.perf_counter()
    est.fit_windows(expert, baseline, e_states, b_states)
    fast = time.perf_counter() - start
    full = n_baseline <= reference_limit
    part = n_expert if full else max(50, min(n_expert, 200_000_000 // (n_baseline * STATE_DIM)))
    start = time.perf_counter()
    nearest = reference_neighbours(e_states[:part], b_states, 1)
    weights = (expert[:part] - baseline[nearest[:, 0]]).mean(axis=0) / 2.0
    ref_time = (time.perf_counter() - start) * (n_expert / part)
    row = {"method": "mms_source", "expert_windows": n_expert, "baseline_windows": n_baseline,
           "fit_s": round(fast, 4), "reference_s": round(ref_time, 3), "reference_estimated": not full,
           "speedup_vs_reference": round(ref_time / fast, 1)}
    if full:
        row["max_abs_weight_difference"] = float(np.max(np.abs(weights - est.weights_.to_numpy())))
    return row


def bench_mmg(n_expert: int, n_baseline: int, rng) -> dict:
    expert, baseline = synthetic_windows(n_expert, n_baseline, rng)
    players = rng.integers(0, 10, n_baseline)
    est = MaxMarginGameIRL()
    start = time.perf_counter()
    est.fit_game_values(expert, baseline, baseline_players=players)
    return {"method": "mmg", "expert_windows": n_expert, "baseline_windows": n_baseline,
            "fit_s": round(time.perf_counter() - start, 4), "solver": est.diagnostics_["solver"]}


FROM_STROKES = {
    "re_sampled": lambda sampler: RelativeEntropyIRL(horizon=2, features=TOY_FEATURES, alternatives=sampler,
                                                     random_state=0),
    "re_players": lambda sampler: RelativeEntropyIRL(horizon=2, features=TOY_FEATURES, alternatives="players"),
    "mms_soft": lambda sampler: MaxMarginStateIRL(horizon=2, features=TOY_FEATURES, alternatives=sampler,
                                                  random_state=0),
    "mms_source": lambda sampler: MaxMarginStateIRL(horizon=2, features=TOY_FEATURES, alternatives=sampler,
                                                    variant="source", random_state=0),
    "mmg": lambda sampler: MaxMarginGameIRL(horizon=2, features=TOY_FEATURES, alternatives=sampler, random_state=0),
}
"""The fits from stroke tables; ``sampler`` is the sampled-alternatives strategy (players fits ignore it)."""
WITH_REFERENCE = ("re_sampled", "mms_soft")


def timed_fit(make, sampler, toy, whole_program: bool = False) -> tuple[float, float, float]:
    """Give (wall s, CPU s, cosine to the true reward) of one fit; ``whole_program`` solves soft margins whole."""
    limit = margins.WORKING_SET_ROWS
    margins.WORKING_SET_ROWS = 10**12 if whole_program else limit
    try:
        est = make(sampler)
        wall, cpu = time.perf_counter(), time.process_time()
        est.fit(toy.strokes, "expert", ["novice"])
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        margins.WORKING_SET_ROWS = limit
    return wall, cpu, reward_cosine(toy.weights, est.raw_weights_, est.feature_scale_["std"])


def bench_from_strokes(n_strokes: int, mms_reference_limit: int) -> list[dict]:
    """Time whole fits from a Boltzmann-toy table (half expert, half novice strokes) at H = 2, with references.

    The fits use the package's linear-cost paths (the quadratic continuation, the soft margin on a
    working set). The reference of the sampled fits is the brute-force path they replaced, on the
    same table: the k-NN continuation over up to 4,000 strokes and, for soft margins, the whole
    program; the whole MMS program runs up to ``mms_reference_limit`` strokes.
    """
    toy = boltzmann_toy(n_strokes // 2, random_state=0)
    rows = []
    for name, make in FROM_STROKES.items():
        wall, cpu, cos = timed_fit(make, ShotSampler(), toy)
        row = {"method": name, "strokes": len(toy.strokes), "horizon": 2, "fit_s": round(wall, 3),
               "fit_cpu_s": round(cpu, 3), "cosine": round(cos, 4)}
        if name in WITH_REFERENCE and (name != "mms_soft" or n_strokes <= mms_reference_limit):
            ref_wall, ref_cpu, ref_cos = timed_fit(make, ShotSampler(continuation="neighbours"), toy,
                                                   whole_program=True)
            row.update(reference_s=round(ref_wall, 3), reference_cpu_s=round(ref_cpu, 3),
                       reference_cosine=round(ref_cos, 4), speedup_vs_reference=round(ref_cpu / cpu, 2))
        elif name in WITH_REFERENCE:
            row["reference_skipped"] = f"whole soft-margin program above {mms_reference_limit} strokes"
        rows.append(row)
    return rows


def scaling(rows: list[dict]) -> list[dict]:
    """Give, per method, the CPU-time ratio of each size to the previous one (with the size ratio)."""
    out = []
    for method in FROM_STROKES:
        mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r["strokes"])
        for small, large in zip(mine, mine[1:], strict=False):
            out.append({"method": method, "strokes": [small["strokes"], large["strokes"]],
                        "size_ratio": round(large["strokes"] / small["strokes"], 2),
                        "cpu_time_ratio": round(large["fit_cpu_s"] / small["fit_cpu_s"], 2)})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000, 1_000_000],
                        help="baseline windows per run (expert windows: a tenth)")
    parser.add_argument("--reference-limit", type=int, default=10_000,
                        help="largest baseline size at which the references run in full")
    parser.add_argument("--stroke-sizes", type=int, nargs="*", default=[2_000, 8_000, 32_000, 100_000])
    parser.add_argument("--mms-reference-limit", type=int, default=32_000,
                        help="largest stroke table on which the whole soft-margin program runs as MMS's reference")
    args = parser.parse_args()
    warnings.simplefilter("ignore", FitWarning)
    rng = np.random.default_rng(0)
    runs = []
    for n in args.sizes:
        runs.append(bench_re(n // 10, n, "players", args.reference_limit, rng))
        runs.append(bench_re(n // 10, n, "sampled", args.reference_limit, rng))
        runs.append(bench_mms(min(n // 10, 10_000), n, args.reference_limit, rng))
        runs.append(bench_mmg(n // 10, n, rng))
    launch_table()  # built once (and cached) before any fit is timed
    strokes = [row for n in args.stroke_sizes for row in bench_from_strokes(n, args.mms_reference_limit)]

    def find(method, n_expert, n_baseline):
        return next((r for r in runs if r["method"] == method and r["expert_windows"] == n_expert
                     and r["baseline_windows"] == n_baseline), None)

    re_target = find("re_players", 100_000, 1_000_000)
    mms_target = find("mms_source", 10_000, 100_000)
    print(json.dumps({
        "benchmark": "irl", "features": D, "state_dimensions": STATE_DIM, "runs": runs,
        "from_strokes": strokes, "from_strokes_scaling": scaling(strokes),
        "targets": {
            "re_1e5_expert_1e6_baseline_under_10_s": None if re_target is None else re_target["fit_s"] < 10,
            "re_sampled_1e5_expert_1e6_candidates_under_10_s": (
                None if find("re_sampled", 100_000, 1_000_000) is None
                else find("re_sampled", 100_000, 1_000_000)["fit_s"] < 10),
            "mms_1e4_expert_1e5_baseline_under_20_s": None if mms_target is None else mms_target["fit_s"] < 20,
            "re_sampled_from_1e5_strokes_h2_under_60_s": next(
                (r["fit_s"] < 60 for r in strokes if r["method"] == "re_sampled" and r["strokes"] >= 100_000), None),
            "from_strokes_4x_strokes_in_5x_cpu_time": (
                None if not scaling(strokes) else all(s["cpu_time_ratio"] <= 1.25 * s["size_ratio"]
                                                      for s in scaling(strokes) if s["size_ratio"] >= 3)),
        },
        "cores": os.cpu_count(), "python": platform.python_version(),
    }, indent=2))


if __name__ == "__main__":
    main()
