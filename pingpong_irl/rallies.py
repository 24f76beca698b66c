"""Rally rules on a stroke table: a failed return credits the ball before it as the winner.

Loaders and the simulator apply the same rule, so ``won`` and ``lost`` mean the same
whichever source a table comes from (docs/design.md §3).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .strokes import rally_codes


def credit_forced_errors(frame: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """Mark as ``winner`` the stroke before a failed return, and give how many were marked.

    A receiver who gets to the ball but puts it into the net or out failed to return a
    good ball: its stroke is ``net``/``out`` (``lost``) and the stroke it failed to return
    won the rally (``won``). Only a rally's last stroke, when it failed, and the stroke
    just before it by the other player are concerned. Rows keep their order.
    """
    frame = frame.copy()
    key = rally_codes(frame)
    index = frame["stroke_index"].to_numpy(dtype=np.int64)
    order = np.lexsort((index, key))
    key_s, index_s = key[order], index[order]
    outcome = frame["outcome"].astype(str).to_numpy()[order]
    last = np.append(key_s[1:] != key_s[:-1], True)
    failed_last = last & np.isin(outcome, ("net", "out"))
    before = np.flatnonzero(failed_last[1:])
    ok = ((key_s[before] == key_s[before + 1]) & (index_s[before] == index_s[before + 1] - 1)
          & (outcome[before] == "in"))
    rows = order[before[ok]]
    values = frame["outcome"].astype(object).to_numpy(copy=True)
    values[rows] = "winner"
    frame["outcome"] = values
    return frame, int(rows.size)
