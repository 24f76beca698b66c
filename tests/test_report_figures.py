"""The report's figures: each draws simulated data into a decodable PNG, and draws what it says it draws."""

from __future__ import annotations

import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
import pytest
from report_inputs import classify_result, cluster_result, decode_png, fit_dict, horizons_result, sample_fits, simulated

from pingpong_irl.errors import ReportError
from pingpong_irl.features import compute_features
from pingpong_irl.report import (
    availability_figure,
    cell_map_figure,
    coassignment_figure,
    example_rallies,
    horizon_figure,
    png_bytes,
    rally_figure,
    save_png,
    skill_figure,
    style_map_figure,
    weights_figure,
)
from pingpong_irl.report.style import OKABE_ITO


def assert_image(fig, tmp_path, name: str) -> np.ndarray:
    """Write ``fig`` as PNG and check the file decodes to a picture that is not blank."""
    path = save_png(fig, tmp_path / f"{name}.png")
    assert path.stat().st_size > 0
    pixels = decode_png(path.read_bytes())
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert pixels.reshape(-1, pixels.shape[-1]).std(axis=0).max() > 0  # something is drawn
    return pixels


# --- weights ---------------------------------------------------------------------------

def test_weights_figure_of_simulated_fits_writes_an_image(tmp_path):
    fits = sample_fits()
    fig = weights_figure({p: {"RE H1": f} for p, f in fits.items()})
    assert_image(fig, tmp_path, "weights")


def test_a_weight_whose_interval_covers_zero_is_hollow_and_grey(tmp_path):
    fit = fit_dict({"ball_speed": (0.5, 0.2, 0.8), "edge_side": (0.3, -0.1, 0.7), "smash": (-0.2, None, None)})
    fig = weights_figure({"p": {"RE": fit}})
    ax = fig.axes[0]
    rows = dict(zip([t.get_text() for t in ax.get_yticklabels()], ax.get_yticks(), strict=True))
    markers = {(float(line.get_xdata()[0]), float(line.get_ydata()[0])): line.get_markerfacecolor()
               for line in ax.lines if line.get_marker() == "o" and len(line.get_xdata())}
    assert mcolors.to_hex(markers[(0.5, rows["ball_speed [m/s]"])]) == OKABE_ITO[0].lower()
    assert mcolors.to_hex(markers[(0.3, rows["edge_side [m]"])]) == "#ffffff"
    assert mcolors.to_hex(markers[(-0.2, rows["smash [1]"])]) == "#ffffff"
    bars = {round(float(seg[0][1]), 6): mcolors.to_hex(c) for coll in ax.collections
            for seg, c in zip(coll.get_segments(), coll.get_colors(), strict=True)}
    assert bars[round(rows["edge_side [m]"], 6)] == "#999999"
    assert bars[round(rows["ball_speed [m/s]"], 6)] == OKABE_ITO[0].lower()
    assert round(rows["smash [1]"], 6) not in bars  # no interval: no bar


def test_weights_figure_without_fits_is_an_error():
    with pytest.raises(ReportError, match="no fit"):
        weights_figure({})


# --- table cells -------------------------------------------------------------------------

def _cell_fit(best: str) -> dict:
    cells = [f"cell_{d}_{s}" for d in ("short", "mid", "long") for s in ("fh", "mid", "bh")]
    return fit_dict({c: (1.0 if c == best else -0.1, 0.5 if c == best else -0.3, 1.5 if c == best else 0.1)
                     for c in cells})


def _strongest_patch(ax):
    """Give the (x centre, y centre) of the cell patch with the most saturated purple (the highest weight)."""
    patches = [p for p in ax.patches if p.get_fill() and p.get_width() > 0.3]
    best = max(patches, key=lambda p: -sum(p.get_facecolor()[:3]))
    return best.get_x() + best.get_width() / 2, best.get_y() + best.get_height() / 2


@pytest.mark.parametrize("hand, side_sign", [("right", 1.0), ("left", -1.0)])
def test_the_forehand_cell_lies_on_the_receivers_forehand_side(hand, side_sign):
    # A right-handed receiver's forehand is +y in the hitter's frame (docs/design.md §2), a left-hander's −y.
    fig = cell_map_figure({"p": _cell_fit("cell_long_fh")}, handedness={"p": hand})
    x, y = _strongest_patch(fig.axes[0])
    assert np.sign(x) == side_sign and abs(x) > 0.7625 / 3
    assert y > 2 * 1.37 / 3  # long: the third nearest the end line


