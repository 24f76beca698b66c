"""Shared fixtures: hand-made stroke tables and the location of the recorded datasets."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import settings

settings.register_profile("repeatable", derandomize=True, database=None)
settings.load_profile("repeatable")  # property tests draw the same examples on every run

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("PINGPONG_IRL_DATA", REPO.parent / "shared" / "data"))


@pytest.fixture
def shared_data() -> Path:
    """The folder of recorded datasets; the test is skipped when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"recorded datasets not found at {SHARED_DATA} (set PINGPONG_IRL_DATA to their folder)")
    return SHARED_DATA


@contextmanager
def tolerated_fit_warnings() -> Iterator[None]:
    """Let fits on small test data warn that they are unreliable, but fail a test whose solver did not converge."""
    from pingpong_irl.errors import FitWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        warnings.filterwarnings("error", message=r".*(before converging|did not converge)", category=FitWarning)
        yield


def make_strokes(rows: list[dict], **defaults) -> pd.DataFrame:
    """Build a raw stroke frame from partial rows, filling the columns a test does not care about."""
    base = {"match_id": "m", "rally_id": "r0", "stroke_index": 0, "hitter": "a", "receiver": "b",
            "t_hit": 0.0, "hit_x": -1.8, "hit_y": 0.0, "hit_z": 0.3, "vx": 8.0, "vy": 0.0, "vz": 1.0,
            "bounce_x": 0.8, "bounce_y": 0.0, "t_bounce": 0.3, "outcome": "in", "rally_winner": "a"}
    base.update(defaults)
    return pd.DataFrame([{**base, **row} for row in rows])


@pytest.fixture
def hand_strokes() -> pd.DataFrame:
    """Four strokes with hand-computed features (see tests/test_features.py)."""
    return make_strokes([
        # A: hitter at x < 0, right-handed receiver moving +y, ball to its backhand.
        dict(rally_id="r1", stroke_index=0, hitter="p1", receiver="p2", hit_x=-1.8, hit_y=0.3, vx=10.0,
             vy=-1.0, vz=1.0, bounce_x=0.9, bounce_y=-0.5, receiver_x=2.2, receiver_y=0.2, receiver_vy=1.0,
             receiver_handedness="right", outcome="in", rally_winner="p2"),
        # B: hitter at x > 0, left-handed receiver; a 20 m/s winner.
        dict(rally_id="r1", stroke_index=1, hitter="p2", receiver="p1", t_hit=0.7, hit_x=1.5, hit_y=-0.2,
             vx=-20.0, vy=2.0, vz=-1.0, bounce_x=-1.2, bounce_y=-0.6, t_bounce=0.8, receiver_x=-2.0,
             receiver_y=0.1, receiver_vy=-0.5, receiver_handedness="left", outcome="winner",
             rally_winner="p2"),
        # C: a net ball from x < 0.
        dict(rally_id="r2", stroke_index=0, hitter="p1", receiver="p2", hit_x=-1.6, hit_y=0.0, vx=12.0,
             vy=0.0, vz=-2.0, bounce_x=np.nan, bounce_y=np.nan, t_bounce=np.nan, receiver_x=2.0,
             receiver_y=0.0, receiver_vy=0.0, receiver_handedness="left", outcome="net", rally_winner="p2"),
        # D: a ball from x > 0 that missed the table.
        dict(rally_id="r3", stroke_index=0, hitter="p2", receiver="p1", hit_x=1.9, hit_y=0.4, vx=-9.0,
             vy=3.0, vz=2.0, bounce_x=np.nan, bounce_y=np.nan, t_bounce=np.nan, receiver_x=-2.4,
             receiver_y=0.5, receiver_vy=0.3, receiver_handedness="right", outcome="out",
             rally_winner="p1"),
    ])
