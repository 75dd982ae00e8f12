"""Registries of the delay / amplitude estimators and the outer loops (section 5.2.3-5.2.4).

Both are chosen by ``compensation.estimator``: the estimators of
:mod:`vlab.compensation.estimators` (:data:`ESTIMATORS`, protocol
:class:`~vlab.core.protocols.Estimator`) and the outer-loop controllers
(:data:`OUTER_LOOPS`, protocol :class:`~vlab.core.protocols.OuterLoop`:
MCSmd, :mod:`vlab.compensation.mcsmd`).  Each entry's parameters dataclass
names its ``compensation.<field>`` keys (default, unit, bounds, doc); bad
input raises :class:`~vlab.core.errors.ScenarioError` naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from vlab.compensation import _params
from vlab.compensation import ats as _ats  # noqa: F401 -- registers ats
from vlab.compensation import feedforward as _feedforward  # noqa: F401 -- registers ff-pi
from vlab.compensation.estimators import (
    ConstantEstimator,
    DarbyEstimator,
    ModifiedDarbyEstimator,
    PreRecordedEstimator,
    ZeroCrossingEstimator,
)
from vlab.compensation.mcsmd import OUTER_LOOPS
from vlab.compensation.settings import LimitParams, initial_values, limits
from vlab.core.errors import ScenarioError
from vlab.core.params import param
from vlab.core.protocols import Estimator
from vlab.core.registry import Registry

__all__ = [
    "ESTIMATORS",
    "OUTER_LOOPS",
    "DarbyParams",
    "ModifiedDarbyParams",
    "PreRecordedParams",
    "ZeroCrossingParams",
    "make_estimator",
    "make_outer_loop",
]

#: ``compensation.estimator`` name -> estimator entry; factory ``(table, n, T, d0, record)``
ESTIMATORS = Registry("estimator", key="compensation.estimator", prefix="compensation.",
                      protocol=Estimator)


@dataclass(frozen=True)
class _DarbyCommon(LimitParams):
    """Amplitude settings of both Darby schemes (Eq. 5.7-5.9)."""

    WHOLE: ClassVar[frozenset[str]] = frozenset({"amplitude_sides"})

    darby_cv_s_per_m: float = param(20.0, unit="s/m", lo=0.0, lo_open=True,
                                    doc="velocity gain of the delay update")
    amplitude_gain: float = param(0.5, lo=0.0, hi=1.0, doc="gain of the amplitude update")
    amplitude_threshold_mm: float = param(0.5, unit="mm", lo=0.0,
                                          doc="smallest peak that updates the amplitude")
    amplitude_sides: float = param(1, lo=1, hi=2,
                                   doc="peaks used per cycle (whole number 1 or 2)")


@dataclass(frozen=True)
class DarbyParams(_DarbyCommon):
    """Parameters of ``darby`` (Eq. 5.7)."""

    darby_cp_s_per_m: float = param(0.5, unit="s/m", lo=0.0, lo_open=True,
                                    doc="position gain of the delay update")


@dataclass(frozen=True)
class ModifiedDarbyParams(_DarbyCommon):
    """Parameters of ``modified-darby`` (Eq. 5.8/5.9)."""

    darby_gain: float = param(0.5, lo=0.0, hi=1.0, lo_open=True,
                              doc="share of the measured delay error applied per update")


@dataclass(frozen=True)
class ZeroCrossingParams(LimitParams):
    """Parameters of ``zero-crossing`` (section 5.2.3): updates once per crossing."""

    max_delay_step_ms: float = param(5.0, unit="ms", lo=0.0,
                                     doc="largest delay change per update (per crossing)")
    max_amplitude_step: float = param(0.05, lo=0.0,
                                      doc="largest amplitude-factor change per crossing")
    zc_threshold_mm: float = param(0.0, unit="mm", doc="crossing level about d0")
    zc_hysteresis_mm: float = param(0.05, unit="mm", lo=0.0, doc="crossing hysteresis")
    zc_gain: float = param(1.0, lo=0.0, hi=1.0, lo_open=True,
                           doc="share of the measured delay applied per crossing")
    zc_max_delay_ms: float = param(100.0, unit="ms", lo=0.0, lo_open=True,
                                   doc="longest time a crossing is waited for")


@dataclass(frozen=True)
class PreRecordedParams(LimitParams):
    """Parameters of ``pre-recorded`` (section 5.2.3): a previous run's estimates."""

    record: str | None = param(None, doc="pre-recorded history: an .npz (time_s, delay_s, "
                                         "amplitude_factor), or a completed run folder")
    record_cutoff_hz: float = param(5.0, unit="Hz", lo=0.0, lo_open=True,
                                    doc="cut-off of the zero-phase smoothing filter")
    record_poles: int = param(4, lo=1, hi=10, doc="poles of the smoothing filter")


def _start(table: Mapping[str, object], cls: type, n: int):
    """Checked settings, limits and initial values ``(p, lim, delay_s, amp)``."""
    p = _params.read(table, cls)
    lim = limits(p)
    delay_s, amp = initial_values(p, n, lim)
    return p, lim, delay_s, amp


def _darby_kw(p: _DarbyCommon, d0) -> dict:
    return {
        "cv_s_per_m": p.darby_cv_s_per_m,
        "amplitude_gain": p.amplitude_gain,
        "amplitude_threshold_m": p.amplitude_threshold_mm * 1e-3,
        "amplitude_sides": p.amplitude_sides,
        "d0": d0,
    }