def test_the_table_half_is_seen_from_the_hitters_end():
    fig = cell_map_figure({"p": _cell_fit("cell_short_bh")})
    ax = fig.axes[0]
    left, right = ax.get_xlim()
    assert left > right  # +y (a right-hander's forehand) on the left of the picture
    assert [t.get_text() for t in ax.get_xticklabels()] == ["forehand", "middle", "backhand"]
    x, y = _strongest_patch(ax)
    assert x < 0 and y < 1.37 / 3


def test_an_uncertain_cell_is_hatched_and_says_cannot_tell():
    fit = _cell_fit("cell_mid_mid")
    fig = cell_map_figure({"p": fit})
    ax = fig.axes[0]
    hatched = [p for p in ax.patches if p.get_hatch()]
    assert len(hatched) == 8  # every cell but the clear one
    assert sum("cannot tell" in t.get_text() for t in ax.texts) == 8


def test_cell_map_of_simulated_fits_writes_an_image(tmp_path):
    fits = sample_fits()
    assert_image(cell_map_figure(fits, handedness={"novice": "left"}), tmp_path, "cells")


def test_cell_map_without_cell_weights_is_an_error():
    with pytest.raises(ReportError, match="cell"):
        cell_map_figure({"p": fit_dict({"ball_speed": (0.1, None, None)})})


# --- horizons, skill, clusters -------------------------------------------------------------

def test_horizon_curves_leave_out_values_the_study_did_not_compute(tmp_path):
    fig = horizon_figure(horizons_result())
    assert_image(fig, tmp_path, "horizons")
    reward_axis = fig.axes[1]
    first = [line for line in reward_axis.lines if line.get_label() == "all features"][0]
    assert list(np.round(first.get_xdata(), 3)) == [0.975, 1.975]  # H = 3 is null; offset −0.025 per set
    assert list(first.get_ydata()) == [0.10, 0.16]


def test_a_single_horizon_block_draws_one_line_per_panel():
    fig = horizon_figure(horizons_result()["all features"])
    assert [len([line for line in ax.lines if line.get_label() == "all features"]) for ax in fig.axes[:3]] == [1, 1, 1]


def test_skill_figure_marks_the_threshold_and_the_predicted_class(tmp_path):
    result = classify_result()
    fig = skill_figure(result)
    assert_image(fig, tmp_path, "skill")
    ax = fig.axes[0]
    assert any(list(line.get_xdata()) == [0.1, 0.1] for line in ax.lines)
    labels = [t.get_text() for t in ax.get_yticklabels()]
    e4 = [line for line in ax.lines if line.get_marker() in ("o", "s") and
          line.get_ydata()[0] == labels.index("e4")][0]
    assert e4.get_marker() == "s"  # predicted novice
    assert mcolors.to_hex(e4.get_color()) == OKABE_ITO[0].lower()  # labelled expert


def test_coassignment_orders_players_by_map_cluster(tmp_path):
    result = cluster_result()
    fig = coassignment_figure(result)
    assert_image(fig, tmp_path, "coassignment")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a1 (0)", "a2 (0)", "a3 (0)", "b1 (1)", "b2 (1)"]
    shown = ax.images[0].get_array()
    assert shown[0, 1] == 0.9 and shown[0, 3] == 0.15 and shown[3, 4] == 0.9


def test_style_map_places_players_by_the_principal_components_of_their_weights(tmp_path):
    names = ["ball_speed", "edge_side", "smash"]
    rng = np.random.default_rng(0)
    weights = {p: dict(zip(names, rng.normal(size=3), strict=True)) for p in ("a1", "a2", "b1", "b2")}
    fits = {p: fit_dict({n: (v, None, None) for n, v in w.items()}) for p, w in weights.items()}
    result = cluster_result(tuple(weights))
    fig = style_map_figure(fits, result["assignments"], k_posterior=result["k_posterior"])
    assert_image(fig, tmp_path, "styles")
    table = pd.DataFrame(weights).T[names].to_numpy()
    centred = table - table.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    expected = np.abs(centred @ vt[:2].T)  # PCA up to the sign of each axis
    drawn = np.abs(np.concatenate([c.get_offsets() for c in fig.axes[0].collections]))
    order = [p for c in ("0", "1") for p in weights if result["assignments"][p] == c]
    np.testing.assert_allclose(drawn, expected[[list(weights).index(p) for p in order]], atol=1e-9)


