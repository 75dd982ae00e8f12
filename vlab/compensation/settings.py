"""The ``[compensation]`` settings every estimator shares: initial values and limits.

Section 5.2.3 of the reference bounds every adaptive estimate (the delay
between a minimum and a maximum, the amplitude factor likewise) and the
change of each update.  The fields below are the scenario keys
``compensation.<field>`` (default, unit, bounds and doc written once); each
estimator's parameters dataclass extends :class:`LimitParams`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlab.compensation import _params
from vlab.compensation.estimators import Limits
from vlab.core.errors import ScenarioError
from vlab.core.params import param

__all__ = ["InitialParams", "LimitParams", "initial_values", "limits"]


@dataclass(frozen=True)
class InitialParams:
    """Initial (or constant) delay and amplitude factor, scalar or one per actuator."""

    #: fields given as a number or one number per actuator (checked with ``n``)
    PER_ACTUATOR: ClassVar[frozenset[str]] = frozenset({"delay_ms", "amplitude_factor"})
    #: number fields that must hold a whole number (typed as numbers in the schema)
    WHOLE: ClassVar[frozenset[str]] = frozenset()

    delay_ms: float = param(0.0, unit="ms", lo=0.0, doc="initial (or constant) delay estimate")
    amplitude_factor: float = param(1.0, lo=0.0, lo_open=True,
                                    doc="initial (or constant) amplitude factor, actual / command")


@dataclass(frozen=True)
class LimitParams(InitialParams):
    """Limits of the estimates and of each update (section 5.2.3)."""

    delay_min_ms: float = param(0.0, unit="ms", lo=0.0, doc="lowest delay estimate")
    delay_max_ms: float = param(50.0, unit="ms", lo=0.0, doc="highest delay estimate")
    amplitude_min: float = param(0.5, lo=0.0, lo_open=True, doc="lowest amplitude factor")
    amplitude_max: float = param(2.0, lo=0.0, lo_open=True, doc="highest amplitude factor")
    max_delay_step_ms: float = param(1.0, unit="ms", lo=0.0,
                                     doc="largest delay change per update (per main step)")
    max_amplitude_step: float = param(0.01, lo=0.0,
                                      doc="largest amplitude-factor change per update")


def limits(p: LimitParams) -> Limits:
    """The :class:`Limits` of checked settings ``p`` (ms -> s).

    Raises
    ------
    ScenarioError
        ``compensation.delay_max_ms`` below the minimum, likewise the amplitude.
    """
    if p.delay_max_ms < p.delay_min_ms:
        raise ScenarioError(_params.key("delay_max_ms"), p.delay_max_ms,
                            f"must be >= delay_min_ms {p.delay_min_ms:g}")
    if p.amplitude_max < p.amplitude_min:
        raise ScenarioError(_params.key("amplitude_max"), p.amplitude_max,
                            f"must be >= amplitude_min {p.amplitude_min:g}")
    return Limits(
        delay_min_s=p.delay_min_ms * 1e-3,
        delay_max_s=p.delay_max_ms * 1e-3,
        amplitude_min=p.amplitude_min,
        amplitude_max=p.amplitude_max,
        max_delay_step_s=p.max_delay_step_ms * 1e-3,
        max_amplitude_step=p.max_amplitude_step,
    )


def initial_values(p: InitialParams, n: int, lim: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Initial delay (s) and amplitude factor per actuator, within ``lim``.

    Raises
    ------
    ScenarioError
        ``compensation.delay_ms`` / ``compensation.amplitude_factor`` not
        finite, below their bound or outside the limits.
    """
    delay_s = _params.per_actuator(p.delay_ms, n, "delay_ms", lo=0.0, lo_open=False) * 1e-3
    amp = _params.per_actuator(p.amplitude_factor, n, "amplitude_factor", lo=0.0, lo_open=True)
    if np.any(delay_s < lim.delay_min_s - 1e-15) or np.any(delay_s > lim.delay_max_s + 1e-15):
        raise ScenarioError(
            _params.key("delay_ms"), p.delay_ms,
            f"outside [delay_min_ms, delay_max_ms] = "
            f"[{lim.delay_min_s * 1e3:g}, {lim.delay_max_s * 1e3:g}]",
        )
    if np.any(amp < lim.amplitude_min) or np.any(amp > lim.amplitude_max):
        raise ScenarioError(
            _params.key("amplitude_factor"), p.amplitude_factor,
            f"outside [amplitude_min, amplitude_max] = [{lim.amplitude_min:g}, "
            f"{lim.amplitude_max:g}]",
        )
    return delay_s, amp