@ESTIMATORS.register("constant", params=LimitParams, doc="constant delay and amplitude")
def _constant(table, n, main_step_s, d0, record):
    _, lim, delay_s, amp = _start(table, LimitParams, n)
    return ConstantEstimator(n, delay_s, amp, lim)


@ESTIMATORS.register("darby", params=DarbyParams, doc="Darby et al. adaptive delay, Eq. (5.7)")
def _darby(table, n, main_step_s, d0, record):
    p, lim, delay_s, amp = _start(table, DarbyParams, n)
    return DarbyEstimator(main_step_s, n, delay_s, amp, cp_s_per_m=p.darby_cp_s_per_m,
                          limits=lim, **_darby_kw(p, d0))


@ESTIMATORS.register("modified-darby", params=ModifiedDarbyParams,
                     doc="modified Darby delay update, Eq. (5.8)/(5.9)")
def _modified_darby(table, n, main_step_s, d0, record):
    p, lim, delay_s, amp = _start(table, ModifiedDarbyParams, n)
    return ModifiedDarbyEstimator(main_step_s, n, delay_s, amp, gain=p.darby_gain, limits=lim,
                                  **_darby_kw(p, d0))


@ESTIMATORS.register("zero-crossing", params=ZeroCrossingParams,
                     doc="delay from the zero crossings, section 5.2.3")
def _zero_crossing(table, n, main_step_s, d0, record):
    p, lim, delay_s, amp = _start(table, ZeroCrossingParams, n)
    return ZeroCrossingEstimator(
        n, delay_s, amp,
        threshold_m=d0 + p.zc_threshold_mm * 1e-3,
        hysteresis_m=p.zc_hysteresis_mm * 1e-3,
        gain=p.zc_gain,
        max_delay_s=p.zc_max_delay_ms * 1e-3,
        limits=lim,
    )


@ESTIMATORS.register("pre-recorded", params=PreRecordedParams,
                     doc="estimates replayed from a previous run, section 5.2.3")
def _pre_recorded(table, n, main_step_s, d0, record):
    p, lim, _, _ = _start(table, PreRecordedParams, n)
    kw = {"cutoff_hz": p.record_cutoff_hz, "poles": p.record_poles, "limits": lim}
    if record is not None:
        try:
            arrays = record["time_s"], record["delay_s"], record["amplitude_factor"]
        except (KeyError, TypeError):
            raise ScenarioError(
                _params.key("record"), type(record).__name__,
                "needs time_s, delay_s, amplitude_factor",
            ) from None
        return PreRecordedEstimator(n, *arrays, **kw)
    path = p.record
    if not isinstance(path, str) or not path:
        raise ScenarioError(
            _params.key("record"), path, "pre-recorded needs the path of an .npz record"
        )
    return PreRecordedEstimator.from_file(path, n, **kw)


def _prepare(name, params, n_actuators, d0):
    if name not in ESTIMATORS and name not in OUTER_LOOPS:
        raise ScenarioError("compensation.estimator", name,
                            f"unknown estimator; choose one of {[*ESTIMATORS, *OUTER_LOOPS]}")
    params = {} if params is None else dict(params)
    _params.check_table(params)
    n = int(n_actuators)
    d0 = np.zeros(n) if d0 is None else np.broadcast_to(np.asarray(d0, float), (n,)).copy()
    return params, n, d0


def make_estimator(
    name: str,
    params: Mapping[str, object] | None,
    n_actuators: int,
    main_step_s: float,
    *,
    d0=None,
    record: Mapping[str, np.ndarray] | None = None,
) -> Any:
    """Build the estimator (or outer loop) called ``name`` (``compensation.estimator``).

    Parameters
    ----------
    name : str
        One of :data:`ESTIMATORS` or :data:`OUTER_LOOPS` (``mcsmd``, built
        by :func:`make_outer_loop`).
    params : mapping or None
        The ``[compensation]`` table: ``delay_ms`` and ``amplitude_factor``
        (initial or constant values, scalar or one per actuator), the limits
        of :class:`~vlab.compensation.settings.LimitParams` and each scheme's
        own keys (its parameters dataclass; see ``docs/compensation.md``).
    n_actuators : int
        Number of actuators (interface DOFs).
    main_step_s : float
        Main step T (s); the Darby schemes are updated at this rate.
    d0 : ndarray, optional
        Initial displacement (m): zero of the Darby and zero-crossing schemes.
    record : mapping, optional
        ``time_s``, ``delay_s``, ``amplitude_factor`` arrays for
        ``pre-recorded`` (instead of the ``record`` file key).

    Raises
    ------
    ScenarioError
        ``compensation.<key>`` for an unknown name or a bad value.
    """
    if name in OUTER_LOOPS:
        return make_outer_loop(name, params, n_actuators, main_step_s, d0=d0)
    table, n, d0 = _prepare(name, params, n_actuators, d0)
    return ESTIMATORS[name].factory(table, n, main_step_s, d0, record)


def make_outer_loop(name: str, params: Mapping[str, object] | None, n_actuators: int,
                    main_step_s: float, *, d0=None) -> Any:
    """Build the outer loop called ``name`` (:data:`OUTER_LOOPS`, section 5.2.4).

    Parameters and errors as :func:`make_estimator`.
    """
    table, n, d0 = _prepare(name, params, n_actuators, d0)
    if name not in OUTER_LOOPS:
        raise ScenarioError("compensation.estimator", name,
                            f"not an outer loop; choose one of {list(OUTER_LOOPS)}")
    return OUTER_LOOPS[name].factory(table, n, main_step_s, d0)
