"""Reading the result dictionaries: the fields the report needs, and one-sentence errors naming a missing one."""

from __future__ import annotations

import numpy as np
import pytest
from report_inputs import cluster_result, fit_dict, horizons_result

from pingpong_irl.errors import ReportError
from pingpong_irl.report.shapes import (
    CLEAR,
    NO_INTERVAL,
    UNCERTAIN,
    cell_grid,
    cluster_parts,
    horizon_blocks,
    interval_status,
    weight_frame,
)


def test_interval_status_excludes_covers_or_is_missing():
    status = interval_status(np.array([0.1, -0.5, -0.5, np.nan, 0.0]), np.array([0.4, -0.1, 0.3, np.nan, 0.2]))
    assert status.tolist() == [CLEAR, CLEAR, UNCERTAIN, NO_INTERVAL, UNCERTAIN]


def test_weights_come_in_the_documented_feature_order():
    fit = fit_dict({"lost": (-1.0, None, None), "ball_speed": (0.2, None, None), "cell_short_fh": (0.1, None, None)})
    assert list(weight_frame(fit).index) == ["cell_short_fh", "ball_speed", "lost"]


def test_a_fit_without_weights_is_named_in_the_error():
    with pytest.raises(ReportError, match=r"^fits\[p\]: field 'weights' is missing"):
        weight_frame({"method": "re"}, "fits[p]")


def test_cell_grid_is_depth_by_side_in_raw_units():
    cells = {f"cell_{d}_{s}": (i + 1.0, None, None)
             for i, (d, s) in enumerate((d, s) for d in ("short", "mid", "long") for s in ("fh", "mid", "bh"))}
    values, status = cell_grid(fit_dict(cells))
    assert values[0, 0] == 2.0 and values[2, 2] == 18.0 and values[1, 2] == 12.0  # raw = 2 × per_std here
    assert (status == NO_INTERVAL).all()


def test_horizon_blocks_read_one_block_or_several():
    several = horizon_blocks(horizons_result())
    assert list(several) == ["all features", "without proxies"]
    assert np.isnan(several["all features"]["frame"]["reward_difference"].iloc[2])
    single = horizon_blocks(horizons_result()["all features"])
    assert list(single) == ["all features"] and single["all features"]["best_horizon"] == 2


def test_cluster_parts_reorder_the_matrix_by_map_cluster():
    parts = cluster_parts(cluster_result(("b1", "a1", "a2")))
    assert parts["order"] == ["a1", "a2", "b1"]
    np.testing.assert_array_equal(parts["matrix"], [[1.0, 0.9, 0.15], [0.9, 1.0, 0.15], [0.15, 0.15, 1.0]])


def test_a_coassignment_missing_an_assigned_player_is_an_error():
    result = cluster_result(("a1", "b1", "a2"))
    result["assignments"]["c9"] = "2"
    with pytest.raises(ReportError, match="player 'c9'"):
        cluster_parts(result)
