"""Hypothesis fuzzing of every reader of user files: arbitrary input loads or raises the documented error type.

The Sony Ace and Lyon parsers are fuzzed in ``test_loaders_bad_input.py``; here the TT3D,
PaLSim and OpenTTGames loaders, the scenario parser (bytes and TOML-shaped data) and the
stroke-table reader (CSV bytes). Every refusal is one sentence.
"""

import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pingpong_irl import LoaderError, ScenarioError, StrokeTableError
from pingpong_irl.loaders import LOADERS
from pingpong_irl.sim import load_scenario, parse_scenario
from pingpong_irl.strokes import read_strokes

FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])  # the same examples on every run
JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                           lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                                       max_size=4), max_leaves=20)


def _one_sentence(exc: Exception) -> None:
    text = str(exc)
    assert text.strip() and "\n" not in text


def _load_or_refuse(fmt: str, name: str, content: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(content)
        try:
            strokes, report = LOADERS[fmt](path)
        except LoaderError as exc:
            _one_sentence(exc)
        else:
            assert report.strokes == len(strokes)


@FUZZ
@given(st.binary(max_size=2000))
def test_any_bytes_load_or_raise_the_tt3d_loaders_error(content):
    _load_or_refuse("tt3d", "001.csv", content)


@FUZZ
@given(st.binary(max_size=2000))
def test_any_bytes_load_or_raise_the_palsim_loaders_error(content):
    _load_or_refuse("palsim", "rally.json", content)


@FUZZ
@given(JSON_VALUES)
def test_any_json_loads_or_raises_the_palsim_loaders_error(value):
    _load_or_refuse("palsim", "rally.json", json.dumps(value).encode())


@FUZZ
@given(st.dictionaries(st.integers(0, 10_000).map(str), st.sampled_from(
    ["bounce", "net", "empty_event", "left_winner", "right_out", "right_net", "left_forehand_loop",
     "right_backhand_push", "left_forehand_serve", "right_forehand_serve"]), max_size=30))
def test_any_event_markup_loads_or_raises_the_openttgames_loaders_error(events):
    _load_or_refuse("openttgames", "events_markup1.json", json.dumps(events).encode())


@FUZZ
@given(st.binary(max_size=2000))
def test_any_bytes_load_or_raise_the_openttgames_loaders_error(content):
    _load_or_refuse("openttgames", "events_markup1.json", content)


@FUZZ
@given(st.binary(max_size=2000))
def test_any_bytes_give_a_scenario_or_a_scenario_error(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.toml"
        path.write_bytes(content)
        try:
            load_scenario(path)
        except ScenarioError as exc:
            _one_sentence(exc)


PLAYER = st.fixed_dictionaries({"id": st.text(min_size=0, max_size=4)}, optional={
    "horizon": st.integers(-2, 6) | st.floats(), "rationality": st.floats(), "execution_noise": st.floats(),
    "weights": st.dictionaries(st.sampled_from(["won", "lost", "cell_long_bh", "speed", "x"]), st.floats(),
                               max_size=3),
    "handedness": st.sampled_from(["left", "right", "both"]), "extra": st.integers()})


@FUZZ
@given(st.fixed_dictionaries({}, optional={
    "simulation": st.dictionaries(st.sampled_from(["seed", "dt", "n_candidates", "max_strokes", "other"]),
                                  st.integers(-5, 5000) | st.floats(), max_size=3),
    "players": st.lists(PLAYER, max_size=3),
    "matches": st.lists(st.fixed_dictionaries({"players": st.lists(st.text(max_size=4), max_size=3)},
                                              optional={"rallies": st.integers(-3, 50) | st.floats()}),
                        max_size=2),
    "unknown": st.integers()}))
def test_any_toml_shaped_data_gives_a_scenario_or_a_scenario_error(data):
    try:
        parse_scenario(data)
    except ScenarioError as exc:
        _one_sentence(exc)


HEADER = ("match_id,rally_id,stroke_index,hitter,receiver,t_hit,hit_x,hit_y,hit_z,vx,vy,vz,bounce_x,bounce_y,"
          "t_bounce,outcome,rally_winner\n")
FIELD = st.sampled_from(["m", "r0", "r1", "0", "1", "2", "a", "b", "-1.8", "0.8", "0.3", "8", "nan", "inf", "",
                         "in", "winner", "net", "out", "unknown", "x", "1e400", "é"])


@FUZZ
@given(st.lists(st.lists(FIELD, min_size=15, max_size=19), max_size=6), st.booleans())
def test_any_csv_rows_read_or_raise_the_stroke_table_error(rows, header):
    text = (HEADER if header else "") + "".join(",".join(row) + "\n" for row in rows)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "strokes.csv"
        path.write_text(text, encoding="utf-8")
        try:
            read_strokes(path)
        except StrokeTableError as exc:
            _one_sentence(exc)


@FUZZ
@given(st.binary(max_size=1500))
@example(b"\x00\r\x00")  # a lone carriage return before an unterminated last line
def test_any_bytes_read_or_raise_the_stroke_table_error(content):
    with tempfile.TemporaryDirectory() as folder:
        for name in ("strokes.csv", "strokes.parquet"):
            path = Path(folder) / name
            path.write_bytes(content)
            try:
                read_strokes(path)
            except StrokeTableError as exc:
                _one_sentence(exc)
