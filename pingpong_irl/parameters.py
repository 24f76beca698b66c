"""Declarative parameter checks: each estimator states what its parameters accept, checked at the start of ``fit``.

A constraint table maps a parameter name to one rule:

* ``("int", low, high)`` / ``("float", low, high)``: a number within [low, high] (None: unbounded);
* ``("int or None", low, high)`` / ``("float or None", low, high)``: the same, or None;
* ``("choice", options)``: one of the options;
* ``("bool",)``: True or False;
* a callable ``check(value) -> str | None`` giving what was expected when the value is refused
  (:func:`positive`, :func:`positive_or_none` and :func:`float_dtype` are the shared ones).
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from .errors import FitError, ParameterError


def check_parameters(estimator, table: dict | None = None) -> None:
    """Raise :class:`ParameterError` naming the first parameter of ``estimator`` that breaks its constraint table."""
    table = getattr(estimator, "_parameter_constraints", {}) if table is None else table
    for name, rule in table.items():
        value = getattr(estimator, name)
        expected = _refusal(value, rule)
        if expected is not None:
            raise ParameterError(f"{type(estimator).__name__}: parameter {name!r} expected {expected}, "
                                 f"got {value!r}.")


def make_from(methods: dict[str, type], method: str, params: dict):
    """Give an unfitted ``methods[method](**params)``, refusing an unknown method or parameter by name."""
    if method not in methods:
        raise FitError(f"method: expected one of {', '.join(methods)}, got {method!r}.")
    cls = methods[method]
    unknown = sorted(set(params) - set(cls._get_param_names()))
    if unknown:
        raise FitError(f"{unknown[0]}: not a parameter of {cls.__name__}; expected one of "
                       f"{', '.join(cls._get_param_names())}.")
    return cls(**params)


def positive(value) -> str | None:
    """Refuse anything but a finite number above 0 (a scale, a concentration, a step)."""
    ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(float(value)) and value > 0
    return None if ok else "a finite number > 0"


def positive_or_none(value) -> str | None:
    """Refuse anything but None or a finite number above 0."""
    return None if value is None or positive(value) is None else "a finite number > 0 or None"


def float_dtype(value) -> str | None:
    """Refuse anything but a name or type of the float32 or float64 dtype."""
    try:
        ok = np.dtype(value) in (np.float32, np.float64)
    except TypeError:
        ok = False
    return None if ok else "'float32' or 'float64'"


def _refusal(value, rule) -> str | None:
    if callable(rule):
        return rule(value)
    kind = rule[0]
    if kind == "bool":
        return None if isinstance(value, bool) else "True or False"
    if kind == "choice":
        return None if value in rule[1] else "one of " + ", ".join(map(repr, rule[1]))
    optional = kind.endswith(" or None")
    if optional and value is None:
        return None
    low, high = rule[1], rule[2]
    number = kind.split()[0]
    bounds = _bounds(low, high)
    what = ("a whole number" if number == "int" else "a finite number") + bounds + (" or None" if optional else "")
    if isinstance(value, bool):
        return what
    if number == "int" and not isinstance(value, Integral):
        return what
    if number == "float" and (not isinstance(value, Real) or not math.isfinite(float(value))):
        return what
    if (low is not None and value < low) or (high is not None and value > high):
        return what
    return None


def _bounds(low, high) -> str:
    if low is not None and high is not None:
        return f" from {low} to {high}"
    if low is not None:
        return f" ≥ {low}"
    if high is not None:
        return f" ≤ {high}"
    return ""
