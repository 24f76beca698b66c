"""TT3D 3D ball tracks → stroke table: hits, bounces and velocities found in the trajectory.

Two layouts are read. The TT3D benchmark (cogsys-tuebingen ``tt3d``,
``data/evaluation/3D_gt``) has one CSV per ball flight, ``Timestamp,X,Y,Z`` in seconds and
metres at about 180 Hz, on one clock; consecutive flights chain into a rally when the
next starts within ``gap_s`` of the last one's end and travels the other way. The
simulator writes one Parquet file with ``match_id, rally_id, Timestamp, X, Y, Z`` (rallies
given; without ``rally_id`` the samples chain by the same gap rule). Both use TT3D axes,
X across the width, Y along the length, Z up, origin at the centre of the surface; the
project frame is x = Y, y = −X, z = Z (a rotation about z).

Hits, bounces and the outgoing velocity come from :mod:`~pingpong_irl.loaders.ball_track`.
Hitters follow from the direction of travel: a ball moving toward +x was hit by the
player at the x < 0 end. The source records no outcome; rally ends are derived
(:data:`RALLY_END_RULE`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import LoaderError, first_line
from ..strokes import rally_codes
from ._common import bounce_on_table, expand_paths, numbers, read_csv
from .ball_track import TrackSettings, find_events
from .report import Counter, LoadResult, finish

SOURCE = "tt3d"
DEFAULT_GAP_S = 0.6
"""Longest pause [s] between one flight's last sample and the next one's first within a rally.
In the TT3D files returns follow within 0.02–0.45 s and new rallies after 0.6 s or more."""
DEFAULT_PLAYERS = ("player_xneg", "player_xpos")
"""Player ids: the player at the x < 0 end, the player at the x > 0 end."""
COLUMNS = ("Timestamp", "X", "Y", "Z")
MAX_BALL_SPEED = 40.0
"""Fastest plausible ball [m/s] (the fastest recorded smashes are about 30 m/s); faster is a fit error."""
FELL_BELOW_M = 0.4
"""How far below the playing surface [m] (which is 0.76 m above the floor) a last ball must be tracked for the
track to show the rally's end: a ball that low has gone by; in the TT3D files returned balls are struck up to
0.37 m past the end line, as far as the unreturned last balls are tracked, so how far a ball got shows nothing."""
RALLY_END_RULE = (
    "outcomes only where the track shows them: a last ball that reached the net's plane below its top, turned "
    f"back there or never passed it is 'net'; one tracked until it fell more than {FELL_BELOW_M:g} m below the "
    "surface is a 'winner' when it bounced on the receiver's half (no return) and 'out' when it did not; a track "
    "that stops before that has an 'unknown' outcome: its rally has no winner, and its won/lost are unavailable")


def load_tt3d(paths: str | os.PathLike | list, *, gap_s: float = DEFAULT_GAP_S,
              players: tuple[str, str] = DEFAULT_PLAYERS, match_id: str | None = None,
              resample_hz: float | None = None, settings: TrackSettings | None = None) -> LoadResult:
    """Give the strokes detected in TT3D ball tracks (CSV flights, folders of them, or a Parquet file).

    ``gap_s`` [s] chains flights into rallies; ``players`` names the players at the x < 0
    and x > 0 ends; ``match_id`` defaults to the CSVs' folder name (a Parquet file's own
    ``match_id`` column wins). ``resample_hz`` first resamples every track segment onto a
    uniform clock (linear interpolation, never across a pause). ``settings`` tunes the
    detector. Raises :class:`LoaderError` naming the file and field on a bad track file.
    """
    if not (isinstance(gap_s, (int, float)) and np.isfinite(gap_s) and gap_s > 0):
        raise LoaderError(f"gap_s: expected a positive pause in seconds, got {gap_s!r}.")
    if resample_hz is not None and not (np.isfinite(resample_hz) and resample_hz > 0):
        raise LoaderError(f"resample_hz: expected a positive rate in Hz, got {resample_hz!r}.")
    if len(players) != 2 or players[0] == players[1]:
        raise LoaderError(f"players: expected two different player ids, got {players!r}.")
    settings = settings or TrackSettings()
    files = expand_paths(paths, ("*.csv", "*.parquet", "*.pq"), "TT3D ball-track")
    dropped, notes = Counter(), []
    samples, rows = read_tracks(files, gap_s=gap_s, match_id=match_id, dropped=dropped)
    if resample_hz:
        samples = _resample(samples, resample_hz, settings.segment_gap_s)
        notes.append(f"tracks resampled at {resample_hz:g} Hz before detection")
    codes, keys = pd.factorize(pd.MultiIndex.from_frame(samples[["match_id", "rally_id"]]))
    events, orphan = find_events(codes, samples["t"].to_numpy(), samples[["x", "y", "z"]].to_numpy(), settings)
    dropped.add("track sample in no detected flight (before the first hit, after the net, or in a last "
                "turn too short to fit)",
                int(orphan.sum()))
    strokes = _strokes(events, keys, samples, players, notes)
    if strokes.empty:
        return finish(strokes, source=SOURCE, files=[str(f) for f in files], rows_read=rows, dropped=dropped)
    notes = ["TT3D axes → project frame: x = Y, y = −X, z = Z",
             "stroke_index counts a rally's tracked strokes; 'serve' marks strokes whose ball bounced on the "
             "hitter's own half first (a track may start after the serve)",
             f"flights chain into a rally when the next starts within {gap_s:g} s and travels the other way",
             "hits: turning points of x away from the net; bounces: height minima over the table; times, "
             "positions and velocities from local quadratic fits (hits between TT3D files are extrapolated "
             "into the untracked gap)", RALLY_END_RULE, *dict.fromkeys(notes)]
    flagged = Counter()
    speed = np.sqrt(strokes["vx"] ** 2 + strokes["vy"] ** 2 + strokes["vz"] ** 2)
    fast = (speed > MAX_BALL_SPEED).to_numpy()
    flagged.add(f"ball faster than {MAX_BALL_SPEED:g} m/s after the hit, a fit error (velocity set to NaN)",
                int(fast.sum()))
    strokes.loc[fast, ["vx", "vy", "vz"]] = np.nan
    off = ~bounce_on_table(strokes["bounce_x"], strokes["bounce_y"])
    flagged.add("bounce farther than 0.15 m off the table (set to NaN)", int(off.sum()))
    strokes.loc[off, ["bounce_x", "bounce_y", "t_bounce"]] = np.nan
    return finish(strokes, source=SOURCE, files=[str(f) for f in files], rows_read=rows, dropped=dropped,
                  flagged=flagged, notes=notes,
                  settings={"gap_s": float(gap_s), "players": list(players), "resample_hz": resample_hz})


def read_tracks(files: list[Path], *, gap_s: float = DEFAULT_GAP_S, match_id: str | None = None,
                dropped: Counter | None = None) -> tuple[pd.DataFrame, int]:
    """Give the samples of track files in the project frame, with match, rally and flight ids.

    CSV files are flights chained into rallies (see :func:`load_tt3d`); Parquet files keep
    their rallies or are split at pauses longer than ``gap_s``. Gives the samples sorted
    by (match, rally, time) and the number of samples read.
    """
    dropped = Counter() if dropped is None else dropped
    flights, parts, rows = [], [], 0
    for path in files:
        if path.suffix.lower() in (".parquet", ".pq"):
            frame = _read_parquet(path, match_id, gap_s, dropped)
            rows += frame.attrs.pop("rows")
            parts.append(frame)
        else:
            flight = _read_flight(path, dropped)
            rows += flight.attrs.pop("rows")
            flights.append(flight)
    if flights:
        parts.append(_chain(flights, gap_s, match_id or files[0].parent.name or SOURCE))
    samples = pd.concat(parts, ignore_index=True)
    samples = samples.sort_values(["match_id", "rally_id", "t"], kind="stable").reset_index(drop=True)
    return samples, rows


# --- helpers -------------------------------------------------------------------------

def _project(ids: pd.DataFrame, values: dict[str, np.ndarray], dropped: Counter) -> pd.DataFrame:
    """Give samples in the project frame (t, x = Y, y = −X, z = Z) beside ``ids``, complete and unrepeated."""
    frame = pd.concat([ids.reset_index(drop=True), pd.DataFrame(
        {"t": values["Timestamp"], "x": values["Y"], "y": -values["X"], "z": values["Z"]})], axis=1)
    missing = frame[["t", "x", "y", "z"]].isna().any(axis=1)
    dropped.add("sample with a missing time or coordinate", int(missing.sum()))
    frame = frame[~missing]
    duplicate = frame.duplicated([*ids.columns, "t"])
    dropped.add("sample repeating an earlier timestamp", int(duplicate.sum()))
    return frame[~duplicate].sort_values([*ids.columns, "t"], kind="stable").reset_index(drop=True)


def _read_flight(path: Path, dropped: Counter) -> pd.DataFrame:
    raw, _ = read_csv(path, COLUMNS, "TT3D ball-track CSV")
    flight = _project(pd.DataFrame({"flight": [path.name] * len(raw)}),
                      {c: numbers(raw, c, path) for c in COLUMNS}, dropped)
    if len(flight) < 3:
        raise LoaderError(f"{path}: holds {len(flight)} usable samples; expected a ball flight of at least 3.")
    flight.attrs["rows"] = len(raw)
    return flight


def _chain(flights: list[pd.DataFrame], gap_s: float, match_id: str) -> pd.DataFrame:
    """Put CSV flights in time order and chain them into rallies (short pause, opposite direction)."""
    flights = sorted(flights, key=lambda f: f["t"].iloc[0])
    first = np.array([f["t"].iloc[0] for f in flights])
    last = np.array([f["t"].iloc[-1] for f in flights])
    way = np.array([np.sign(f["x"].iloc[-1] - f["x"].iloc[0]) for f in flights])
    pause = first[1:] - last[:-1]
    new = np.r_[True, (pause > gap_s) | (pause < 0) | (way[1:] == way[:-1])]
    rally = np.cumsum(new) - 1
    names = np.array([Path(f["flight"].iloc[0]).stem for f in flights])[np.flatnonzero(new)][rally]
    return pd.concat([f.assign(rally_id=name) for f, name in zip(flights, names)],
                     ignore_index=True).assign(match_id=match_id)


def _read_parquet(path: Path, match_id: str | None, gap_s: float, dropped: Counter) -> pd.DataFrame:
    try:
        raw = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several types for a damaged or foreign file
        raise LoaderError(f"{path}: cannot be read as Parquet ({first_line(exc)}); expected a ball-track "
                          f"file with columns {', '.join(COLUMNS)}.") from exc
    missing = [c for c in COLUMNS if c not in raw.columns]
    if missing:
        raise LoaderError(f"{path}: missing column '{missing[0]}'; expected a ball-track file with columns "
                          f"match_id, rally_id, {', '.join(COLUMNS)}.")
    if len(raw) == 0:
        raise LoaderError(f"{path}: holds no samples; expected a ball-track file.")
    for column in COLUMNS:
        if not (pd.api.types.is_numeric_dtype(raw[column]) and not pd.api.types.is_bool_dtype(raw[column])):
            raise LoaderError(f"{path}: column '{column}': expected numbers, got {raw[column].dtype} values.")
    values = {c: raw[c].to_numpy(dtype=float, na_value=np.nan) for c in COLUMNS}
    for column, v in values.items():
        if np.isinf(v).any():
            raise LoaderError(f"{path}: column '{column}', row {int(np.flatnonzero(np.isinf(v))[0])}: "
                              f"expected a finite number, got {v[np.isinf(v)][0]}.")
    ids = pd.DataFrame({
        "match_id": raw["match_id"].astype(str) if "match_id" in raw.columns else (match_id or path.stem),
        "rally_id": raw["rally_id"].astype(str) if "rally_id" in raw.columns else "",
    }, index=raw.index)
    track = _project(ids, values, dropped)
    if "rally_id" not in raw.columns:  # no rallies given: split each match at long pauses
        pause = np.r_[True, (track["match_id"].to_numpy()[1:] != track["match_id"].to_numpy()[:-1])
                      | (np.diff(track["t"].to_numpy()) > gap_s)]
        track["rally_id"] = "rally_" + (np.cumsum(pause) - 1).astype(str)
    track["flight"] = track["rally_id"]
    track.attrs["rows"] = len(raw)
    return track


def _resample(samples: pd.DataFrame, rate_hz: float, pause_s: float) -> pd.DataFrame:
    """Resample every uninterrupted stretch of every rally onto a uniform clock at ``rate_hz``."""
    t = samples["t"].to_numpy()
    key = rally_codes(samples)
    stretch = np.cumsum(np.r_[True, (key[1:] != key[:-1]) | (np.diff(t) > pause_s)])
    parts = []
    for _, part in samples.groupby(stretch, sort=False):  # a loop over track stretches, not samples
        times = part["t"].to_numpy()
        grid = np.arange(times[0], times[-1] + 1e-12, 1.0 / rate_hz)
        parts.append(pd.DataFrame({"match_id": part["match_id"].iloc[0], "rally_id": part["rally_id"].iloc[0],
                                   "flight": np.asarray(part["flight"])[np.searchsorted(times, grid, "right") - 1],
                                   "t": grid, **{c: np.interp(grid, times, part[c].to_numpy()) for c in "xyz"}}))
    return pd.concat(parts, ignore_index=True)


def _fell(events: pd.DataFrame, codes: np.ndarray, last: np.ndarray, samples: pd.DataFrame) -> np.ndarray:
    """Tell, per detected hit, whether its rally's track after it reaches :data:`FELL_BELOW_M` below the surface."""
    rally = rally_codes(samples)
    t_last = np.full(int(max(rally.max(), codes.max())) + 1, np.inf)
    t_last[codes[last]] = events["t_hit"].to_numpy()[last]
    after = samples["t"].to_numpy() > t_last[rally]
    low = np.zeros_like(t_last, dtype=bool)
    low[rally[after & (samples["z"].to_numpy() < -FELL_BELOW_M)]] = True
    return low[codes]


