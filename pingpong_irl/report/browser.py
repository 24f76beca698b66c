"""Rendering a report page in headless Chromium: its screenshot, its DOM and its console errors.

Used by the tests (the page must load with no console error and every image must
decode) and by ``analysis/paper_study.py`` (the screenshot in ``docs/``). Chromium is found
on the PATH (``chromium``, ``chromium-browser``, ``google-chrome``); without it
:func:`find_chromium` gives None and callers skip with that reason.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

NAMES = ("chromium", "chromium-browser", "google-chrome")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars")
CONSOLE = re.compile(r":[A-Z0-9]+:CONSOLE(?:\(\d+\)|:\d+)\] \"(.*)\".*")
"""A console message in Chromium's log (``--enable-logging=stderr``)."""


@dataclass(frozen=True)
class Rendered:
    """What Chromium made of a page: the DOM after load and the console messages it logged."""

    dom: str
    console: tuple[str, ...]


def find_chromium() -> str | None:
    """Give the path of a Chromium executable, or None."""
    for name in NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def render(page: str | os.PathLike, *, screenshot: str | os.PathLike | None = None, width: int = 1280,
           height: int = 4000, timeout_s: float = 120.0, chromium: str | None = None) -> Rendered:
    """Load ``page`` in headless Chromium; give its DOM and console messages (and write a PNG screenshot)."""
    binary = chromium or find_chromium()
    if binary is None:
        raise FileNotFoundError("chromium: not found on the PATH; install it (Debian: apt-get install chromium).")
    url = Path(page).resolve().as_uri()
    with tempfile.TemporaryDirectory(prefix="pingpong-irl-chromium-") as profile:
        common = [binary, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
                  f"--window-size={width},{height}"]
        dumped = subprocess.run([*common, "--dump-dom", url], capture_output=True, text=True, timeout=timeout_s,
                                check=True)
        logs = dumped.stderr
        if screenshot is not None:
            shot = subprocess.run([*common, f"--screenshot={Path(screenshot).resolve()}", url], capture_output=True,
                                  text=True, timeout=timeout_s, check=True)
            logs += shot.stderr
    console = tuple(m.group(0) for m in CONSOLE.finditer(logs))
    return Rendered(dumped.stdout, console)
