"""TT3D ball-track loader: hits, bounces and velocities found in tracks with known truth, and real files."""

import itertools

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import LoaderError
from pingpong_irl.loaders import load_tt3d
from pingpong_irl.loaders.tt3d import DEFAULT_GAP_S
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH
from pingpong_irl.testing.tracks import score_detection, synthetic_tracks


@pytest.fixture(scope="module")
def camera_tracks():
    """24 rallies seen like the TT3D cameras: 180 Hz, 2 mm noise."""
    return synthetic_tracks(24, rate_hz=180.0, noise_m=0.002, random_state=11)


def _load(tmp_path, tracks, name="tracks.parquet", **options):
    path = tmp_path / name
    tracks.to_parquet(path)
    return load_tt3d(path, **options)


def test_detector_finds_hits_and_bounces_on_camera_like_tracks(tmp_path, camera_tracks):
    tracks, truth = camera_tracks
    strokes, report = _load(tmp_path, tracks)
    score = score_detection(strokes, truth)
    assert score["precision"] >= 0.95 and score["recall"] >= 0.95
    assert score["bounce_error_median_m"] < 0.02
    assert score["bounces_compared"] >= 0.9 * truth["bounce_x"].notna().sum()
    assert report.rallies == truth.groupby("rally_id").ngroups


def test_velocities_come_from_local_fits_close_to_the_truth(tmp_path, camera_tracks):
    tracks, truth = camera_tracks
    strokes, _ = _load(tmp_path, tracks)
    both = strokes.merge(truth, on=["match_id", "rally_id", "stroke_index"], suffixes=("", "_true"))
    error = np.sqrt(sum((both[c] - both[f"{c}_true"]) ** 2 for c in ("vx", "vy", "vz")))
    speed = np.sqrt(sum(both[f"{c}_true"] ** 2 for c in ("vx", "vy", "vz")))
    assert (error / speed).median() < 0.05
    assert (both["t_hit"] - both["t_hit_true"]).abs().median() < 0.005


def test_outcomes_winners_hitters_and_serves_follow_the_track(tmp_path, camera_tracks):
    tracks, truth = camera_tracks
    strokes, _ = _load(tmp_path, tracks)
    both = strokes.merge(truth, on=["match_id", "rally_id", "stroke_index"], suffixes=("", "_true"))
    assert len(both) == len(truth)
    assert (both["hitter"] == both["hitter_true"]).all()
    shown = (both["outcome"] != "unknown").to_numpy()
    last = both.groupby("rally_id")["stroke_index"].transform("max").eq(both["stroke_index"]).to_numpy()
    assert (both["outcome"] == both["outcome_true"])[shown].mean() >= 0.95
    assert (both["rally_winner"] == both["rally_winner_true"])[both["rally_winner"].notna()].mean() >= 0.95
    assert (~shown <= last).all()
    # the generator stops some last flights at their bounce: the track shows no end, so the outcome is unknown
    stops = both[~shown]
    assert 0 < len(stops) < 0.5 * both["rally_id"].nunique()
    assert both.loc[~shown, "rally_id"].map(both.groupby("rally_id")["rally_winner"].first()).isna().all()
    assert (both["serve"] == (both["stroke_index"] == 0)).mean() >= 0.95


@pytest.mark.slow
def test_simulator_like_tracks_at_an_irregular_2khz_are_read(tmp_path):
    dense, truth = synthetic_tracks(6, rate_hz=None, noise_m=0.0, random_state=5, physics_dt=1e-3)
    rng = np.random.default_rng(0)
    parts = []
    for rally, track in dense.groupby("rally_id"):  # irregular physics steps of 0.3–0.7 ms
        span = track["Timestamp"].iloc[-1] - track["Timestamp"].iloc[0]
        times = np.cumsum(rng.uniform(3e-4, 7e-4, int(span / 5e-4)))
        times = track["Timestamp"].iloc[0] + times[times < span]
        parts.append(pd.DataFrame({"match_id": "synthetic", "rally_id": rally, "Timestamp": times,
                                   **{c: np.interp(times, track["Timestamp"], track[c]) for c in "XYZ"}}))
    strokes, _ = _load(tmp_path, pd.concat(parts))
    score = score_detection(strokes, truth)
    assert score["precision"] >= 0.95 and score["recall"] >= 0.95 and score["bounce_error_median_m"] < 0.005
    resampled, report = _load(tmp_path, pd.concat(parts), name="again.parquet", resample_hz=180.0)
    score = score_detection(resampled, truth)
    assert score["recall"] >= 0.95 and score["bounce_error_median_m"] < 0.02
    assert "resampled at 180 Hz" in " ".join(report.notes)


