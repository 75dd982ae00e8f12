"""Analytical stability margins of a scenario's linearised loop.

(Interface first; the implementation follows in this module.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

__all__ = ["AnalyticalEdge", "analytical_edge"]


@dataclass(frozen=True)
class AnalyticalEdge:
    """The predicted stability edge of one scenario key.

    Attributes
    ----------
    critical : float or None
        Value of the key (in the key's own unit) at which the spectral
        radius of the linear loop crosses 1; ``None`` when there is no
        edge in the range or the loop cannot be linearised.
    stable_side : str or None
        ``"below"`` or ``"above"``: the side of ``critical`` that is stable.
    frequency_hz : float or None
        Frequency of the mode that goes unstable at the edge.
    rho_lo, rho_hi : float or None
        Spectral radius at the two ends of the range.
    reason : str or None
        Why ``critical`` is ``None``.
    """

    critical: float | None
    stable_side: str | None = None
    frequency_hz: float | None = None
    rho_lo: float | None = None
    rho_hi: float | None = None
    reason: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return asdict(self)


def analytical_edge(scenario: str, key: str, lo: float, hi: float, *,
                    overrides: Sequence[str] = (), tol: float | None = None) -> AnalyticalEdge:
    """Predicted edge of ``key`` in ``[lo, hi]`` for ``scenario`` (with ``--set`` overrides)."""
    raise NotImplementedError("analytical margins: implementation in progress")
