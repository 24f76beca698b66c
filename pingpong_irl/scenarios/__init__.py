"""The built-in scenarios: package data, byte-identical copies of the repository's ``simulator/*.toml``.

Installed with the package, so that the demo and ``pingpong-irl simulate NAME`` work from
a wheel; :func:`pingpong_irl.sim.builtin_scenario` parses one.
"""

from __future__ import annotations

from importlib import resources


def names() -> tuple[str, ...]:
    """Give the names of the built-in scenarios (their file names without ``.toml``), sorted."""
    return tuple(sorted(item.name[:-5] for item in resources.files(__name__).iterdir()
                        if item.name.endswith(".toml")))


def read_text(name: str) -> str:
    """Give the TOML text of the built-in scenario ``name`` (one of :func:`names`)."""
    return resources.files(__name__).joinpath(f"{name}.toml").read_text(encoding="utf-8")
