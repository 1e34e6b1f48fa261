"""Checks of the values given to the public API, shared by every entry point.

One rule everywhere:

* a **number** is a Python ``int``/``float`` or a NumPy integer/floating scalar (any
  :class:`numbers.Real` but a bool); strings, ``None``, bools and arrays are refused with
  :class:`~planner.errors.InputTypeError` (also a ``TypeError``);
* numbers and array entries must be **finite** and of magnitude at most
  :data:`MAX_MAGNITUDE` (1e50), and a quantity that must be positive (a length, a
  stiffness, a tolerance) at least :data:`MIN_MAGNITUDE` (1e-50): so a product or quotient
  of up to six of them (the solvers scale loads by L³/EI, compliances by EI/L², ...) and
  every square of a coordinate difference stay well inside the float range (1e±308);
  refused with :class:`~planner.errors.InputError` (also a ``ValueError``);
* an array of **points** is (N, 2), with at least the points asked for, and consecutive
  points distinct (to 1e-12 of the largest coordinate, at least 1e-12).

Every message names the argument, the value given and what would be valid.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from planner.errors import InputError, InputTypeError
from planner.types import FloatArray

#: Largest magnitude of any number given to the API (coordinates, lengths, loads, ...).
MAX_MAGNITUDE = 1e50
#: Smallest value of a quantity that must be positive (length, stiffness, tolerance, ...).
MIN_MAGNITUDE = 1e-50
#: Two consecutive points closer than this times max(1, largest |coordinate|) coincide.
COINCIDENT = 1e-12


def show(value: Any, limit: int = 60) -> str:
    """``repr(value)`` for a message, cut to about ``limit`` characters."""
    try:
        text = repr(value)
    except ValueError:  # an integer with more digits than Python prints
        text = f"an integer of about {value.bit_length() * 0.30103:.0f} digits"
    return text if len(text) <= limit else text[: limit - 1] + "…"


def number(
    name: str,
    value: Any,
    *,
    positive: bool = False,
    low: float | None = None,
    high: float | None = None,
    magnitude: float = MAX_MAGNITUDE,
    kind: str = "number",
) -> float:
    """``value`` as a float: a finite real number (not a bool) with |value| ≤ ``magnitude``.

    ``positive``: also at least :data:`MIN_MAGNITUDE`. ``low``/``high``: inclusive bounds.
    ``kind`` names what the number is in the messages ("length", "tolerance", ...).
    """
    if type(value) is float:  # the common case, without the ABC check
        v = value
    elif isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"{name} must be a {kind} (a real number), got {show(value)}")
    else:
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
    if not math.isfinite(v) or (positive and not v > 0.0):
        raise InputError(f"{name} must be a finite {'positive ' if positive else ''}{kind}, got {v!r}")
    if abs(v) > magnitude:
        raise InputError(f"{name} = {v:g} is too large: its magnitude must be at most {magnitude:g}")
    if positive and v < MIN_MAGNITUDE:
        raise InputError(f"{name} = {v:g} is too small: it must be at least {MIN_MAGNITUDE:g}")
    if low is not None and v < low:
        raise InputError(f"{name} must be a finite {kind} >= {low:g}, got {v:g}")
    if high is not None and v > high:
        raise InputError(f"{name} must be a finite {kind} <= {high:g}, got {v:g}")
    return v


def integer(name: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int: an integer (Python or NumPy, not a bool) in [``low``, ``high``]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputTypeError(f"{name} must be an integer, got {show(value)}")
    v = int(value)
    if low is not None and v < low:
        raise InputError(f"{name} must be at least {low}, got {v}")
    if high is not None and v > high:
        raise InputError(f"{name} must be at most {high}, got {v}")
    return v


def array(
    name: str,
    value: Any,
    *,
    ndim: int | None = None,
    shape: tuple[int | None, ...] | None = None,
    positive: bool = False,
    allow: Literal["finite", "+inf", "any"] = "finite",
    magnitude: float = MAX_MAGNITUDE,
) -> FloatArray:
    """``value`` as a float array of real numbers (not bools, strings or objects), finite
    (``allow="+inf"``: +inf allowed too; ``"any"``: NaN and ±inf too) and of magnitude at
    most ``magnitude`` (its finite entries).

    ``ndim``/``shape`` (``None`` entries match any size) constrain the shape; ``positive``:
    every entry at least :data:`MIN_MAGNITUDE`.
    """
    try:
        raw = np.asarray(value)
    except (ValueError, TypeError):
        raise InputTypeError(f"{name} must be an array of numbers, got {show(value)}") from None
    if raw.dtype.kind not in "iuf":
        raise InputTypeError(f"{name} must be an array of numbers, got {show(value)}")
    arr = np.asarray(raw, dtype=float)
    if ndim is not None and arr.ndim != ndim:
        raise InputError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if shape is not None and (
        arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape))
    ):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InputError(f"{name} must have shape {want}, got {arr.shape}")
    if not arr.size:
        return arr
    peak, low = float(np.abs(arr).max()), float(arr.min())
    if peak <= magnitude and (low >= MIN_MAGNITUDE or not positive):  # finite and in range (NaN fails)
        return arr
    bad = np.isnan(arr) | (np.isneginf(arr) if allow == "+inf" else np.isinf(arr))
    if allow != "any" and bad.any():
        raise InputError(
            f"{name} must be finite, got {float(arr[bad].ravel()[0])!r} in {np.array2string(arr, threshold=8)}"
        )
    finite = arr[np.isfinite(arr)]
    if finite.size and float(np.max(np.abs(finite))) > magnitude:
        big = float(finite[np.argmax(np.abs(finite))])
        raise InputError(f"{name} has an entry {big:g}, too large: magnitudes must be at most {magnitude:g}")
    if positive and finite.size and not float(finite.min()) >= MIN_MAGNITUDE:
        raise InputError(f"{name} must be positive (at least {MIN_MAGNITUDE:g}), got {float(finite.min()):g}")
    return arr


def points(name: str, value: Any, *, min_points: int = 2, closed: bool = False) -> FloatArray:
    """An (N, 2) array of (x, y) points (see :func:`array`), N ≥ ``min_points``, consecutive
    points distinct (for ``closed`` contours the last and the first too)."""
    pts = array(name, value)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"{name} must be an (N, 2) array of (x, y) points, got shape {pts.shape}")
    if len(pts) < min_points:
        raise InputError(f"{name} needs at least {min_points} points, got {len(pts)}")
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    tiny = COINCIDENT * max(float(np.max(np.abs(pts))), 1.0)
    bad = np.flatnonzero(gaps <= tiny)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{name}: points {i} and {i + 1} coincide at ({pts[i, 0]:g}, {pts[i, 1]:g}); "
            "consecutive points must be distinct"
        )
    if closed and len(pts) > 2 and math.hypot(*(pts[0] - pts[-1])) <= tiny:
        raise InputError(
            f"{name}: the last point repeats the first at ({pts[0, 0]:g}, {pts[0, 1]:g}); "
            "for a closed curve give each point once"
        )
    return pts


def flag(name: str, value: Any) -> bool:
    """``value`` if it is a bool (Python or NumPy): not a number or a string that happens to be truthy."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputTypeError(f"{name} must be True or False, got {show(value)}")
    return bool(value)


def choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} must be one of {', '.join(map(repr, choices))}, got {show(value)}")
    return value
