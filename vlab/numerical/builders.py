"""Builders of lumped-mass numerical substructures.

* :func:`chain` -- masses in series with springs and dampers, the layout of
  the Oxford rig (Figure 3.4) and of the emulated systems of chapters 5-6;
* :func:`three_mass_rig` -- the 3-mass, 4-spring system of Figure 3.6;
* :func:`emulated_mdof` -- the emulated system of Figure 6.5 / Table 6.2
  (10 numerical DOFs) and its 50-DOF variant (section 6.8.1), with its split
  into numerical and physical substructures;
* :func:`shear_building` -- a shear building with optional tension-only
  cross braces per storey (section 7.2.2) and modal damping targets.

Conventions: DOF ``i`` is mass ``i`` in the order given; a spring between
DOFs ``i`` and ``i+1`` deforms by ``d_i - d_{i+1}``; ends are ``"fixed"``
(spring to a fixed support), ``"free"`` (no end spring) or ``"moving"``
(spring-damper to a support with prescribed motion, a
:class:`~vlab.numerical.model.MovingSupport`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vlab.core.errors import ModelError, ParameterError, ScenarioError
from vlab.core.params import param
from vlab.core.registry import Registry
from vlab.numerical.elements import BilinearHysteretic, TensionOnlyBrace, _param
from vlab.numerical.model import ElementSet, MovingSupport, StructuralModel

__all__ = [
    "MODELS",
    "ChainParams",
    "EmulatedMDOF",
    "EmulatedMdofParams",
    "MatricesParams",
    "PhysicalChain",
    "chain",
    "emulated_mdof",
    "shear_building",
    "stiffness_proportional_damping",
    "three_mass_rig",
]

_ENDS = ("fixed", "free", "moving")


def _masses(key: str, masses: float | Sequence[float]) -> np.ndarray:
    if np.ndim(masses) > 1:  # [[45.0]]: a matrix is not a list of lumped masses
        raise ModelError(key, masses, "must be a flat list of masses (kg), one per DOF")
    m = np.atleast_1d(np.asarray(masses, dtype=float)).reshape(-1)
    if m.size == 0:
        raise ModelError(key, [], "needs at least one mass")
    bad = ~np.isfinite(m) | (m <= 0)
    if np.any(bad):
        raise ModelError(key, float(m[np.argmax(bad)]), "mass must be > 0 kg")
    return m


def _optional_per_spring(key: str, value: object, n: int) -> np.ndarray:
    """Per-spring optional value: None/NaN entries mean 'not given' (NaN)."""
    if value is None:
        return np.full(n, np.nan)
    if np.ndim(value) == 0:
        return np.full(n, float(value))
    vals = [np.nan if v is None else v for v in value]  # type: ignore[union-attr]
    try:
        arr = np.asarray(vals, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(key, value, "must be numbers or None") from None
    if arr.size != n:
        raise ModelError(key, arr.tolist(), f"needs 1 or {n} values (one per spring)")
    return arr


def _add_spring(K: np.ndarray, i: int, j: int, k: float) -> None:
    """Assemble a spring (or dashpot) ``k`` between DOFs ``i`` and ``j`` (-1: support)."""
    K[i, i] += k
    if j >= 0:
        K[j, j] += k
        K[i, j] -= k
        K[j, i] -= k


def chain(
    masses_kg: Sequence[float],
    spring_rates_N_m: Sequence[float],
    *,
    left: str = "fixed",
    right: str = "fixed",
    relative_damping_N_s_m: float | Sequence[float] = 0.0,
    absolute_damping_N_s_m: float | Sequence[float] = 0.0,
    yield_force_N: float | Sequence[float | None] | None = None,
    hardening_ratio: float | Sequence[float] = 0.0,
    interface_dofs: Sequence[int] = (),
    support_names: tuple[str, str] = ("left", "right"),
    dof_names: Sequence[str] | None = None,
    name: str = "chain",
) -> StructuralModel:
    """Masses in series linked by spring-dampers (Figure 3.4, Figure 6.5).

    Springs are listed left to right: the left end spring (unless
    ``left="free"``), the ``n - 1`` springs between consecutive masses, the
    right end spring (unless ``right="free"``).  With ``left="free"`` spring
    ``i`` is therefore the one on the right of mass ``i`` -- the numbering of
    Table 6.2.

    Parameters
    ----------
    masses_kg : sequence of float
        Lumped masses ``> 0`` (kg), DOF order.
    spring_rates_N_m : sequence of float
        Spring rates ``>= 0`` (N/m); for a bi-linear spring, its elastic
        stiffness ``k_ela``.
    left, right : {"fixed", "free", "moving"}
        End conditions.  A moving end becomes a
        :class:`~vlab.numerical.model.MovingSupport` named
        ``support_names[0]`` / ``support_names[1]``.
    relative_damping_N_s_m : float or sequence of float
        Dashpot ``>= 0`` (N s/m) in parallel with each spring.
    absolute_damping_N_s_m : float or sequence of float
        Dashpot ``>= 0`` (N s/m) from each mass to the inertial frame (the
        linearised bearing friction of Table 6.2).
    yield_force_N : float, sequence of (float or None), or None
        Yield load ``F_y > 0`` (N) per spring; a spring with a value becomes a
        :class:`~vlab.numerical.elements.BilinearHysteretic` element (section
        6.4) instead of a linear ``K_lin`` entry.  ``None``/NaN: linear.
    hardening_ratio : float or sequence of float
        Strain-hardening ratio ``delta`` in ``[0, 1)`` of the bi-linear springs.
    interface_dofs : sequence of int
        DOFs shared with a physical substructure.
    support_names : (str, str)
        Names of the left and right moving supports.
    dof_names : sequence of str, optional
        DOF names (default ``"m1"``, ``"m2"``, ...).
    name : str
        Model name.

    Returns
    -------
    StructuralModel

    Raises
    ------
    ModelError
        On non-positive masses, negative spring rates or dampers, a wrong
        number of springs, an unknown end type, or a bi-linear spring at a
        moving end (moving supports are linear).
    """
    m = _masses("masses_kg", masses_kg)
    n = m.size
    for key, end in (("left", left), ("right", right)):
        if end not in _ENDS:
            raise ModelError(key, end, f"must be one of {_ENDS}")
    # spring list: (node_i, node_j, side) with node_j = -1 for a support
    ends = {0: left, 1: right}
    links: list[tuple[int, int, int | None]] = []
    if left != "free":
        links.append((0, -1, 0))
    links += [(i, i + 1, None) for i in range(n - 1)]
    if right != "free":
        links.append((n - 1, -1, 1))
    ns = len(links)
    k = np.atleast_1d(np.asarray(spring_rates_N_m, dtype=float)).reshape(-1)
    if k.size != ns:
        raise ModelError("spring_rates_N_m", k.tolist(),
                         f"needs {ns} springs for {n} masses with ends {left}/{right}")
    k = _param("spring_rates_N_m", k, ns)
    c_rel = _param("relative_damping_N_s_m", relative_damping_N_s_m, ns)
    c_abs = _param("absolute_damping_N_s_m", absolute_damping_N_s_m, n)
    fy = _optional_per_spring("yield_force_N", yield_force_N, ns)
    nonlin = np.isfinite(fy)
    delta = _param("hardening_ratio", hardening_ratio, ns, high=1.0, high_inclusive=False)

    K = np.zeros((n, n))
    C = np.diag(c_abs)
    supports: list[MovingSupport] = []
    bi, bj = [], []
    for s, (i, j, side) in enumerate(links):
        _add_spring(C, i, j, c_rel[s])
        if side is not None and ends[side] == "moving":
            if nonlin[s]:
                raise ModelError("yield_force_N", float(fy[s]),
                                 f"spring {s + 1} ends at a moving support, which must be linear")
            supports.append(MovingSupport(support_names[side], i, float(k[s]), float(c_rel[s])))
        if nonlin[s]:
            bi.append(i)
            bj.append(j)
        else:
            _add_spring(K, i, j, k[s])
    elements: list[ElementSet] = []
    if bi:
        elements.append(BilinearHysteretic(bi, bj, k[nonlin], fy[nonlin], delta[nonlin]))
    names = dof_names if dof_names is not None else [f"m{i + 1}" for i in range(n)]
    return StructuralModel(m, C, K, elements=elements, interface_dofs=interface_dofs,
                           dof_names=names, moving_supports=supports, name=name)


def three_mass_rig(
    mass_kg: float = 35.0, stiffness_N_m: float = 73e3, damping_N_s_m: float = 0.0
) -> StructuralModel:
    """Three masses and four springs in series between fixed supports (Figure 3.6).

    The design model of the Oxford rig (section 3.2.3.1): three 35 kg empty
    carriages, four 73 kN/m springs, undamped; natural frequencies 5.6, 10.3
    and 13.4 Hz.

    Parameters
    ----------
    mass_kg : float
        Each mass (kg).
    stiffness_N_m : float
        Each spring rate (N/m).
    damping_N_s_m : float
        Relative damping per spring (N s/m), 0 in the thesis model.

    Returns
    -------
    StructuralModel
    """
    return chain([mass_kg] * 3, [stiffness_N_m] * 4, left="fixed", right="fixed",
                 relative_damping_N_s_m=damping_N_s_m, name="three_mass_rig")


@dataclass(frozen=True)
class PhysicalChain:
    """Physical substructure of the emulated chain (Figure 6.5), as plain numbers.

    Interface (numerical mass ``n``) -- spring ``k_interface`` with dashpot
    ``c_interface`` -- mass ``mass_kg`` (absolute dashpot ``c_absolute``) --
    spring ``k_base`` with dashpot ``c_base`` -- moving base (actuator).

    Attributes
    ----------
    mass_kg : float
        Physical mass (kg), 151 kg in Table 6.2.
    k_interface_N_m, k_base_N_m : float
        Spring rates (N/m), 290 and 317 N/mm in Table 6.2.
    c_interface_N_s_m, c_base_N_s_m : float
        Relative damping of those springs (N s/m).
    c_absolute_N_s_m : float
        Absolute damping of the physical mass (N s/m).
    """

    mass_kg: float
    k_interface_N_m: float
    k_base_N_m: float
    c_interface_N_s_m: float
    c_base_N_s_m: float
    c_absolute_N_s_m: float

    @property
    def static_stiffness_N_m(self) -> float:
        """Static stiffness (N/m) seen at the interface with the base held: springs in series."""
        ki, kb = self.k_interface_N_m, self.k_base_N_m
        return ki * kb / (ki + kb)


@dataclass(frozen=True)
class EmulatedMDOF:
    """The emulated chain of Figure 6.5 and its substructuring.

    Attributes
    ----------
    whole : StructuralModel
        Whole emulated system (numerical masses, physical mass, base as a
        ``MovingSupport`` named ``"base"``), for reference simulations.
    numerical : StructuralModel
        Numerical substructure: masses ``1..n`` with the ``n - 1`` springs
        between them, free at both ends, interface DOF ``n - 1`` (mass ``n``).
    physical : PhysicalChain
        Physical substructure parameters for the plant.
    interface_dof : int
        Index of the interface DOF (mass ``n``) in both models.
    """

    whole: StructuralModel
    numerical: StructuralModel
    physical: PhysicalChain
    interface_dof: int


def emulated_mdof(
    n_numerical: int = 10,
    top_mass_kg: float = 150.0,
    *,
    mass_kg: float = 150.0,
    spring_N_m: float = 250e3,
    yield_force_N: float | None = 2e3,
    hardening_ratio: float = 0.5,
    physical_mass_kg: float = 151.0,
    k_interface_N_m: float = 290e3,
    k_base_N_m: float = 317e3,
    relative_damping_N_s_m: float = 10.0,
    absolute_damping_N_s_m: float = 180.0,
) -> EmulatedMDOF:
    """Emulated system of Figure 6.5 / Table 6.2 and its split into substructures.

    Mass 1 (``top_mass_kg``) is the free top; masses ``1..n`` are linked by
    ``n - 1`` bi-linear springs (250 N/mm, ``F_y`` = 2 kN, ``delta`` = 0.5);
    mass ``n`` is the numerical interface; the physical part is the 290 N/mm
    spring, the 151 kg mass and the 317 N/mm spring to the moving base.
    Every spring has 10 N s/m relative damping, every mass 180 N s/m absolute
    damping.  With the defaults (section 6.6) the linear system has natural
    frequencies 0.9 ... 13.0 Hz and modal damping 10.5 ... 0.9 %; with
    ``n_numerical=50, top_mass_kg=10`` it is the 50-DOF system of section
    6.8.1 (Table 6.5: 0.2, 0.6, ... 3.8 Hz; highest about 26 Hz).

    Parameters
    ----------
    n_numerical : int
        Number of numerical masses ``n >= 1``.
    top_mass_kg : float
        Mass 1 (kg): 150 for the 10-DOF tests, 10 for the 50-DOF tests.
    mass_kg : float
        Masses ``2..n`` (kg).
    spring_N_m : float
        Elastic stiffness of the numerical springs (N/m).
    yield_force_N : float or None
        Yield load (N) of the numerical springs; None makes them linear.
    hardening_ratio : float
        Strain-hardening ratio of the numerical springs.
    physical_mass_kg, k_interface_N_m, k_base_N_m : float
        Physical mass (kg) and springs (N/m).
    relative_damping_N_s_m, absolute_damping_N_s_m : float
        Per-spring and per-mass damping (N s/m).

    Returns
    -------
    EmulatedMDOF
    """
    if int(n_numerical) != n_numerical or n_numerical < 1:
        raise ModelError("n_numerical", n_numerical, "must be an integer >= 1")
    n = int(n_numerical)
    masses = [top_mass_kg] + [mass_kg] * (n - 1)
    k_num = [spring_N_m] * (n - 1)
    fy = None if yield_force_N is None else [yield_force_N] * (n - 1)
    names = [f"m{i + 1}" for i in range(n)]
    whole = chain(
        masses + [physical_mass_kg], k_num + [k_interface_N_m, k_base_N_m],
        left="free", right="moving",
        relative_damping_N_s_m=relative_damping_N_s_m,
        absolute_damping_N_s_m=absolute_damping_N_s_m,
        yield_force_N=None if fy is None else fy + [None, None],
        hardening_ratio=hardening_ratio,
        support_names=("top", "base"), dof_names=names + [f"m{n + 1}"],
        name=f"emulated_{n + 1}dof",
    )
    numerical = chain(
        masses, k_num, left="free", right="free",
        relative_damping_N_s_m=relative_damping_N_s_m,
        absolute_damping_N_s_m=absolute_damping_N_s_m,
        yield_force_N=fy, hardening_ratio=hardening_ratio,
        interface_dofs=(n - 1,), dof_names=names, name=f"numerical_{n}dof",
    )
    physical = PhysicalChain(float(physical_mass_kg), float(k_interface_N_m), float(k_base_N_m),
                             float(relative_damping_N_s_m), float(relative_damping_N_s_m),
                             float(absolute_damping_N_s_m))
    return EmulatedMDOF(whole, numerical, physical, n - 1)


def stiffness_proportional_damping(
    M: np.ndarray, K: np.ndarray, damping_ratio: float, modes: Sequence[int] = (1,)
) -> np.ndarray:
    """Classical damping matrix giving ``damping_ratio`` on chosen modes.

    One mode ``i``: stiffness-proportional ``C = (2 zeta / omega_i) K``
    (section 7.2.2).  Two modes ``(i, j)``: Rayleigh ``C = a0 M + a1 K`` with
    ``a0 = 2 zeta w_i w_j / (w_i + w_j)``, ``a1 = 2 zeta / (w_i + w_j)``.

    Parameters
    ----------
    M, K : ndarray
        Mass (kg) and stiffness (N/m) matrices.
    damping_ratio : float
        Target modal damping ratio, in ``(0, 1)``.
    modes : sequence of int
        One or two 1-based mode numbers.

    Returns
    -------
    ndarray
        Damping matrix (N s/m).
    """
    from vlab.numerical.modal import modal_analysis

    zeta = float(_param("damping_ratio", damping_ratio, 1, low=0.0, low_inclusive=False,
                        high=1.0, high_inclusive=False)[0])
    w = 2 * np.pi * modal_analysis((M, np.zeros_like(M), K)).frequencies_Hz
    modes = [int(r) for r in modes]
    if len(modes) not in (1, 2) or any(not 1 <= r <= w.size for r in modes):
        raise ModelError("damping_modes", modes, f"needs one or two mode numbers in 1..{w.size}")
    wi = w[modes[0] - 1]
    if len(modes) == 1:
        if wi <= 0:
            raise ModelError("damping_modes", modes, "mode has zero frequency")
        return (2 * zeta / wi) * K
    wj = w[modes[1] - 1]
    if wi + wj <= 0 or modes[0] == modes[1]:
        raise ModelError("damping_modes", modes, "needs two distinct, non-rigid modes")
    return (2 * zeta * wi * wj / (wi + wj)) * M + (2 * zeta / (wi + wj)) * K


def shear_building(
    storey_masses_kg: Sequence[float],
    storey_stiffness_N_m: float | Sequence[float],
    *,
    brace_stiffness_N_m: float | Sequence[float] | None = None,
    storey_damping_N_s_m: float | Sequence[float] | None = None,
    damping_ratio: float | None = None,
    damping_modes: Sequence[int] = (1,),
    interface_dofs: Sequence[int] = (),
    name: str = "shear_building",
) -> StructuralModel:
    """Fixed-base shear building, optionally X-braced with tension-only diagonals.

    DOF ``i`` is floor ``i + 1`` (DOF 0 the first floor, the last DOF the
    roof); storey ``s`` links floor ``s - 1`` (the ground for ``s = 1``) to
    floor ``s``.  The ground acceleration influence vector is all ones.

    Bracing (section 7.2.2): ``brace_stiffness_N_m[s]`` is the lateral
    stiffness the cross bracing gives storey ``s``.  "The cross braces are
    assumed to behave linearly in tension and have no stiffness in
    compression": in an X-braced storey one diagonal is stretched whatever the
    sway direction, so each storey gets two
    :class:`~vlab.numerical.elements.TensionOnlyBrace` elements of that
    stiffness with opposite orientation.  The pair is exactly linear (no
    slack, no prestress) and gives the storey its design stiffness in both
    directions; each member reports half its tension stiffness to ``K0`` so
    the pair's ``K0`` term is its true tangent.  The columns' share
    ``storey_stiffness_N_m`` is linear (``K_lin``).

    Damping: either storey dashpots ``storey_damping_N_s_m`` (N s/m per
    storey) or a modal target ``damping_ratio`` on ``damping_modes`` --
    stiffness-proportional for one mode (as in section 7.2.2, on the total
    stiffness ``K0``), Rayleigh for two.

    Parameters
    ----------
    storey_masses_kg : sequence of float
        Floor masses ``> 0`` (kg), first floor first.
    storey_stiffness_N_m : float or sequence of float
        Linear (column) lateral stiffness per storey ``>= 0`` (N/m).
    brace_stiffness_N_m : float or sequence of float, optional
        Tension-only bracing stiffness per storey ``>= 0`` (N/m).
    storey_damping_N_s_m : float or sequence of float, optional
        Inter-storey dashpots (N s/m).
    damping_ratio : float, optional
        Target modal damping ratio in ``(0, 1)``.
    damping_modes : sequence of int
        1-based mode numbers for ``damping_ratio``.
    interface_dofs : sequence of int
        DOFs shared with a physical substructure.
    name : str
        Model name.

    Returns
    -------
    StructuralModel

    Raises
    ------
    ModelError
        On bad masses or stiffnesses, or if both damping options are given.
    """
    m = _masses("storey_masses_kg", storey_masses_kg)
    n = m.size
    k = _param("storey_stiffness_N_m", storey_stiffness_N_m, n)
    kb = None if brace_stiffness_N_m is None else _param("brace_stiffness_N_m",
                                                         brace_stiffness_N_m, n)
    if storey_damping_N_s_m is not None and damping_ratio is not None:
        raise ModelError("damping_ratio", damping_ratio,
                         "give either storey_damping_N_s_m or damping_ratio, not both")
    K = np.zeros((n, n))
    for s in range(n):
        _add_spring(K, s, s - 1, k[s])
    elements: list[ElementSet] = []
    if kb is not None and np.any(kb > 0):
        upper = list(range(n))
        lower = [s - 1 for s in range(n)]
        elements.append(TensionOnlyBrace(upper + upper, lower + lower, np.concatenate([kb, kb]),
                                         orientation=[1] * n + [-1] * n, k0_fraction=0.5))
    C = np.zeros((n, n))
    if storey_damping_N_s_m is not None:
        c = _param("storey_damping_N_s_m", storey_damping_N_s_m, n)
        for s in range(n):
            _add_spring(C, s, s - 1, c[s])
    model = StructuralModel(m, C, K, elements=elements, interface_dofs=interface_dofs,
                            dof_names=[f"floor{s + 1}" for s in range(n)], name=name)
    if damping_ratio is not None:
        C = stiffness_proportional_damping(model.M, model.K0, damping_ratio, damping_modes)
        model = StructuralModel(m, C, K, elements=elements, interface_dofs=interface_dofs,
                                dof_names=model.dof_names, name=name)
    return model


# ------------------------------------------------- registry of numerical models
#: numerical substructures a scenario selects by ``numerical.model``; each
#: factory takes its parameters (``numerical.<field>``) and the ``plant`` name and
#: returns ``(model, extra)`` (``extra``: the emulated system of ``emulated-mdof``)
MODELS = Registry("numerical model", key="numerical.model", prefix="numerical.")

_POS = {"lo": 0.0, "lo_open": True}


@dataclass(frozen=True)
class EmulatedMdofParams:
    """The emulated system of Figure 6.5 / Table 6.2 (section 6.6), numerical part."""

    n_dof: int = param(10, lo=1, doc="number of numerical DOFs")
    top_mass_kg: float = param(150.0, unit="kg", **_POS, doc="mass of the top DOF")
    mass_kg: float = param(150.0, unit="kg", **_POS, doc="mass of the other DOFs")
    spring_N_mm: float = param(250.0, unit="N/mm", **_POS,
                               doc="spring rate between numerical masses")
    yield_kN: float = param(2.0, unit="kN", **_POS, doc="spring yield force F_y")
    hardening_ratio: float = param(0.5, lo=0.0, hi=1.0, hi_open=True,
                                   doc="strain hardening ratio delta")
    nonlinear: bool = param(True, doc="use the bilinear hysteretic springs (section 6.4)")
    spring_damping_N_s_m: float = param(10.0, unit="N s/m", lo=0.0,
                                        doc="relative damping per spring")
    absolute_damping_N_s_m: float = param(180.0, unit="N s/m", lo=0.0,
                                          doc="absolute damping per mass")


@MODELS.register("emulated-mdof", params=EmulatedMdofParams,
                 doc="emulated MDOF system of Figure 6.5 / Table 6.2 (sections 6.6, 6.8)")
def _emulated_model(p: EmulatedMdofParams, *, plant: str) -> tuple[StructuralModel, Any]:
    em = emulated_mdof(
        p.n_dof, float(p.top_mass_kg), mass_kg=float(p.mass_kg),
        spring_N_m=float(p.spring_N_mm) * 1e3,
        yield_force_N=float(p.yield_kN) * 1e3 if p.nonlinear else None,
        hardening_ratio=float(p.hardening_ratio),
        relative_damping_N_s_m=float(p.spring_damping_N_s_m),
        absolute_damping_N_s_m=float(p.absolute_damping_N_s_m),
    )
    return em.numerical, em


_CHAIN_ENDS = ("free", "fixed", "moving")


@dataclass(frozen=True)
class ChainParams:
    """Masses in series between springs (Figure 3.4; the chapter 5 tests, Figures 5.2-5.7).

    ``right`` defaults to ``free`` with ``n - 1`` springs, else ``fixed``; the
    interface defaults to the last DOF.
    """

    masses_kg: list[float] = param(unit="kg", doc="masses")
    springs_N_mm: list[float] = param(unit="N/mm", doc="spring rates, left to right")
    left: str = param("free", choices=_CHAIN_ENDS, doc="left end")
    right: str | None = param(None, choices=_CHAIN_ENDS,
                              doc="right end (default free with n - 1 springs, else fixed)")
    spring_damping_N_s_m: float = param(0.0, unit="N s/m", doc="relative damping per spring")
    absolute_damping_N_s_m: float = param(0.0, unit="N s/m", doc="absolute damping per mass")
    interface_dofs: list[int] | None = param(
        None, doc="0-based interface DOF indices (default: the last DOF)")


@MODELS.register("chain", params=ChainParams,
                 doc="masses in series with springs and moving supports (chapter 5)")
def _chain_model(p: ChainParams, *, plant: str) -> tuple[StructuralModel, Any]:
    masses = p.masses_kg
    springs = [float(k) * 1e3 for k in p.springs_N_mm]
    right = p.right or ("free" if len(springs) == len(masses) - 1 else "fixed")
    need = len(masses) - 1 + sum(end != "free" for end in (p.left, right))
    if len(springs) != need:
        raise ParameterError("springs_N_mm", len(springs),
                             f"ends {p.left}/{right} need {need} springs")
    try:
        model = chain(
            masses, springs, left=p.left, right=right,
            relative_damping_N_s_m=float(p.spring_damping_N_s_m),
            absolute_damping_N_s_m=float(p.absolute_damping_N_s_m),
            interface_dofs=(p.interface_dofs if p.interface_dofs is not None
                            else [len(masses) - 1]),
        )
    except ModelError as exc:  # chain() names its own arguments: use this model's keys
        if exc.key == "spring_rates_N_m":
            raise ParameterError("springs_N_mm", p.springs_N_mm, exc.reason) from None
        key = {"relative_damping_N_s_m": "spring_damping_N_s_m"}.get(exc.key, exc.key)
        raise ParameterError(key, exc.value, exc.reason) from None
    return model, None


@dataclass(frozen=True)
class MatricesParams:
    """Any linear model given by its matrices (interface default: the last DOF)."""

    masses_kg: list[float] = param(unit="kg", doc="masses (diagonal of M)")
    stiffness_N_m: list[list[float]] = param(unit="N/m", doc="stiffness matrix K")
    damping_N_s_m: list[list[float]] | None = param(
        None, unit="N s/m", doc="damping matrix C (default zero)")
    interface_dofs: list[int] | None = param(
        None, doc="0-based interface DOF indices (default: the last DOF)")


@MODELS.register("matrices", params=MatricesParams, doc="M, C, K given as matrices")
def _matrices_model(p: MatricesParams, *, plant: str) -> tuple[StructuralModel, Any]:
    n = len(p.masses_kg)
    C = p.damping_N_s_m if p.damping_N_s_m is not None else [[0.0] * n for _ in range(n)]
    try:
        K, C, m = (np.array(a, dtype=float) for a in (p.stiffness_N_m, C, p.masses_kg))
    except (TypeError, ValueError):
        raise ParameterError("stiffness_N_m", p.stiffness_N_m,
                             "must be a matrix of numbers") from None
    dofs = p.interface_dofs if p.interface_dofs is not None else [n - 1]
    try:
        return StructuralModel(m, C, K, interface_dofs=dofs), None
    except ScenarioError as exc:  # StructuralModel names its own arguments: use this model's
        key = {"mass_kg": "masses_kg"}.get(exc.key, exc.key)
        raise ParameterError(key, exc.value, exc.reason) from None
