"""Every loader on its real dataset: bounces on the table, on the receiver's half, in the project frame."""

import numpy as np
import pytest

from pingpong_irl import compute_features
from pingpong_irl.loaders import load
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH

DATASETS = [("sony-ace", "sony_ace"), ("lyon", "lyon"), ("tt3d", "tt3d"), ("palsim", "palsim"),
            ("openttgames", "openttgames/events")]


@pytest.mark.realdata
@pytest.mark.parametrize(("fmt", "folder"), DATASETS, ids=[d[0] for d in DATASETS])
def test_every_loaded_bounce_is_on_the_receivers_half_of_the_table(shared_data, fmt, folder):
    strokes, report = load(fmt, shared_data / folder)
    landed = strokes.dropna(subset=["bounce_x", "bounce_y"])
    assert (landed["bounce_x"].abs() <= HALF_LENGTH + 0.02).all()
    assert (landed["bounce_y"].abs() <= HALF_WIDTH + 0.02).all()
    known = landed.dropna(subset=["hit_x"])
    assert (np.sign(known["bounce_x"]) == -np.sign(known["hit_x"])).all()
    assert (landed["outcome"].isin(["in", "winner"])).all()  # a failed stroke has no receiver-half bounce
    assert report.strokes == len(strokes) and report.rallies > 0
    assert strokes.groupby(["match_id", "rally_id"])["rally_winner"].nunique().eq(1).all()
    last = strokes.groupby(["match_id", "rally_id"]).tail(1)
    assert last["outcome"].isin(["winner", "net", "out"]).all()  # every rally's last stroke carries the end
    assert set(compute_features(strokes).unavailable) == set(report.unavailable_features)
