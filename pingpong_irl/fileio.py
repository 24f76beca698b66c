"""Safe output files: written to a temporary name and renamed, never over an input.

A failed run leaves no output behind, and an existing output is only replaced when the
caller asks for it (``force=True``, ``--force`` on the command line).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OutputError


def check_output_path(path: str | os.PathLike, *, force: bool = False,
                      inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Give the output path after checking it is neither an input nor (without force) taken."""
    out = Path(path)
    resolved = out.resolve()
    for given in inputs:
        if Path(given).resolve() == resolved:
            raise OutputError(f"{out}: the output path is also an input; choose another output path.")
    if out.is_dir():
        raise OutputError(f"{out}: the output path is a directory; expected a file name.")
    if out.exists() and not force:
        raise OutputError(f"{out}: the output exists; use --force (force=True) to replace it.")
    return out


@contextmanager
def atomic_output(path: str | os.PathLike, *, force: bool = False,
                  inputs: Iterable[str | os.PathLike] = ()) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it replaces ``path`` in one rename.

    On any error the temporary file is removed and ``path`` is left as it was.
    """
    out = check_output_path(path, force=force, inputs=inputs)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"{out}: nothing was written to the output.")
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_json(obj: Any, path: str | os.PathLike, *, force: bool = False,
               inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Write ``obj`` as indented JSON atomically and give the path written."""
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
    with atomic_output(path, force=force, inputs=inputs) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    return Path(path)


def to_jsonable(value: Any) -> Any:
    """Give ``value`` as plain JSON types: numpy values unwrapped, NaN and ±inf as null."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    raise TypeError(f"cannot write a {type(value).__name__} as JSON")
