"""What loads report is true: unknown outcomes, lets, rebuilt game scores, matches read twice, player names."""

import warnings

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import FitWarning, RelativeEntropyIRL, compute_features, validate_strokes
from pingpong_irl.errors import LoaderError, StrokeTableError
from pingpong_irl.irl import ShotSampler
from pingpong_irl.loaders import load
from pingpong_irl.loaders.identity import drop_repeated_matches, parse_aliases, spelling_aliases
from pingpong_irl.loaders.report import finish, with_aliases
from pingpong_irl.loaders.scores import game_scores
from pingpong_irl.strokes import read_strokes
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

from conftest import make_strokes


def _rally(rally, n, winner, **extra):
    """Strokes of one rally between a and b, a serving; its last stroke wins for ``winner`` (None: unknown)."""
    rows = []
    for k in range(n):
        hitter, receiver = ("a", "b") if k % 2 == 0 else ("b", "a")
        last = k == n - 1
        outcome = "in" if not last else ("unknown" if winner is None else "winner" if winner == hitter else "net")
        rows.append(dict(rally_id=rally, stroke_index=k, hitter=hitter, receiver=receiver, t_hit=float(k),
                         hit_x=-1.8 if hitter == "a" else 1.8, vx=8.0 if hitter == "a" else -8.0,
                         bounce_x=0.8 if hitter == "a" else -0.8,
                         outcome=outcome, rally_winner=winner, **extra))
    return rows


# --- unknown outcomes ------------------------------------------------------------------

def test_an_unknown_outcome_has_no_winner_and_unavailable_won_and_lost():
    strokes = validate_strokes(make_strokes(_rally("r0", 3, None) + _rally("r1", 2, "b")))
    values = compute_features(strokes).values
    assert values.loc[2, ["won", "lost"]].isna().all()  # the unknown end
    assert values.loc[[0, 1, 3, 4], ["won", "lost"]].notna().all().all()
    assert values.loc[4, "won"] == 1.0 and values.loc[3, "lost"] == 0.0
    assert np.isfinite(values.loc[2, "edge_end"])  # its ball landed: placement is known


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda f: f.assign(outcome=np.where(f["stroke_index"] == 0, "unknown", f["outcome"])),
     r"column 'outcome', row 0: expected 'unknown' only on a rally's last stroke"),
    (lambda f: f.assign(rally_winner="a"), r"column 'rally_winner', row 0: expected no winner in a let or a rally "
                                           r"whose last outcome is unknown, got 'a'"),
], ids=["unknown-mid-rally", "winner-of-unknown"])
def test_unknown_outcomes_are_checked(edit, expected):
    with pytest.raises(StrokeTableError, match=expected):
        validate_strokes(edit(make_strokes(_rally("r0", 3, None))))


def test_re_fits_with_rallies_of_unknown_outcome_leave_their_last_stroke_out_with_a_count():
    toy = boltzmann_toy(300, random_state=5, rally_length=6)
    strokes = toy.strokes.copy()
    last = strokes.groupby(["match_id", "rally_id"])["stroke_index"].transform("max").eq(strokes["stroke_index"])
    ended = strokes["rally_id"].isin(strokes["rally_id"].drop_duplicates().iloc[::3])  # a third stop unseen
    strokes["outcome"] = np.where(last & ended, "unknown", strokes["outcome"].astype(object))
    strokes["rally_winner"] = strokes["rally_winner"].astype(object).where(~ended, None)
    unknown_expert = int((last & ended & (strokes["hitter"] == "expert")).sum())
    assert unknown_expert > 0
    features = (*TOY_FEATURES, "won")
    fits = {}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "RE: the flight model lands", FitWarning)
        for alternatives in ("players", ShotSampler(n_alternatives=8)):
            for name, table in (("full", toy.strokes), ("part", strokes)):
                fits[str(alternatives)[:7], name] = RelativeEntropyIRL(
                    horizon=1, features=features, alternatives=alternatives, random_state=0).fit(table, "expert")
    for fit in fits.values():
        assert np.isfinite(fit.weights_.to_numpy()).all() and "won" in fit.weights_.index
    # a stroke without won is left out, and counted; the other shots of its rally stay in
    for kind in ("players", "ShotSam"):
        full, part = fits[kind, "full"].diagnostics_, fits[kind, "part"].diagnostics_
        assert part["dropped_windows"] == full["dropped_windows"] + int((last & ended).sum())


