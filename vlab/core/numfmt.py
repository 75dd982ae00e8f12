"""Numbers as people read them: a few significant digits, not a float's seventeen.

Reports, lessons and terminal lines print computed values through
:func:`fmt_num`; machine files (``summary.json``, ``findings.json``) keep full
precision.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SIG_DIGITS", "fmt_num"]

#: significant digits of a computed value in user-facing text
SIG_DIGITS = 4


def fmt_num(x: float, digits: int = SIG_DIGITS) -> str:
    """A number to ``digits`` significant digits, trailing zeros dropped.

    Positional between 1e-4 and 1e6 (``326.5``, ``12500``, ``0.0005``),
    exponent notation outside (``1.234e-05``); in the positional range the
    text equals ``f"{x:.4g}"`` below 1e4.

    Parameters
    ----------
    x : float
    digits : int

    Returns
    -------
    str
    """
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    if 1e-4 <= abs(x) < 1e6:
        return np.format_float_positional(x, precision=digits, unique=False, fractional=False,
                                          trim="-")
    return f"{x:.{digits}g}"