@pytest.mark.slow
def test_hits_hidden_from_the_cameras_are_still_found(tmp_path):
    tracks, truth = synthetic_tracks(16, rate_hz=180.0, noise_m=0.002, random_state=3, untracked_s=0.03)
    strokes, _ = _load(tmp_path, tracks)
    score = score_detection(strokes, truth)
    assert score["precision"] >= 0.95 and score["recall"] >= 0.95 and score["bounce_error_median_m"] < 0.02


def test_csv_flights_chain_into_rallies_by_pause_and_direction(tmp_path):
    tracks, truth = synthetic_tracks(4, rate_hz=180.0, noise_m=0.001, random_state=2, untracked_s=0.03)
    folder = tmp_path / "flights"
    folder.mkdir()
    hits = truth.groupby("rally_id")["t_hit"].apply(np.sort)
    names = iter(range(1, 1000))
    for rally, track in tracks.groupby("rally_id"):  # one CSV per flight, as in TT3D
        which = np.searchsorted(hits[rally], track["Timestamp"].to_numpy(), side="right")
        for _, flight in track.groupby(which):
            flight[["Timestamp", "X", "Y", "Z"]].to_csv(folder / f"{next(names):03d}.csv", index=False)
    strokes, report = load_tt3d(folder)
    assert report.rallies == 4 and len(report.files) == len(truth)
    assert strokes.groupby("rally_id").size().sort_values().tolist() == \
        truth.groupby("rally_id").size().sort_values().tolist()
    assert strokes["match_id"].unique().tolist() == ["flights"]


def test_tt3d_axes_turn_into_the_project_frame(tmp_path):
    t = np.arange(0.0, 0.3, 1 / 180)
    # a ball moving along +Y (the table's length) at 6 m/s, offset toward +X, falling onto the table
    frame = pd.DataFrame({"Timestamp": t, "X": 0.3 + 0 * t, "Y": -1.4 + 6 * t, "Z": 0.3 + 1.0 * t - 4.905 * t**2})
    frame = frame[frame["Z"] > 0.02]
    rebound = pd.DataFrame({"Timestamp": t[-1] + t[1:30], "X": 0.3, "Y": frame["Y"].iloc[-1] + 5.5 * t[1:30],
                            "Z": 0.02 + 2.0 * t[1:30] - 4.905 * t[1:30] ** 2})
    path = tmp_path / "001.csv"
    pd.concat([frame, rebound]).to_csv(path, index=False)
    strokes, _ = load_tt3d(path)
    stroke = strokes.iloc[0]
    assert stroke.hitter == "player_xneg" and stroke.vx == pytest.approx(6.0, abs=0.3)
    assert stroke.hit_y == pytest.approx(-0.3, abs=0.01) and stroke.vy == pytest.approx(0.0, abs=0.2)
    assert stroke.bounce_y == pytest.approx(-0.3, abs=0.01) and stroke.bounce_x > 0


def test_a_ball_that_turns_back_at_the_net_is_a_net_ball(tmp_path):
    t = np.arange(0.0, 0.25, 1 / 180)
    forward = pd.DataFrame({"t": t, "x": -1.2 + 5 * t, "z": 0.25 - 0.4 * t})
    back_t = np.arange(1, 40) / 180
    back = pd.DataFrame({"t": t[-1] + back_t, "x": forward["x"].iloc[-1] - 0.8 * back_t,
                         "z": 0.15 - 4.905 * back_t**2})
    track = pd.concat([forward, back])
    frame = pd.DataFrame({"match_id": "m", "rally_id": "r", "Timestamp": track["t"], "X": 0.0, "Y": track["x"],
                          "Z": track["z"]})
    strokes, report = _load(tmp_path, frame)
    assert strokes["outcome"].tolist() == ["net"] and strokes["rally_winner"].tolist() == ["player_xpos"]
    assert report.rallies == 1 and strokes["bounce_x"].isna().all()