# --- game scores -----------------------------------------------------------------------

def _game(winners, game=0, **extra):
    rows = []
    for k, w in enumerate(winners):
        rows += _rally(f"g{game}r{k}", 1 if w == "a" else 2, w, game=game, **extra)
    return rows


@pytest.mark.parametrize(("winners", "status", "why"), [
    ("b" * 9 + "a" * 11, "final", ""),
    ("ab" * 10 + "aa", "final", ""),
    ("a" * 12, "impossible", "the game was over at 11–0 after 11 points, yet 1 more points follow"),
    ("ab" * 10 + "a", "unfinished", "no one reached 11 with a lead of 2"),
], ids=["11-9", "12-10", "12-0", "11-10"])
def test_game_scores_are_rebuilt_from_rally_winners(winners, status, why):
    games = game_scores(validate_strokes(make_strokes(_game(list(winners)))))
    assert len(games) == 1 and games[0]["status"] == status and games[0]["why"] == why
    assert games[0]["score"] == {"b" if winners[0] == "b" else "a": winners.count(winners[0]),
                                 "a" if winners[0] == "b" else "b": len(winners) - winners.count(winners[0])}


def test_an_unfinished_game_followed_by_another_is_impossible_and_lets_are_no_points():
    rows = _game(list("ab" * 10 + "a"), game=0) + _game(list("a" * 11), game=1)
    rows += _rally("g1let", 1, None, game=1, let=True)
    for row in rows:
        row.setdefault("let", False)
    frame = make_strokes(rows)
    frame.loc[frame["rally_id"] == "g1let", "outcome"] = "in"
    games = game_scores(validate_strokes(frame))
    assert [g["status"] for g in games] == ["impossible", "final"]
    assert games[0]["why"].endswith("yet the match's next game follows")
    assert games[1]["lets"] == 1 and games[1]["points"] == 11 and games[1]["score"] == {"a": 11, "b": 0}
    assert compute_features(validate_strokes(frame)).values.loc[frame["let"], ["won", "lost"]].isna().all().all()


# --- duplicates and aliases ------------------------------------------------------------

def test_a_match_read_twice_is_kept_once_with_a_report_line():
    one = make_strokes(_rally("p1", 3, "a") + _rally("p2", 2, "b"), match_id="plain")
    rich = one.assign(match_id="rich", receiver_y=0.3)
    other = one.assign(match_id="other", t_hit=one["t_hit"] + 100.0)  # same players, other rallies
    other["rally_winner"] = other["rally_winner"].map({"a": "b", "b": "a"})
    other["outcome"] = other["outcome"].astype(object)
    other.loc[other["stroke_index"] == 2, "outcome"] = "net"
    other.loc[(other["rally_id"] == "p2") & (other["stroke_index"] == 1), "outcome"] = "net"
    result = finish(pd.concat([one, rich, other], ignore_index=True), source="test", files=["x.csv"],
                    rows_read=15, dropped={})
    assert set(result.strokes["match_id"]) == {"rich", "other"}
    assert result.report.dropped == {"stroke of a match read twice (the copy with more values is kept)": 5}
    assert len(result.report.duplicates) == 1 and "kept 'rich' (more values), left out 'plain'" in \
        result.report.duplicates[0]


def test_without_times_matches_are_told_apart_by_rally_lengths_and_winners():
    one = make_strokes(_rally("p1", 3, "a") + _rally("p2", 2, "b"), match_id="m1").assign(t_hit=np.nan)
    kept, lines, count = drop_repeated_matches(pd.concat([one, one.assign(match_id="m2")], ignore_index=True))
    assert set(kept["match_id"]) == {"m1"} and count == 5 and "stroke counts and winners" in lines[0]


