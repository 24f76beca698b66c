"""The bad-input corpus (tests/bad_inputs/cases.json): every command, every case, one exact sentence, exit 1.

Each case gives the exact error the command must print. Every stroke-table case runs
through every command that reads a stroke table. The command must exit 1 with one line on
stderr (``pingpong-irl: error: <sentence>``), no traceback, and write nothing.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pingpong_irl.cli import main

CORPUS = Path(__file__).parent / "bad_inputs"
SPEC = json.loads((CORPUS / "cases.json").read_text(encoding="utf-8"))
STROKE_CASES = [(command, case) for command in SPEC["stroke_table_commands"] for case in SPEC["stroke_tables"]]


def _fill(text: str, case: dict, out: Path) -> str:
    return text.replace("{input}", str(CORPUS / case["input"])).replace("{out}", str(out)).replace(
        "{dir}", str(CORPUS))


def _check(argv: list[str], expected: str, out: Path, capsys) -> None:
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.err == f"pingpong-irl: error: {expected}\n"
    assert "Traceback" not in captured.err + captured.out
    assert not any(out.iterdir()), f"written: {sorted(p.name for p in out.iterdir())}"


@pytest.mark.parametrize(("command", "case"), STROKE_CASES, ids=[f"{c}-{k['input']}" for c, k in STROKE_CASES])
def test_every_stroke_table_command_refuses_every_bad_table(tmp_path, capsys, command, case):
    argv = [_fill(a, case, tmp_path) for a in SPEC["stroke_table_commands"][command]] + ["--quiet"]
    _check(argv, _fill(case["error"], case, tmp_path), tmp_path, capsys)


@pytest.mark.parametrize("case", SPEC["cases"], ids=[c["name"] for c in SPEC["cases"]])
def test_each_command_case_gives_its_exact_error(tmp_path, capsys, case):
    argv = [_fill(a, case, tmp_path) for a in case["command"]]
    _check(argv, _fill(case["error"], case, tmp_path), tmp_path, capsys)


def test_the_corpus_covers_every_command_and_every_input_file():
    from pingpong_irl.cli import COMMANDS

    covered = set(SPEC["stroke_table_commands"]) | {c["command"][0] for c in SPEC["cases"]}
    assert covered == set(COMMANDS)
    used = {c["input"] for c in SPEC["stroke_tables"] + SPEC["cases"]}
    assert used == {p.name for p in CORPUS.iterdir() if p.name not in ("cases.json", "README.md")}


def test_in_a_separate_process_the_error_is_one_line_without_traceback(tmp_path):
    case = SPEC["stroke_tables"][0]
    argv = [_fill(a, case, tmp_path) for a in SPEC["stroke_table_commands"]["features"]]
    result = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", *argv], capture_output=True, text=True)
    assert result.returncode == 1 and result.stderr == f"pingpong-irl: error: {_fill(case['error'], case, tmp_path)}\n"
    assert not any(tmp_path.iterdir())
