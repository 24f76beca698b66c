"""Default fits on the recorded datasets: the signs of the outcome weights on Sony Ace, and every dataset either
learns something or says in one sentence why it cannot (figures: analysis/rewards_realdata.py, docs/rewards.md)."""

import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from pingpong_irl import FitWarning
from pingpong_irl.cli import main

DATA = Path(os.environ.get("PINGPONG_IRL_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
SONY_PLAYERS = ("robot", "Elite A", "Elite B", "Elite C", "Elite D", "Elite E", "Pro 1", "Pro 2")
SONY_MISSES = {("Elite B", "mmg"): "won -0.30 against lost -0.18 (raw); won > lost at random_state 1 to 4",
               ("Elite C", "mmg"): "won -1.56 against lost -0.07 (raw)"}
"""Player and method whose default fit still has won ≤ lost (measured, random_state 0; docs/rewards.md, what remains
unmet): Elite C's recorded shots are expected to win barely more often than its alternatives (0.169 against
0.154), so the sign of won is left to the margin's hardest pairs; MMG's sums over 31 (Elite B) and 45 (Elite C)
rallies move with the seed, and both players' won and lost intervals (50 rally resamples) cover 0."""


def _data(*parts) -> Path:
    if not DATA.is_dir():
        pytest.skip(f"recorded datasets not found at {DATA} (set PINGPONG_IRL_DATA to their folder)")
    return DATA.joinpath(*parts)


@pytest.fixture(scope="module")
def sony():
    from pingpong_irl.loaders import load_sony_ace

    strokes, _ = load_sony_ace(_data("sony_ace", "match_data.csv"))
    return strokes


def _sony_cases():
    for player in SONY_PLAYERS:
        for method in ("re", "mms", "mmg"):
            reason = SONY_MISSES.get((player, method))
            marks = [pytest.mark.xfail(strict=True, reason=f"measured: {reason}")] if reason else []
            yield pytest.param(player, method, marks=marks, id=f"{player}-{method}")


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.parametrize("player, method", list(_sony_cases()))
def test_every_sony_player_fitted_alone_values_winning_above_failing(sony, player, method):
    from pingpong_irl.irl.infer import make_estimator

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        est = make_estimator(method, horizon=1, random_state=0).fit(sony, player)
    assert est.raw_weights_["won"] > est.raw_weights_["lost"], est.raw_weights_[["won", "lost"]]


def _loaded(fmt: str, paths: list[Path], tmp_path: Path) -> Path:
    out = tmp_path / "strokes.parquet"
    assert main(["load", fmt, *map(str, paths), "--out", str(out), "--quiet"]) == 0
    return out


def _infer(strokes: Path, method: str, horizon: int, expert: str, tmp_path: Path) -> tuple[int, Path]:
    out = tmp_path / f"{method}_{horizon}.json"
    code = main(["infer", str(strokes), "--method", method, "--horizon", str(horizon), "--experts", expert,
                 "--json", str(out), "--quiet"])
    return code, out


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.parametrize("expert", ["ALEXIS-LEBRUN", "MA-LONG"])
def test_default_fits_on_the_enriched_lyon_file_learn_non_zero_weights(tmp_path, expert):
    import json

    strokes = _loaded("lyon", [_data("lyon", "ALEXIS-LEBRUN_vs_MA-LONG_annotation_enrichi2.csv")], tmp_path)
    for method in ("re", "mms", "mmg"):
        for horizon in (1, 2):
            code, out = _infer(strokes, method, horizon, expert, tmp_path)
            assert code == 0, (method, horizon)
            weights = json.loads(out.read_text())["weights"]
            raw = np.array([w["raw"] for w in weights.values()])
            assert np.isfinite(raw).all() and (np.abs(raw) > 1e-6).any(), (method, horizon, weights)


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.parametrize("fmt, folder", [("tt3d", "tt3d"), ("palsim", "palsim")])
def test_default_fits_on_tt3d_and_palsim_learn_or_give_the_one_sentence_reason(tmp_path, capsys, fmt, folder):
    import json

    import pandas as pd

    paths = [_data(folder)] if fmt == "tt3d" else sorted(_data(folder).glob("20*.json"))
    strokes = _loaded(fmt, paths, tmp_path)
    expert = str(sorted(pd.read_parquet(strokes)["hitter"].astype(str).unique())[0])
    capsys.readouterr()
    for method in ("re", "mms", "mmg"):
        code, out = _infer(strokes, method, 1, expert, tmp_path)
        said = capsys.readouterr().err.strip()
        if code == 0:
            raw = np.array([w["raw"] for w in json.loads(out.read_text())["weights"].values()])
            assert np.isfinite(raw).all() and (np.abs(raw) > 1e-6).any(), method
        else:
            assert not out.exists() and "Traceback" not in said
            message = said.removeprefix("pingpong-irl: error: ")
            assert message.endswith(".") and message.count(". ") == 0 and "\n" not in message, said


@pytest.mark.realdata
def test_the_macao_zones_file_learns_a_dislike_of_failing_without_the_won_lost_drift(tmp_path):
    import json

    # 51 strokes of Lebrun: too few landed balls for the winner trees, so won is left out (before: won +47.7 and
    # lost +11.1 per std, drifting along the one combination of the two the data identify).
    strokes = _loaded("lyon", [_data("lyon", "2022_macao_china_annotation_all.csv")], tmp_path)
    for method in ("re", "mms", "mmg"):
        code, out = _infer(strokes, method, 1, "LEBRUN", tmp_path)
        assert code == 0, method
        result = json.loads(out.read_text())
        assert "won" not in result["weights"], method
        assert any("won cannot be told apart from lost" in w for w in result["diagnostics"]["warnings"]), method
        assert max(abs(w["per_std"]) for w in result["weights"].values()) < 5, (method, result["weights"])
        if method == "re":
            assert result["weights"]["lost"]["raw"] < 0, result["weights"]["lost"]