def test_spellings_of_one_name_are_merged_but_a_shared_surname_is_only_reported():
    frame = make_strokes(_rally("r0", 2, "Renée LEBRUN", ) + _rally("r1", 2, None), hitter="x")
    frame["hitter"] = ["Renée LEBRUN", "LEBRUN", "Renée LEBRUN", "LEBRUN"]
    frame["receiver"] = ["LEBRUN", "Renée LEBRUN", "LEBRUN", "renee-lebrun"]
    frame["rally_winner"] = ["LEBRUN", "LEBRUN", None, None]
    renames, notes = spelling_aliases(frame)
    assert renames == {"renee-lebrun": "Renée LEBRUN"}
    assert notes == ["players 'LEBRUN' and 'Renée LEBRUN' may be one person (the source does not show it): not "
                     "merged; --player-alias LEBRUN=Renée LEBRUN merges them"]


def test_aliases_are_parsed_checked_and_applied():
    assert parse_aliases(["OLD=NEW", " A = B "], "--player-alias") == {"OLD": "NEW", "A": "B"}
    for bad, message in [(["OLD"], "expected OLD=NEW"), (["A=B", "A=C"], "given twice"),
                         (["A=B", "B=C"], "renamed again"), (["A=A"], "two different")]:
        with pytest.raises(LoaderError, match=message):
            parse_aliases(bad, "--player-alias")
    result = finish(make_strokes(_rally("r0", 2, "a")), source="test", files=["x.csv"], rows_read=2, dropped={})
    strokes, report = with_aliases(result, {"a": "Ann"})
    assert set(strokes["hitter"]) == {"Ann", "b"} and set(strokes["rally_winner"]) == {"Ann"}
    assert report.aliases == {"a": "Ann"} and "player 'a' renamed 'Ann' (alias given)" in report.notes
    with pytest.raises(LoaderError, match=r"x.csv: --player-alias z: no such player"):
        with_aliases(result, {"z": "y"}, "--player-alias")
    with pytest.raises(LoaderError, match="play against itself"):
        with_aliases(result, {"a": "b"})


@pytest.mark.realdata
def test_lyon_folder_keeps_one_copy_of_each_match_and_reports_the_shared_surname(shared_data):
    strokes, report = load("lyon", shared_data / "lyon")
    assert strokes["match_id"].nunique() == 3 and len(report.duplicates) == 1
    assert "left out 'ALEXIS-LEBRUN_vs_MA-LONG_annotation' (363 strokes)" in report.duplicates[0]
    assert any("'LEBRUN' and 'ALEXIS-LEBRUN' may be one person" in n for n in report.notes)
    assert "LEBRUN" in set(strokes["hitter"])  # not merged without the user's word
    merged, merged_report = load("lyon", shared_data / "lyon", player_aliases={"LEBRUN": "ALEXIS-LEBRUN"})
    assert "LEBRUN" not in set(merged["hitter"]) and merged_report.aliases == {"LEBRUN": "ALEXIS-LEBRUN"}


# --- stroke-table files ----------------------------------------------------------------

def test_csv_stroke_tables_name_bad_rows_by_file_line(tmp_path):
    path = tmp_path / "s.csv"
    frame = make_strokes(_rally("r0", 3, "a"))
    frame["vx"] = frame["vx"].astype(object)
    frame.loc[2, "vx"] = "fast"
    frame.to_csv(path, index=False)
    with pytest.raises(StrokeTableError, match=r"s.csv: column 'vx', line 4: expected a number, got 'fast'\.$"):
        read_strokes(path)
    frame.head(0).to_csv(path, index=False)
    with pytest.raises(StrokeTableError, match=r"s.csv: has a header but no data rows; expected at least one stroke"):
        read_strokes(path)