def _strokes(events: pd.DataFrame, keys, samples: pd.DataFrame, players, notes: list[str]) -> pd.DataFrame:
    """Turn detected hits into stroke-table rows with hitters, outcomes and winners."""
    if events.empty:
        return pd.DataFrame()
    codes = events["rally"].to_numpy()
    match = np.array([k[0] for k in keys], dtype=object)[codes]
    rally = np.array([k[1] for k in keys], dtype=object)[codes]
    forward = events["direction"].to_numpy() > 0
    hitter = np.where(forward, players[0], players[1])
    receiver = np.where(forward, players[1], players[0])
    last = np.r_[codes[1:] != codes[:-1], True]
    landed = events["bounce_x"].notna().to_numpy()
    at_net = events["ended_at_net"].to_numpy() | events["met_net"].to_numpy() | (events["reach"].to_numpy() < 0.1)
    passed = _fell(events, codes, last, samples)
    outcome = np.where(~last, "in", np.where(at_net & ~landed, "net", np.where(
        ~passed, "unknown", np.where(landed, "winner", "out"))))
    cut = int(events["cut_short"].to_numpy()[last].sum())
    if cut:
        notes.append(f"{cut} rallies end with a return too short to measure: the track shows a return but "
                     f"not how the rally ended, so their last measured stroke is 'unknown'")
    unlanded = int((~last & ~landed).sum())
    if unlanded:
        notes.append(f"{unlanded} strokes were returned without a detected bounce on the receiver's half")
    final = pd.Series(np.arange(len(codes))).groupby(codes).transform("max").to_numpy()
    winner = np.where(outcome[final] == "winner", hitter[final],
                      np.where(outcome[final] == "unknown", None, receiver[final]))
    unknown = int((outcome == "unknown").sum())
    if unknown:
        notes.append(f"{unknown} of {int(last.sum())} rallies have an unknown outcome: their track stops before "
                     f"the rally ends")
    sample = np.minimum(events["sample"].to_numpy() + (~events["serve"].to_numpy()), len(samples) - 1)
    return pd.DataFrame({
        "match_id": match.astype(str), "rally_id": rally.astype(str),
        "stroke_index": pd.Series(codes).groupby(codes).cumcount().to_numpy(),
        "hitter": hitter, "receiver": receiver, **{c: events[c].to_numpy() for c in (
            "t_hit", "hit_x", "hit_y", "hit_z", "vx", "vy", "vz", "bounce_x", "bounce_y", "t_bounce")},
        "outcome": outcome, "rally_winner": winner, "flight": samples["flight"].to_numpy()[sample],
        "serve": events["own_bounce"].to_numpy(),
    })
