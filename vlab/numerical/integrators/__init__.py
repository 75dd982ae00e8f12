"""Time integrators in RTS form (chapter 6 of the reference thesis) and their registry.

=====================  =========================================  ==============================
name                   scheme                                     reference
=====================  =========================================  ==============================
``newmark-explicit``   Newmark explicit                           Eq. (6.4)
``cdm``                central difference method                  Eq. (2.4)
``chang``              Chang 2002 unconditionally stable explicit Eq. (6.5)
``osm``                operator-splitting method                  Eq. (6.6)-(6.10), alpha = 0
``alpha-osm``          alpha-shifted OSM (default alpha = -0.1)   Eq. (6.6)-(6.10)
``caam``               CAAM, digital sub-step feedback            Eq. (6.11)-(6.19)
``alpha-method``       alpha-method, sub-step feedback (-0.3)     Eq. (6.20)-(6.21)
=====================  =========================================  ==============================

The default alpha values are those of the 10-DOF tests of section 6.6
(alpha-OSM -0.1, alpha-method -0.3).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.protocols import Integrator
from vlab.core.registry import Registry
from vlab.numerical.integrators.base import RTSIntegrator
from vlab.numerical.integrators.cdm import CentralDifference
from vlab.numerical.integrators.chang import ChangExplicit
from vlab.numerical.integrators.newmark_explicit import NewmarkExplicit
from vlab.numerical.integrators.osm import (
    AlphaOperatorSplitting,
    AlphaOSMParams,
    OperatorSplitting,
    OSMParams,
    check_alpha,
)
from vlab.numerical.integrators.substep_feedback import (
    AlphaMethodParams,
    AlphaMethodSubstep,
    CAAMParams,
    CAAMSubstep,
)
from vlab.numerical.model import StructuralModel

__all__ = [
    "INTEGRATORS",
    "AlphaMethodSubstep",
    "AlphaOperatorSplitting",
    "CAAMSubstep",
    "CentralDifference",
    "ChangExplicit",
    "NewmarkExplicit",
    "OperatorSplitting",
    "RTSIntegrator",
    "check_alpha",
    "make_integrator",
]

#: registry of the integrators by scenario name (``integrator = "..."``); the
#: scheme parameters are top-level scenario keys (``alpha``, ``eos_gain``)
INTEGRATORS = Registry("integrator", key="integrator", prefix="", protocol=Integrator)

for _cls, _params in (
    (NewmarkExplicit, None),
    (CentralDifference, None),
    (ChangExplicit, None),
    (OperatorSplitting, OSMParams),
    (AlphaOperatorSplitting, AlphaOSMParams),
    (CAAMSubstep, CAAMParams),
    (AlphaMethodSubstep, AlphaMethodParams),
):
    INTEGRATORS.register(_cls.name, _cls, params=_params)
del _cls, _params


def make_integrator(
    name: str,
    model: StructuralModel,
    main_step_s: float,
    *,
    substeps: int = 1,
    physical_stiffness_N_m: np.ndarray | None = None,
    physical_damping_N_s_m: np.ndarray | None = None,
    **params: object,
) -> RTSIntegrator:
    """Build a registered integrator by name.

    Parameters
    ----------
    name : str
        One of :data:`INTEGRATORS` (``"newmark-explicit"``, ``"cdm"``,
        ``"chang"``, ``"osm"``, ``"alpha-osm"``, ``"caam"``,
        ``"alpha-method"``).
    model : StructuralModel
        Numerical substructure.
    main_step_s : float
        Main step ``T`` (s).
    substeps : int
        Sub-steps per main step ``p`` (used by ``caam`` and ``alpha-method``).
    physical_stiffness_N_m, physical_damping_N_s_m : array_like, optional
        Predetermined ``K_phys`` (N/m) and ``C_phys`` (N s/m) of the physical
        substructure at the interface (n_if x n_if, positive); used by
        ``chang`` (in ``beta1``, ``beta2``), ``osm`` and ``alpha-osm``.
    **params
        Scheme parameters, the fields of the entry's parameters dataclass:
        ``alpha`` (``alpha-osm``, ``alpha-method``; in ``[-1/3, 0]``;
        ``osm``/``caam`` accept only 0) and ``eos_gain`` (``caam``,
        ``alpha-method``; Eq. 6.18 gain, default 1).

    Returns
    -------
    RTSIntegrator
        The integrator, not yet started (call ``start()``).

    Raises
    ------
    ScenarioError
        ``"integrator"`` for an unknown name, ``"integrator.<param>"`` for
        a parameter the scheme does not take, ``"integrator.alpha"`` for
        alpha outside ``[-1/3, 0]``.
    ParameterError
        ``main_step_s`` / ``substeps`` not valid (the scenario layer renames
        them to ``main_step_ms``).
    """
    entry = INTEGRATORS.entry(name)
    accepted = [f.name for f in fields(entry.params)] if entry.params is not None else []
    for key, value in params.items():
        if key not in accepted:
            what = ", ".join(accepted) if accepted else "none"
            raise ScenarioError(
                f"integrator.{key}", value, f"not a parameter of {name} (accepted: {what})"
            )
    if "alpha" in params:
        check_alpha(params["alpha"])
    return entry.factory(
        model,
        main_step_s,
        substeps=substeps,
        physical_stiffness_N_m=physical_stiffness_N_m,
        physical_damping_N_s_m=physical_damping_N_s_m,
        **params,
    )
