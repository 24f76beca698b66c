"""The stroke table: validation with one-sentence errors, and lossless Parquet/CSV round trips."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings

from pingpong_irl import read_metadata, read_strokes, validate_strokes, write_strokes
from pingpong_irl.errors import OutputError, StrokeTableError
from pingpong_irl.strokes import REQUIRED_COLUMNS, rally_codes
from pingpong_irl.testing import synthetic_strokes
from pingpong_irl.testing.strategies import stroke_tables

from conftest import make_strokes


def test_validation_gives_canonical_dtypes_and_column_order(hand_strokes):
    table = validate_strokes(hand_strokes.assign(my_note="x"))
    assert list(table.columns[:len(REQUIRED_COLUMNS)]) == list(REQUIRED_COLUMNS)
    assert table.columns[-1] == "my_note"  # unknown columns are kept, last
    assert table["stroke_index"].dtype == np.int64 and table["hit_x"].dtype == np.float64
    assert isinstance(table["outcome"].dtype, pd.CategoricalDtype)


@pytest.mark.parametrize("column, value, expected", [
    ("hit_x", "abc", r"column 'hit_x', row 1: expected a number, got 'abc'"),
    ("vz", np.inf, r"column 'vz', row 1: expected a finite number"),
    ("outcome", "let", r"column 'outcome', row 1: expected one of in, winner, net, out, unknown, got 'let'"),
    ("stroke_index", -1, r"column 'stroke_index', row 1: expected a non-negative integer"),
    ("bounce_x", 3.0, r"column 'bounce_x', row 1: expected a bounce on the table"),
    ("bounce_y", -1.2, r"column 'bounce_y', row 1: expected a bounce on the table"),
    ("hitter", None, r"column 'hitter', row 1: expected a non-empty identifier"),
    ("receiver", "a", r"column 'receiver', row 1: expected a player other than the hitter"),
    ("rally_winner", "zed", r"column 'rally_winner', row 1: expected the hitter or the receiver"),
    ("receiver_handedness", "ambi", r"column 'receiver_handedness', row 1: expected one of right, left"),
])
def test_a_bad_value_is_named_by_column_and_row(column, value, expected):
    frame = make_strokes([dict(rally_id="r0"), dict(rally_id="r1")], receiver_handedness="right")
    frame[column] = frame[column].astype(object)
    frame.loc[1, column] = value
    with pytest.raises(StrokeTableError, match=r"^my.csv: " + expected):
        validate_strokes(frame, "my.csv")


def test_a_missing_required_column_is_named():
    frame = make_strokes([{}]).drop(columns=["bounce_x"])
    with pytest.raises(StrokeTableError, match=r"missing required column 'bounce_x'"):
        validate_strokes(frame)


def test_duplicate_strokes_and_changing_winners_are_refused():
    with pytest.raises(StrokeTableError, match="got 0 again in rally 'r0'"):
        validate_strokes(make_strokes([{}, {}]))
    with pytest.raises(StrokeTableError, match="one winner per rally"):
        validate_strokes(make_strokes([dict(stroke_index=0), dict(stroke_index=1, hitter="b", receiver="a",
                                                                  rally_winner="b")]))


def test_missing_measurements_are_allowed_as_nan():
    table = validate_strokes(make_strokes([dict(t_hit=np.nan, vx=np.nan, bounce_x=np.nan)]))
    assert table[["t_hit", "vx", "bounce_x"]].isna().all(axis=None)


def test_identifiers_that_look_like_numbers_stay_text(tmp_path):
    frame = make_strokes([dict(match_id="007", rally_id="1", hitter="12", receiver="13", rally_winner="12")])
    path = tmp_path / "s.csv"
    frame.to_csv(path, index=False)
    table = read_strokes(path)
    assert table.loc[0, "match_id"] == "007" and table.loc[0, "hitter"] == "12"


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_round_trip_of_a_large_table_is_lossless(tmp_path, suffix):
    table = synthetic_strokes(3000, random_state=1).assign(extra_count=7, extra_text="note")
    table = validate_strokes(table)
    path = write_strokes(table, tmp_path / f"strokes{suffix}")
    pd.testing.assert_frame_equal(read_strokes(path), table)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(stroke_tables(max_strokes=8))
def test_round_trip_through_parquet_and_csv_gives_the_same_table(tmp_path, strokes):
    for suffix in (".parquet", ".csv"):
        path = write_strokes(strokes, tmp_path / f"t{suffix}", force=True)
        pd.testing.assert_frame_equal(read_strokes(path), strokes)


def test_parquet_metadata_is_kept(tmp_path, hand_strokes):
    path = write_strokes(hand_strokes, tmp_path / "s.parquet", metadata={"scenario": "x", "seed": 3})
    assert read_metadata(path) == {"scenario": "x", "seed": 3}


def test_writing_refuses_to_replace_without_force(tmp_path, hand_strokes):
    path = write_strokes(hand_strokes, tmp_path / "s.parquet")
    with pytest.raises(OutputError, match="exists"):
        write_strokes(hand_strokes, path)
    write_strokes(hand_strokes, path, force=True)


def test_an_invalid_table_leaves_no_file(tmp_path, hand_strokes):
    bad = hand_strokes.assign(outcome="maybe")
    with pytest.raises(StrokeTableError):
        write_strokes(bad, tmp_path / "s.parquet")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content, expected", [
    (b"", "is empty"),
    (b"\xff\xfe\x00garbage", "not UTF-8"),
    (b"a;b;c\n1;2;3\n", "the header is one field holding ';'; expected fields separated by ',', not ';'"),
])
def test_unreadable_files_get_one_sentence(tmp_path, content, expected):
    path = tmp_path / "bad.csv"
    path.write_bytes(content)
    with pytest.raises(StrokeTableError, match=expected):
        read_strokes(path)


def test_a_damaged_parquet_file_is_named(tmp_path):
    path = tmp_path / "bad.parquet"
    path.write_bytes(b"PAR1 not really")
    with pytest.raises(StrokeTableError, match=r"bad.parquet: cannot be read as Parquet"):
        read_strokes(path)


def test_a_failed_return_makes_the_ball_before_it_a_winner():
    from pingpong_irl import credit_forced_errors

    frame = pd.DataFrame({"match_id": "m", "rally_id": ["a", "a", "a", "b", "c", "c", "d", "d"],
                          "stroke_index": [0, 1, 2, 0, 1, 0, 0, 1],
                          "outcome": ["in", "in", "out", "net", "net", "in", "in", "winner"]})
    credited, count = credit_forced_errors(frame)
    # a: the return at index 2 failed, so index 1 won; b: a failed serve has nothing before it;
    # c: rows out of order are handled; d: a clean winner is left as it is.
    assert credited["outcome"].tolist() == ["in", "winner", "out", "net", "net", "winner", "in", "winner"]
    assert count == 2
    assert frame["outcome"].tolist()[1] == "in"  # the input is not changed


def test_rally_codes_tell_rallies_of_different_matches_apart_in_order_of_appearance():
    frame = pd.DataFrame({"match_id": ["m2", "m2", "m1", "m2", "m1"], "rally_id": ["r1", "r1", "r1", "r0", "r1"]})
    assert rally_codes(frame).tolist() == [0, 0, 1, 2, 1]
