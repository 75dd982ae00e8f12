"""The 20-storey braced building of chapter 7 (section 7.2.2, Figure 7.2, Table 7.1).

A single-bay, 4-column, 20-storey shear building with rigid floors, fixed
base, mono-directional ground acceleration.  Lateral stiffness per storey is
shared by the four columns (``12 E I / h^3`` each, rotations held by the
rigid floors) and by X cross-bracing that acts in tension only (section
7.2.2).  The spreadsheet of Figure 7.2 is reproduced:

* storey mass ``L^2 (rho_c t + rho_floor s + q_extra)`` with floor side
  ``L = 12 s`` m, thickness ``t = 0.35 s`` m, concrete 2600 kg/m^3, flooring
  ``250 s`` kg/m^2 (a layer, scaled with ``s``), extra loading 440 kg/m^2:
  230 400 kg at full scale, 20 828 kg at 40 % (Figure 7.10; Table 7.1
  rounds to 230 t / 21 t);
* storey stiffness 350 000 N/mm at full scale (Figure 7.2); the scaled
  building keeps the natural frequencies, so ``k`` scales with the mass:
  31 640 N/mm at 40 % (Table 7.1 rounds to 32 kN/mm);
* column: second moment from the buckling requirement (safety factor 3,
  effective length ``h/2``) -- 3734 cm^4, 3435 N/mm per column, 3.9 % of the
  storey stiffness at full scale; the 40 % building uses the tested UB
  127x76x13 in its minor axis, ``I`` = 55.7 cm^4, 801 N/mm per column
  (``= 96 E I / l^3`` with ``l = 2h``, Eq. 7.1);
* braces: the rest of the storey stiffness (336 259 N/mm at full scale);
* damping: stiffness-proportional, 2 % on the first mode (4689 kN s/m per
  storey at full scale, Table 7.1: 4700; 424 kN s/m at 40 %, Table 7.1
  prints 434 -- pass ``storey_damping_N_s_m`` to use the table's value).

Note on the first frequency: the thesis quotes 0.5 Hz, but these properties
(which reproduce the TMD stiffness 565 / 51 N/mm, damping 41 643 / 3765
N s/m and modal masses of Figure 7.10) give 0.475 Hz; 0.5 Hz is that value
rounded.  ``first_frequency_Hz=0.5`` rescales the storey stiffness instead.

Substructuring (section 7.2.1, Figure 7.1): the physical specimen is one of
the four columns over storeys 1-2.  The numerical substructure keeps every
mass, the braces of every storey and the columns of storeys 3-20; the
interface DOFs are the floor-1 and floor-2 displacements, and the measured
column forces are multiplied by ``interface_force_scale = 4`` (the four
columns deform alike under rigid floors).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from vlab.core.errors import ModelError, ParameterError
from vlab.core.params import param
from vlab.numerical.builders import MODELS, shear_building
from vlab.numerical.elements import _param
from vlab.numerical.model import StructuralModel
from vlab.numerical.tmd import TMDDesign, attach_tmd, design_tmd

__all__ = [
    "Building20",
    "Building20Params",
    "building_20storey",
    "column_stiffness",
    "storey_mass",
]

N_STOREYS = 20
N_COLUMNS = 4
G = 9.81  # m/s^2
E_STEEL = 207e9  # Pa (207000 N/mm^2, Figure 7.2)
FULL_STOREY_STIFFNESS = 350e6  # N/m, "stiffness needed per storey" (Figure 7.2)
UB127_I_MINOR = 55.7e-8  # m^4, UB 127x76x13 minor axis (section 7.2.4)
MEASURED_COLUMN_STIFFNESS_40 = 700e3  # N/m, 702 and 693 N/mm measured (section 7.4)


def storey_mass(scale: float = 1.0) -> float:
    """Storey mass (kg) of the building at geometric ``scale`` (Figure 7.2).

    ``L^2 (2600 t + 250 s + 440)`` with ``L = 12 s`` m and ``t = 0.35 s`` m:
    230 400 kg at ``s = 1`` and 20 828 kg at ``s = 0.4`` (Figure 7.10).

    Parameters
    ----------
    scale : float
        Geometric scale ``s`` in ``(0, 1]``.
    """
    s = float(_param("scale", scale, 1, low_inclusive=False, high=1.0)[0])
    side, thick = 12.0 * s, 0.35 * s
    return side**2 * (2600.0 * thick + 250.0 * s + 440.0)


def column_stiffness(scale: float = 1.0, second_moment_m4: float | None = None) -> float:
    """Lateral stiffness (N/m) of one column over one storey, ``12 E I / h^3``.

    The storey height is ``h = 3 s`` m.  Without ``second_moment_m4`` the
    column is sized as in Figure 7.2: Euler buckling under the building
    weight per column with safety factor 3 and effective length ``h / 2``
    (3734 cm^4 and 3435 N/mm at full scale), except at ``s = 0.4`` where the
    tested UB 127x76x13 (minor axis, 55.7 cm^4) is used: 801 N/mm, the
    coupling stiffness of Eq. 7.1.

    Parameters
    ----------
    scale : float
        Geometric scale ``s`` in ``(0, 1]``.
    second_moment_m4 : float, optional
        Column second moment of area (m^4).
    """
    s = float(_param("scale", scale, 1, low_inclusive=False, high=1.0)[0])
    h = 3.0 * s
    if second_moment_m4 is None:
        if abs(s - 0.4) < 1e-12:
            inertia = UB127_I_MINOR
        else:
            load = 3.0 * N_STOREYS * storey_mass(s) / N_COLUMNS * G
            inertia = load * (h / 2) ** 2 / (np.pi**2 * E_STEEL)
    else:
        inertia = float(_param("column_second_moment_m4", second_moment_m4, 1,
                               low_inclusive=False)[0])
    return 12.0 * E_STEEL * inertia / h**3


@dataclass(frozen=True)
class Building20:
    """The 20-storey building, whole and substructured (chapter 7).

    Attributes
    ----------
    numerical : StructuralModel
        Numerical substructure for the hybrid test: all masses (and the TMD
        if any), all braces, the columns of storeys 3-20; interface DOFs
        ``(0, 1)`` (floors 1 and 2).
    full : StructuralModel
        The whole building, all columns numerical, no interface -- for pure
        numerical runs and reference comparisons.
    scale : float
        Geometric scale.
    storey_mass_kg, storey_stiffness_N_m : float
        Per storey (kg, N/m).
    column_stiffness_N_m : float
        One column over one storey in the numerical model (N/m).
    brace_stiffness_N_m : float
        Bracing per storey (N/m).
    storey_damping_N_s_m : float
        Equivalent inter-storey dashpot (N s/m).
    interface_dofs : tuple of int
        ``(0, 1)``.
    interface_force_scale : float
        Multiplier of the measured specimen forces (4 columns).
    physical_column_stiffness_N_m : float
        Estimated storey stiffness of the tested column (N/m): 700 N/mm at
        40 % (702 / 693 N/mm measured, section 7.4, between the FEA and Eq.
        7.1 estimates of 600-800 N/mm); the design value at other scales.
    column_stiffness_matrix_N_m : ndarray, (2, 2)
        Estimated stiffness of the specimen at floors 1-2,
        ``k_c [[2, -1], [-1, 1]]`` (N/m): the two storey segments, rotations
        held by the parallelogram floor beams.
    physical_stiffness_N_m : ndarray, (2, 2)
        ``interface_force_scale * column_stiffness_matrix_N_m``: ``K_phys``
        as seen by the numerical substructure (for OSM-type integrators).
    tmd : TMDDesign or None
        TMD design (section 7.5.1) when fitted; its DOF is the last one.
    """

    numerical: StructuralModel
    full: StructuralModel
    scale: float
    storey_mass_kg: float
    storey_stiffness_N_m: float
    column_stiffness_N_m: float
    brace_stiffness_N_m: float
    storey_damping_N_s_m: float
    interface_dofs: tuple[int, int]
    interface_force_scale: float
    physical_column_stiffness_N_m: float
    column_stiffness_matrix_N_m: np.ndarray
    physical_stiffness_N_m: np.ndarray
    tmd: TMDDesign | None

    @property
    def roof_dof(self) -> int:
        """Index of the roof (20th floor) DOF."""
        return N_STOREYS - 1

    @property
    def building_mass_kg(self) -> float:
        """Total mass of the floors (kg), TMD excluded."""
        return N_STOREYS * self.storey_mass_kg


def building_20storey(
    scale: float = 0.4,
    *,
    tmd: bool = False,
    tmd_mass_fraction: float = 0.015,
    storey_mass_kg: float | None = None,
    storey_stiffness_N_m: float | None = None,
    first_frequency_Hz: float | None = None,
    damping_ratio: float = 0.02,
    storey_damping_N_s_m: float | None = None,
    column_stiffness_N_m: float | None = None,
    physical_column_stiffness_N_m: float | None = None,
    tension_only_braces: bool = True,
) -> Building20:
    """The 20-storey building of section 7.2.2 at ``scale`` (1.0 or 0.4 in the thesis).

    Parameters
    ----------
    scale : float
        Geometric scale in ``(0, 1]``.
    tmd : bool
        Fit the TMD of section 7.5 at the roof (mass ``tmd_mass_fraction`` of
        the building, tuned to mode 1 with :func:`~vlab.numerical.tmd.design_tmd`).
    tmd_mass_fraction : float
        TMD mass / building mass (1.5 % in Figure 7.10).
    storey_mass_kg : float, optional
        Override of :func:`storey_mass` (kg).
    storey_stiffness_N_m : float, optional
        Override of the storey lateral stiffness (N/m); default 350 kN/mm
        scaled with the mass (same frequencies at every scale).
    first_frequency_Hz : float, optional
        Rescale the storey stiffness so the first mode has this frequency (Hz).
    damping_ratio : float
        First-mode damping ratio of the stiffness-proportional damping.
    storey_damping_N_s_m : float, optional
        Explicit inter-storey dashpot (N s/m) instead of ``damping_ratio``.
    column_stiffness_N_m : float, optional
        One column over one storey (N/m); default :func:`column_stiffness`.
    physical_column_stiffness_N_m : float, optional
        Estimated stiffness of the tested column (N/m).
    tension_only_braces : bool
        Model the bracing as tension-only X pairs (default) or as linear
        springs in ``K_lin``.

    Returns
    -------
    Building20

    Raises
    ------
    ModelError
        On bad overrides, or columns stiffer than the storey.
    """
    s = float(_param("scale", scale, 1, low_inclusive=False, high=1.0)[0])
    m = storey_mass(s) if storey_mass_kg is None else float(
        _param("storey_mass_kg", storey_mass_kg, 1, low_inclusive=False)[0])
    if storey_stiffness_N_m is None:
        k = FULL_STOREY_STIFFNESS * m / storey_mass(1.0)
    else:
        k = float(_param("storey_stiffness_N_m", storey_stiffness_N_m, 1, low_inclusive=False)[0])
    if first_frequency_Hz is not None:
        f1 = float(_param("first_frequency_Hz", first_frequency_Hz, 1, low_inclusive=False)[0])
        # uniform fixed-base shear building: w1 = 2 sqrt(k/m) sin(pi / (2 (2n + 1)))
        k = m * (np.pi * f1 / np.sin(np.pi / (2 * (2 * N_STOREYS + 1)))) ** 2
    kc = column_stiffness(s) if column_stiffness_N_m is None else float(
        _param("column_stiffness_N_m", column_stiffness_N_m, 1)[0])
    kb = k - N_COLUMNS * kc
    if kb < 0:
        raise ModelError("column_stiffness_N_m", kc,
                         f"four columns exceed the storey stiffness {k:.6g} N/m")
    if physical_column_stiffness_N_m is None:
        kp = MEASURED_COLUMN_STIFFNESS_40 if abs(s - 0.4) < 1e-12 else kc
    else:
        kp = float(_param("physical_column_stiffness_N_m", physical_column_stiffness_N_m, 1,
                          low_inclusive=False)[0])
    masses = [m] * N_STOREYS
    if tension_only_braces:
        kwargs = {"storey_stiffness_N_m": N_COLUMNS * kc, "brace_stiffness_N_m": kb}
    else:
        kwargs = {"storey_stiffness_N_m": k}
    if storey_damping_N_s_m is None:
        full = shear_building(masses, damping_ratio=damping_ratio, damping_modes=(1,),
                              name=f"building20_{s:g}", **kwargs)
        c_storey = float(-full.C[0, 1])
    else:
        c_storey = float(_param("storey_damping_N_s_m", storey_damping_N_s_m, 1)[0])
        full = shear_building(masses, storey_damping_N_s_m=c_storey,
                              name=f"building20_{s:g}", **kwargs)

    # numerical substructure: remove the four columns of storeys 1-2
    k_col_design = kc * np.array([[2.0, -1.0], [-1.0, 1.0]])
    K_num = full.K_lin.copy()
    K_num[:2, :2] -= N_COLUMNS * k_col_design
    K_num[np.abs(K_num) < 1e-9 * np.max(np.abs(full.K_lin))] = 0.0
    numerical = StructuralModel(full.M, full.C, K_num, elements=copy.deepcopy(full.elements),
                                interface_dofs=(0, 1), dof_names=full.dof_names,
                                name=f"building20_{s:g}_numerical")
    design = None
    if tmd:
        frac = float(_param("tmd_mass_fraction", tmd_mass_fraction, 1, low_inclusive=False,
                            high=1.0)[0])
        design = design_tmd(full, N_STOREYS - 1, frac * N_STOREYS * m)
        args = (N_STOREYS - 1, design.mass_kg, design.stiffness_N_m, design.damping_N_s_m)
        full = attach_tmd(full, *args)
        numerical = attach_tmd(numerical, *args)
    kphys_col = kp * np.array([[2.0, -1.0], [-1.0, 1.0]])
    return Building20(
        numerical=numerical, full=full, scale=s, storey_mass_kg=m, storey_stiffness_N_m=k,
        column_stiffness_N_m=kc, brace_stiffness_N_m=kb, storey_damping_N_s_m=c_storey,
        interface_dofs=(0, 1), interface_force_scale=float(N_COLUMNS),
        physical_column_stiffness_N_m=kp, column_stiffness_matrix_N_m=kphys_col,
        physical_stiffness_N_m=N_COLUMNS * kphys_col, tmd=design,
    )


@dataclass(frozen=True)
class Building20Params:
    """``numerical.model = "building-20storey"`` (sections 7.2.1-7.2.2, 7.5)."""

    scale: float = param(0.4, lo=0.0, lo_open=True, hi=1.0,
                         doc="building scale (1.0 or 0.4 in the thesis)")
    tmd: bool = param(False, doc="add the tuned-mass damper of section 7.5")


@MODELS.register("building-20storey", params=Building20Params,
                 doc="20-storey braced building of chapter 7 (section 7.2.2)")
def _building_model(p: Building20Params, *, plant: str) -> tuple[StructuralModel, None]:
    """The whole building (``plant = "none"``) or its numerical part (``mujoco``, column rig).

    Section 7.2.1: storeys 1-2 of one column are the MuJoCo column rig (the
    40 % specimen); the numerical part lacks their four columns, interface
    DOFs = floors 1 and 2.
    """
    scale = float(p.scale)
    if plant not in ("none", "mujoco"):
        raise ParameterError("plant", plant,
                             "building-20storey runs with plant=none or mujoco (column rig)")
    building = building_20storey(scale=scale, tmd=bool(p.tmd))
    if plant == "mujoco":
        if abs(scale - 0.4) > 1e-12:
            raise ParameterError("scale", scale, "the column rig is the 40 % model")
        return building.numerical, None
    return building.full, None
