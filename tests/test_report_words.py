"""Plain words: a preference is stated only as surely as its interval allows, and the data's limits are said."""

from __future__ import annotations

import pytest
from report_inputs import fit_dict

from pingpong_irl.features import FEATURE_NAMES
from pingpong_irl.report.shapes import CLEAR, NO_INTERVAL, UNCERTAIN
from pingpong_irl.report.words import PHRASES, data_limits, describe_player, feature_statement, fit_statements


def test_every_documented_feature_has_words_for_both_signs():
    assert set(PHRASES) == set(FEATURE_NAMES)
    assert all(pos != neg and pos and neg for pos, neg in PHRASES.values())


def test_an_interval_above_zero_is_a_clear_preference():
    statement = feature_statement("cell_long_bh", 0.4, 0.1, 0.7)
    assert statement.certainty == CLEAR
    assert statement.text == "prefers balls to the backhand, long (near the end line) (clear: interval excludes 0)"


def test_an_interval_below_zero_is_a_clear_aversion():
    statement = feature_statement("ball_speed", -0.3, -0.5, -0.1)
    assert statement.text == "prefers slow balls (clear: interval excludes 0)"


def test_an_interval_covering_zero_cannot_tell():
    statement = feature_statement("elbow_distance", 0.4, -0.1, 0.9)
    assert statement.certainty == UNCERTAIN
    assert statement.text.startswith("elbow_distance: cannot tell")
    assert "plays away" not in statement.text  # no direction is claimed


def test_an_interval_ending_at_zero_still_covers_it():
    assert feature_statement("smash", -0.2, -0.4, 0.0).certainty == UNCERTAIN


def test_without_an_interval_the_direction_comes_with_how_sure_is_unknown():
    statement = feature_statement("lost", -1.2)
    assert statement.certainty == NO_INTERVAL
    assert statement.text == "avoids errors (net and out balls) (no interval computed: how sure is unknown)"


def test_a_player_summary_counts_the_clear_preferences_it_does_not_list():
    fit = fit_dict({name: (0.1 * (i + 1), 0.05, 2.0) for i, name in enumerate(["ball_speed", "smash", "edge_side"])})
    said = describe_player("p", fit, top=2)["sentence"]
    assert said.endswith("keeps balls away from the side lines; likes to smash; and 1 more.")  # by |weight|


def test_without_intervals_the_summary_says_how_sure_is_unknown():
    said = describe_player("p", fit_dict({"smash": (-0.4, None, None)}))["sentence"]
    assert said == ("p (RE, horizon 1, 400 strokes fitted) — no interval computed: how sure is unknown: "
                    "avoids smashing.")


def test_statements_put_clear_preferences_first_strongest_first():
    fit = fit_dict({"ball_speed": (0.2, 0.1, 0.3), "smash": (-0.9, -1.2, -0.6), "edge_side": (1.5, -0.5, 3.0)})
    order = [s.feature for s in fit_statements(fit)]
    assert order == ["smash", "ball_speed", "edge_side"]


def test_a_player_with_no_clear_weight_is_said_to_show_none():
    fit = fit_dict({"ball_speed": (0.2, -0.1, 0.3), "smash": (-0.1, -0.2, 0.1)}, n_windows=80)
    said = describe_player("p7", fit)
    assert said["sentence"] == ("p7 (RE, horizon 1, 80 strokes fitted): the data cannot tell any preference apart "
                                "from 0. Cannot tell for 2 of 2 features (their intervals cover 0).")


def test_a_player_summary_names_its_clear_preferences():
    fit = fit_dict({"ball_speed": (0.6, 0.3, 0.9), "edge_side": (0.2, -0.1, 0.4)}, method="mms", horizon=2)
    said = describe_player("ace", fit)
    assert said["sentence"].startswith("ace (MMS, horizon 2, 400 strokes fitted) — clear (interval excludes 0): "
                                       "prefers fast balls.")
    assert said["sentence"].endswith("Cannot tell for 1 of 2 features (their intervals cover 0).")
    assert [s.feature for s in said["clear"]] == ["ball_speed"]


def test_limits_name_unavailable_features_thin_fits_and_unknown_handedness():
    fits = {"few": fit_dict({"smash": (0.1, None, None)}, n_windows=40),
            "many": fit_dict({"smash": (0.1, None, None)}, n_windows=900)}
    fits["many"]["diagnostics"]["warnings"] = ["effective sample size 3.1 is small."]
    lines = data_limits(unavailable={"opp_motion": "no receiver_vy"}, fits=fits, not_fitted={"rare": "5 strokes"},
                        handedness_unknown=["x1", "x2"])
    assert lines[0] == "The data cannot supply opp_motion (no receiver_vy): it is left out of every fit, not filled in."
    assert any(line.startswith("few: only 40 strokes fitted") for line in lines)
    assert not any(line.startswith("many: only") for line in lines)
    assert "many: effective sample size 3.1 is small." in lines
    assert "rare: not fitted (5 strokes)." in lines
    assert any("Handedness unknown for 2 player(s) (x1, x2)" in line for line in lines)


@pytest.mark.parametrize("feature", ["won", "lost"])
def test_an_outcome_weight_with_the_unexpected_sign_is_flagged(feature):
    sign = -1.0 if feature == "won" else 1.0
    assert "unexpected" in feature_statement(feature, sign * 0.5, sign * 0.2, sign * 0.8).text