def test_tracks_without_rally_ids_split_at_long_pauses(tmp_path, camera_tracks):
    tracks, truth = camera_tracks
    strokes, report = _load(tmp_path, tracks.drop(columns="rally_id"))
    assert report.rallies == truth.groupby("rally_id").ngroups
    assert score_detection(strokes, truth, by=())["recall"] >= 0.95


# --- the real files --------------------------------------------------------------------

@pytest.fixture
def tt3d(shared_data):
    return load_tt3d(shared_data / "tt3d")


def _independent_chains(folder) -> list[list[str]]:
    """Chain the files by the documented rule, read with plain pandas."""
    rows = []
    for path in sorted(folder.glob("*.csv")):
        f = pd.read_csv(path)
        way = np.sign(f["Y"].iloc[-1] - f["Y"].iloc[0])
        rows.append((path.stem, f["Timestamp"].iloc[0], f["Timestamp"].iloc[-1], way))
    rows.sort(key=lambda r: r[1])
    chains = [[rows[0][0]]]
    for previous, current in itertools.pairwise(rows):
        if current[1] - previous[2] <= DEFAULT_GAP_S and current[3] != previous[3]:
            chains[-1].append(current[0])
        else:
            chains.append([current[0]])
    return chains


@pytest.mark.realdata
def test_tt3d_flights_chain_into_rallies_of_one_stroke_each(tt3d, shared_data):
    strokes, report = tt3d
    chains = _independent_chains(shared_data / "tt3d")
    assert report.strokes == 80 and report.rallies == len(chains) == 43
    got = strokes.groupby("rally_id", sort=False)["flight"].apply(lambda f: [n.removesuffix(".csv") for n in f])
    assert sorted(got.tolist()) == sorted(chains)
    assert max(len(c) for c in chains) == 10 and report.dropped == {}


@pytest.mark.realdata
def test_tt3d_bounces_lie_on_the_receivers_half_and_speeds_are_plausible(tt3d):
    strokes, report = tt3d
    assert strokes["bounce_x"].notna().all()  # every TT3D flight lands on the far half
    assert (strokes["bounce_x"].abs() <= HALF_LENGTH + 0.02).all()
    assert (strokes["bounce_y"].abs() <= HALF_WIDTH + 0.02).all()
    assert (np.sign(strokes["bounce_x"]) == np.where(strokes["hitter"] == "player_xneg", 1, -1)).all()
    speed = np.sqrt(strokes["vx"] ** 2 + strokes["vy"] ** 2 + strokes["vz"] ** 2)
    assert speed.between(2.0, 20.0).all()  # two amateur players
    assert (strokes["t_bounce"] - strokes["t_hit"]).between(0.1, 1.0).all()
    assert report.flagged == {}
    assert set(report.unavailable_features) == {"opp_distance", "opp_motion", "elbow_distance"}


def test_a_toss_before_the_serve_is_not_a_flight(tmp_path):
    tracks, truth = synthetic_tracks(3, rate_hz=180.0, noise_m=0.001, random_state=8)
    parts = []
    for rally, track in tracks.groupby("rally_id"):
        start = track.iloc[0]
        lead = np.arange(1, 73)[::-1] / 180.0  # 0.4 s of a vertical toss before the serve
        toss = pd.DataFrame({"match_id": start.match_id, "rally_id": rally, "Timestamp": start.Timestamp - lead,
                             "X": start.X, "Y": start.Y, "Z": start.Z + 2.0 * lead - 4.905 * lead**2})
        parts += [toss, track]
    strokes, report = _load(tmp_path, pd.concat(parts))
    score = score_detection(strokes, truth, tolerance_s=0.02)
    assert score["precision"] == score["recall"] == 1.0
    assert 3 * 72 <= sum(report.dropped.values()) <= 3 * 73  # the toss, and at most the hit's own sample


