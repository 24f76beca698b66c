"""The README's Python example runs as written and gives what it shows (a doctest)."""

import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _examples() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(r"```python\n(.*?)```", text, flags=re.S) if ">>>" in b]
    assert blocks, "the README shows no Python example with >>> prompts"
    return "\n".join(blocks)


def test_the_readme_python_example_runs_as_shown(monkeypatch):
    monkeypatch.chdir(ROOT)  # the example reads data/sample_strokes.csv from the repository's root
    if not (ROOT / "data" / "sample_strokes.csv").exists():
        pytest.skip("data/sample_strokes.csv is not in this tree (an installed package without the repository)")
    test = doctest.DocTestParser().get_doctest(_examples(), {}, "README.md", str(ROOT / "README.md"), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test, out=lambda s: pytest.fail("README example:\n" + s, pytrace=False))
    assert runner.tries >= 5 and runner.failures == 0
