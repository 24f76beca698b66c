"""The project frame, ITTF sizes and turning strokes into the hitter's frame."""

import numpy as np
import pandas as pd

from pingpong_irl import table


def test_ittf_sizes_are_the_documented_ones():
    assert (table.HALF_LENGTH, table.HALF_WIDTH) == (1.37, 0.7625)
    assert (table.TABLE_HEIGHT, table.NET_HEIGHT, table.BALL_DIAMETER, table.BALL_MASS) == (0.76, 0.1525, 0.04, 0.0027)


def test_hitter_side_is_the_sign_of_the_hit_position():
    sign = table.hitter_side_sign(np.array([-1.5, 1.5, 0.0, np.nan]), np.array([5.0, -5.0, -3.0, 4.0]))
    np.testing.assert_array_equal(sign, [1.0, -1.0, -1.0, 1.0])


def test_half_turn_negates_planar_columns_only():
    frame = pd.DataFrame({"hit_x": [1.0, 2.0], "hit_y": [0.5, -0.5], "hit_z": [0.3, 0.3],
                          "spin_z": [10.0, 10.0], "spin_x": [5.0, 5.0]})
    turned = table.half_turn(frame, rows=[True, False])
    assert turned["hit_x"].tolist() == [-1.0, 2.0]
    assert turned["hit_y"].tolist() == [-0.5, -0.5]
    assert turned["spin_x"].tolist() == [-5.0, 5.0]
    assert turned["hit_z"].tolist() == [0.3, 0.3] and turned["spin_z"].tolist() == [10.0, 10.0]
    assert frame["hit_x"].tolist() == [1.0, 2.0]  # the input is not changed


def test_to_hitter_frame_puts_every_hitter_at_negative_x():
    frame = pd.DataFrame({"hit_x": [1.2, -1.2], "vx": [-9.0, 9.0], "bounce_x": [-0.5, 0.5]})
    turned = table.to_hitter_frame(frame)
    assert (turned["hit_x"] < 0).all() and (turned["vx"] > 0).all() and (turned["bounce_x"] > 0).all()


def test_cell_boundaries():
    third_l = table.HALF_LENGTH / 3
    depth, side = table.cell_indices(np.array([0.01, third_l, third_l + 1e-9, 1.37]),
                                     np.array([0.76, 0.2, -0.2, -0.76]))
    assert depth.tolist() == [0, 0, 1, 2]
    assert side.tolist() == [0, 1, 1, 2]