def test_style_map_needs_three_players():
    fits = {p: fit_dict({"ball_speed": (0.1, None, None), "smash": (0.2, None, None)}) for p in ("a", "b")}
    with pytest.raises(ReportError, match="at least 3 players"):
        style_map_figure(fits)


# --- rallies ---------------------------------------------------------------------------

def test_rally_from_strokes_draws_every_hit_and_bounce(tmp_path):
    strokes, _ = simulated()
    match, rally = example_rallies(strokes, 1)[0]
    rows = strokes[(strokes["match_id"] == match) & (strokes["rally_id"] == rally)]
    fig = rally_figure(strokes, match, rally)
    assert_image(fig, tmp_path, "rally_strokes")
    top = fig.axes[0]
    hits = [line for line in top.lines if line.get_marker() == "o" and len(line.get_xdata()) == 1]
    bounces = [line for line in top.lines if line.get_marker() == "x"]
    assert len(hits) == len(rows)
    assert len(bounces) == int(rows["bounce_x"].notna().sum())


def test_rally_from_tracks_draws_the_track_in_the_project_frame(tmp_path):
    strokes, tracks = simulated()
    match, rally = example_rallies(strokes, 1)[0]
    fig = rally_figure(strokes, match, rally, tracks)
    assert_image(fig, tmp_path, "rally_track")
    own = tracks[(tracks["match_id"] == match) & (tracks["rally_id"] == rally)]
    top, side = fig.axes[:2]
    drawn = np.concatenate([line.get_xydata() for line in top.lines if line.get_marker() in ("None", "") and
                            len(line.get_xdata()) > 5])
    expected = np.column_stack([own["Y"], -own["X"]])  # x = Y, y = −X
    assert {tuple(p) for p in np.round(expected, 9)} <= {tuple(p) for p in np.round(drawn, 9)}
    heights = np.concatenate([line.get_ydata() for line in side.lines if len(line.get_xdata()) > 5])
    assert np.isclose(heights.max(), own["Z"].max())


def test_example_rallies_are_a_typical_a_long_and_a_won_one():
    strokes, _ = simulated()
    picks = example_rallies(strokes, 3)
    assert len(set(picks)) == 3
    lengths = strokes.groupby(["match_id", "rally_id"], observed=True).size()
    median = np.sort(lengths.to_numpy())[(len(lengths) - 1) // 2]
    assert abs(lengths[picks[0]] - median) == (lengths - median).abs().min()
    last = strokes.groupby(["match_id", "rally_id"], observed=True)["outcome"].last().astype(str)
    assert last[picks[2]] == "winner" or (last == "winner").sum() == 0
    assert example_rallies(strokes, 3) == picks  # deterministic


def test_rally_not_in_the_table_is_an_error():
    strokes, _ = simulated()
    with pytest.raises(ReportError, match="no rally 'nope'"):
        rally_figure(strokes, strokes["match_id"].iloc[0], "nope")


# --- availability ------------------------------------------------------------------------

def test_availability_marks_each_unavailable_feature_with_a_cross(tmp_path):
    strokes, _ = simulated()
    simulated_report = {**compute_features(strokes).report(), "strokes": len(strokes)}
    load_report = {"source": "sony-ace", "rows_read": 500, "strokes": 190, "rallies": 40,
                   "dropped": {"rally with one event": 7, "no bounce after serve": 3},
                   "unavailable_features": {"opp_distance": "no receiver_y", "opp_motion": "no receiver_vy",
                                            "elbow_distance": "no receiver_y"}}
    fig = availability_figure({"simulated": simulated_report, "sony-ace": load_report})
    assert_image(fig, tmp_path, "availability")
    grid, bars = fig.axes[:2]
    ticks = [t.get_text() for t in grid.get_xticklabels()]
    crosses = [tuple(p) for c in grid.collections if c.get_gid() == "unavailable" for p in c.get_offsets()]
    assert sorted(ticks[int(x)] for x, y in crosses if y == 1) == ["elbow_distance", "opp_distance", "opp_motion"]
    assert not [p for p in crosses if p[1] == 0]  # the simulator supplies every feature
    assert sorted(int(p.get_width()) for p in bars.patches) == [3, 7]


def test_png_bytes_are_a_whole_png():
    fig = skill_figure(classify_result())
    assert decode_png(png_bytes(fig)).ndim == 3