def test_a_ball_that_never_travels_is_no_stroke(tmp_path):
    t = np.arange(0, 1, 1 / 180)
    frame = pd.DataFrame({"Timestamp": t, "X": 0.1, "Y": 1.0, "Z": 0.5})
    path = tmp_path / "still.csv"
    frame.to_csv(path, index=False)
    with pytest.raises(LoaderError, match="still.csv: holds no strokes"):
        load_tt3d(path)


def _straight_track(z0: float, vz: float, tmp_path, name: str, x0: float = -1.6, vx: float = 8.0):
    """One flight along +x from x0, under gravity only, sampled at 180 Hz until it falls below the floor."""
    t = np.arange(0.0, 1.0, 1 / 180)
    z = z0 + vz * t - 4.905 * t**2
    frame = pd.DataFrame({"match_id": "m", "rally_id": name, "Timestamp": t, "X": 0.0, "Y": x0 + vx * t, "Z": z})
    return frame[frame["Z"] > -0.76]


@pytest.mark.parametrize(("z0", "vz", "vx", "expected"), [(0.25, 0.2, 8.0, "net"), (0.35, 0.6, 10.0, "out"),
                                                       (-0.3, -0.5, 8.0, "out")],
                         ids=["into-the-net", "long-over-the-net", "under-the-table"])
def test_a_last_ball_that_misses_the_table_is_net_only_when_it_meets_the_net(tmp_path, z0, vz, vx, expected):
    strokes, _ = _load(tmp_path, _straight_track(z0, vz, tmp_path, "r", vx=vx))
    assert strokes["outcome"].tolist() == [expected] and strokes["bounce_x"].isna().all()


def test_a_ball_hit_below_the_table_height_is_still_a_stroke(tmp_path):
    t = np.arange(0.0, 0.434, 1 / 180)  # after its bounce the ball passes the end line and drops below the surface
    incoming = pd.DataFrame({"Timestamp": t, "Y": 0.8 - 6.0 * t, "Z": 0.2 + 1.4 * t - 4.905 * t**2})
    t0, y0, z0 = incoming.iloc[-1]
    t_out = np.arange(1, 100) / 180
    outgoing = pd.DataFrame({"Timestamp": t0 + t_out, "Y": y0 + 7.5 * t_out, "Z": z0 + 3.0 * t_out - 4.905 * t_out**2})
    track = pd.concat([incoming, outgoing]).assign(match_id="m", rally_id="r", X=0.0)
    strokes, _ = _load(tmp_path, track[track["Z"] > -0.5])
    assert len(strokes) == 2 and strokes["hit_z"].iloc[1] < 0
    assert strokes["hitter"].tolist() == ["player_xpos", "player_xneg"]


SMALL_SCENARIO = {
    "simulation": {"seed": 3, "dt": 0.0005},
    "players": [
        {"id": "a", "handedness": "right", "horizon": 1, "rationality": 6.0, "execution_noise": 0.05,
         "reaction_time": 0.15, "max_lateral_speed": 3.2,
         "weights": {"cell_long_mid": 0.3, "opp_distance": 0.6, "won": 3.0, "lost": -3.0}},
        {"id": "b", "handedness": "left", "horizon": 1, "rationality": 6.0, "execution_noise": 0.05,
         "reaction_time": 0.15, "max_lateral_speed": 3.2,
         "weights": {"cell_long_bh": 0.5, "edge_side": -0.4, "won": 3.0, "lost": -3.0}},
    ],
    "matches": [{"players": ["a", "b"], "rallies": 40}],
}


@pytest.mark.slow
def test_detector_on_the_simulators_own_tracks(tmp_path):
    """The simulator's tracks at 180 Hz with 2 mm noise: hits ≥ 95 % precision and recall, bounces < 2 cm."""
    from pingpong_irl import sim
    from pingpong_irl.testing import degrade_tracks

    result = sim.simulate(sim.parse_scenario(SMALL_SCENARIO), tracks=True)
    camera = degrade_tracks(result.tracks, rate_hz=180.0, noise_m=0.002, random_state=0)
    strokes, _ = _load(tmp_path, camera)
    score = score_detection(strokes, result.strokes)
    assert score["precision"] >= 0.95 and score["recall"] >= 0.95
    assert score["bounce_error_median_m"] < 0.02
