"""The main job (``pingpong-irl demo``): the toolkit end to end on a built-in example."""

from __future__ import annotations

import json
from pathlib import Path

from ..features import compute_features
from ..fileio import atomic_output, write_json
from ..strokes import write_parquet, write_strokes
from ..testing import synthetic_strokes


def run_demo(out_dir: str | Path, *, seed: int | None = None, force: bool = False,
             progress: bool = True) -> str:
    """Run the demo into ``out_dir`` and give a human-readable summary.

    Until the simulator lands this runs what exists: a synthetic stroke sample and its
    documented features.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    strokes = synthetic_strokes(20_000, random_state=0 if seed is None else seed)
    features = compute_features(strokes, validate=False)
    write_strokes(strokes, out / "strokes.parquet", force=force)
    with atomic_output(out / "features.parquet", force=force) as tmp:
        write_parquet(features.with_ids(strokes), tmp, metadata={"features": features.report()})
    summary = {"strokes": len(strokes), "rallies": int(strokes.groupby(["match_id", "rally_id"]).ngroups),
               "feature_means": features.values.mean().round(4).to_dict()}
    write_json(summary, out / "summary.json", force=force)
    lines = [f"demo: {summary['strokes']} strokes in {summary['rallies']} rallies -> {out}",
             json.dumps(summary["feature_means"], indent=1)]
    return "\n".join(lines)
