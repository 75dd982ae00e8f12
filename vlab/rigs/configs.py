"""Named configurations of the three-carriage rig used by the scenarios.

Each function returns a :class:`~vlab.rigs.params.CarriageRigConfig`;
:func:`make_rig` builds the :class:`~vlab.rigs.carriage.CarriageRig` by name.
Where the reference thesis does not give a value in its text (test A and
test B masses, the slider friction, the preliminary test properties), the
value chosen is stated in the docstring and reproduces what the text does
give (natural frequencies, load levels).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from vlab.core import ScenarioError
from vlab.rigs.params import (
    CALIBRATED_STIFF_SPRING_N_M,
    DIE_SPRING_RATES_N_M,
    CarriageRigConfig,
    CarriageSpec,
    EndSpec,
    SpringSpec,
)

__all__ = [
    "figure_3_6",
    "three_carriage",
    "preliminary_3_3",
    "preliminary_3_3_emulated",
    "test_a",
    "test_b",
    "test_c",
    "dof10_physical",
    "spring_test",
    "bearing_test",
    "discrepancy_rig",
    "with_dissipation",
    "with_stiffness_scale",
    "DISCREPANCY_RIG",
    "CONFIGS",
    "make_rig",
]

_ACT, _FIX, _FREE = EndSpec("actuator"), EndSpec("fixed"), EndSpec("free")


def figure_3_6(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Design model of Figure 3.6 (section 3.2.3.1): three 35 kg masses, four
    73 kN/m springs, fixed ends, no damping or friction (5.6, 10.3, 13.4 Hz)."""
    c = CarriageSpec(35.0, friction_N=0.0, damping_N_s_m=0.0)
    s = SpringSpec(73.0e3, damping_N_s_m=0.0)
    return CarriageRigConfig((c, c, c), (s, s, s, s), (_FIX, _FIX), timestep_s, "figure_3_6")


def three_carriage(masses_kg=(45.0, 45.0, 45.0), rates=("stiff",) * 4,
                   ends=("actuator", "actuator"), *, timestep_s: float = 1e-4,
                   **carriage_kw: float) -> CarriageRigConfig:
    """General in-line rig (Figure 3.4): up to three carriages, die springs by
    catalogue name (``"soft"``, ``"medium"``, ``"stiff"``) or rate in N/m,
    ``None`` for an absent spring; end kinds ``"actuator"``/``"fixed"``/``"free"``."""
    springs = []
    for i, r in enumerate(rates):
        if r is None:
            springs.append(None)
        elif isinstance(r, str):
            if r not in DIE_SPRING_RATES_N_M:
                raise ScenarioError(f"rates[{i}]", r, f"choose from {sorted(DIE_SPRING_RATES_N_M)}")
            springs.append(SpringSpec.die(r))
        else:
            springs.append(SpringSpec(float(r)))
    cs = tuple(CarriageSpec(float(m), **carriage_kw) for m in masses_kg)
    return CarriageRigConfig(cs, tuple(springs), (EndSpec(ends[0]), EndSpec(ends[1])),
                             timestep_s, "three_carriage")


def preliminary_3_3(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Physical substructure of the preliminary RTS test (section 3.3, Figure 3.10):
    interface actuator - 62 N/mm die spring - 45 kg carriage - free end.

    With the numerical part (65.2 N/mm, 85 kg) the emulated 2-DOF system has
    3.3 and 7.9 Hz, as stated in section 3.3 (masses and springs assumed
    from the catalogue to match)."""
    return CarriageRigConfig((CarriageSpec(45.0),), (SpringSpec(62.0e3), None), (_ACT, _FREE),
                             timestep_s, "preliminary_3_3")


def preliminary_3_3_emulated(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """The whole emulated 2-DOF system of section 3.3 on the rig (base actuator,
    65.2 N/mm, 85 kg, 62 N/mm, 45 kg, free): 3.3 and 7.9 Hz with the base held."""
    return CarriageRigConfig((CarriageSpec(85.0), CarriageSpec(45.0)),
                             (SpringSpec(CALIBRATED_STIFF_SPRING_N_M), SpringSpec(62.0e3), None),
                             (_ACT, _FREE), timestep_s, "preliminary_3_3_emulated")


def test_a(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Physical substructure of test A (section 5.3.2, Figure 5.2c): interface
    actuator - 23 N/mm (soft) die spring - 85 kg carriage - free (values
    assumed; the text gives only "a low level of specimen stiffness, both
    frequencies below 10 Hz", +-35 mm and < 20 % load: with the numerical
    65.2 N/mm / 45 kg of ``scenarios/test-a.toml`` the soft spring gives
    2.21/7.19 Hz, about +-31 mm and 0.8 kN, the 44 N/mm one only 23 mm)."""
    return CarriageRigConfig((CarriageSpec(85.0),), (SpringSpec.die("soft"), None),
                             (_ACT, _FREE), timestep_s, "test_a")


def test_b(timestep_s: float = 1e-4, *, slider_friction_N: float = 30.0) -> CarriageRigConfig:
    """Physical substructure of test B (section 5.3.3, Figure 5.5c): interface
    actuator - 300 N/mm spring - 85 kg carriage - gapped 300 N/mm spring on a
    slider (just touching, no preload) - stationary platform.

    The carriage mass and the slider friction are assumed."""
    gap = SpringSpec(300.0e3, gap_m=0.0, slider_friction_N=slider_friction_N)
    return CarriageRigConfig((CarriageSpec(85.0),), (SpringSpec(300.0e3), gap), (_ACT, _FIX),
                             timestep_s, "test_b")


def test_c(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Physical substructure of test C (section 5.3.4, Figure 5.7d): actuator 1 -
    2.0 kN/mm - 105 kg carriage - 2.1 kN/mm - actuator 2; coupling stiffness
    1.02 kN/mm from actuator to actuator (carriage mass assumed)."""
    return CarriageRigConfig((CarriageSpec(105.0),), (SpringSpec(2.0e6), SpringSpec(2.1e6)),
                             (_ACT, _ACT), timestep_s, "test_c")


def dof10_physical(timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Physical substructure of the 10- and 50-DOF tests (section 6.5-6.6, Table 6.2
    columns 10-11): excitation actuator ``act1`` - 317 N/mm - 151 kg - 290 N/mm -
    interface actuator ``act2``; 10 N.s/m per spring, 180 N.s/m absolute
    damping (the linear stand-in for the bearing friction, so no Coulomb term)."""
    c = CarriageSpec(151.0, friction_N=0.0, damping_N_s_m=180.0)
    return CarriageRigConfig((c,), (SpringSpec(317.0e3, 10.0), SpringSpec(290.0e3, 10.0)),
                             (_ACT, _ACT), timestep_s, "dof10_physical")


def spring_test(spring: SpringSpec | None = None, timestep_s: float = 1e-4) -> CarriageRigConfig:
    """Spring property test of section 3.2.5: actuator with load cell - spring -
    carriage fixed in place (``spring=None``: the no-spring run that measures
    the load-cell reacting mass)."""
    return CarriageRigConfig((), (spring,), (_ACT, _FIX), timestep_s, "spring_test")


def bearing_test(carriage: CarriageSpec, timestep_s: float = 1e-4,
                 link_stiffness_N_m: float = 2.0e7,
                 link_damping_N_s_m: float = 2.0e4) -> CarriageRigConfig:
    """Bearing property test of section 3.2.5: actuator - rigid link (a
    20 kN/mm link, damped so it does not ring) - carriage - free end."""
    link = SpringSpec(link_stiffness_N_m, damping_N_s_m=link_damping_N_s_m)
    return CarriageRigConfig((carriage,), (link, None), (_ACT, _FREE), timestep_s, "bearing_test")


#: The discrepancy reference configuration (docs/discrepancy.md): moving masses kg, springs
#: k0..k3 N/m from actuator 1, relative damping N.s/m per spring, absolute
#: (bearing) viscous damping N.s/m per carriage, bearing Coulomb friction N.
DISCREPANCY_RIG = {
    "masses_kg": (85.0, 85.0, 85.0),
    "springs_N_m": (CALIBRATED_STIFF_SPRING_N_M, DIE_SPRING_RATES_N_M["medium"],
                    DIE_SPRING_RATES_N_M["medium"], CALIBRATED_STIFF_SPRING_N_M),
    "spring_damping_N_s_m": 15.0,
    "bearing_damping_N_s_m": 60.0,
    "coulomb_N": 0.0,
}


def _per(key: str, value, n: int, *, minimum: float | None = 0.0,
         strict: bool = False) -> tuple[float, ...]:
    """A scalar (same for all) or a sequence of ``n`` numbers, each checked.

    ``minimum=None`` skips the range check; ``strict`` asks for ``> minimum``.
    Errors name ``key`` and the value as the user gave it.
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        out: tuple[float, ...] = (float(value),) * n
    else:
        try:
            if isinstance(value, (str, bytes)) or any(isinstance(v, bool) for v in value):
                raise TypeError
            out = tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise ScenarioError(key, value, f"must be a number or {n} numbers") from None
        if len(out) != n:
            raise ScenarioError(key, value, f"need one number or {n} numbers, got {len(out)}")
    for v in out:
        if not math.isfinite(v):
            raise ScenarioError(key, value, "must be finite")
        if minimum is not None and (v <= minimum if strict else v < minimum):
            raise ScenarioError(key, value, f"must be {'>' if strict else '>='} {minimum:g}")
    return out


def discrepancy_rig(timestep_s: float = 1e-4, *,
                    masses_kg=DISCREPANCY_RIG["masses_kg"],
                    springs_N_m=DISCREPANCY_RIG["springs_N_m"],
                    spring_damping_N_s_m=DISCREPANCY_RIG["spring_damping_N_s_m"],
                    bearing_damping_N_s_m=DISCREPANCY_RIG["bearing_damping_N_s_m"],
                    coulomb_N=DISCREPANCY_RIG["coulomb_N"],
                    hardening_N_m3=0.0, backlash_m=0.0,
                    hysteresis_k_N_m=0.0, hysteresis_fy_N=0.0,
                    gap_m=None, gap_k_N_m=0.0, gap_side=1) -> CarriageRigConfig:
    """The model-discrepancy reference rig (docs/discrepancy.md, scenario ``discrepancy-rig``).

    Actuator 1 (with its 0.23 kg load cell, section 3.2.5) - k0 - carriage1 -
    k1 - carriage2 - k2 - carriage3 - k3 - ground (actuator 2 locked, a
    fixed support).  Nominal twin: 85 kg per carriage, k0..k3 = 65.2, 44.0,
    44.0, 65.2 kN/m (the calibrated stiff and the medium die springs,
    section 3.2.3.2), 15 N.s/m relative damping per spring, 60 N.s/m
    absolute (bearing) viscous damping per carriage and no Coulomb
    friction.  The load cell reads ``k0 (x_act - x1) + c0 (v_act - v1) +
    0.23 a_act`` (positive pushing the rig).

    Parameters
    ----------
    timestep_s : float
        MuJoCo physics step, s.
    masses_kg, bearing_damping_N_s_m, coulomb_N : float or 3 floats
        Per carriage: moving mass (kg), bearing viscous damping (N.s/m),
        bearing Coulomb friction (N, ``frictionloss``; the missing effect of
        section 3.2.5).
    springs_N_m, spring_damping_N_s_m : float or 4 floats
        Per spring slot, ``k0`` at actuator 1 (readout ``spring1``) to ``k3``
        at the ground (readout ``spring4``): rate (N/m), relative damping
        (N.s/m).
    hardening_N_m3 : float or 4 floats
        Hidden hardening: spring tension ``k e + k3 e^3`` (N/m^3).
    backlash_m : float or 4 floats
        Hidden total free play of a spring's fittings (m): no elastic force
        while ``|e| < b/2``, ``k (|e| - b/2)`` outside.
    hysteresis_k_N_m, hysteresis_fy_N : float or 4 floats
        Hidden Jenkins element in parallel with a spring: stiffness (N/m) up
        to the slip force (N).  A spring gets one where both are > 0.
    gap_m, gap_k_N_m, gap_side : float or 3 floats
        Hidden gapped stop between a carriage and the frame, the dead zone
        of section 5.3.3: free travel (m; ``None`` or negative for no
        stop), stop stiffness (N/m), side (+1 closes moving +x, -1 moving
        -x, 0 both sides).  A carriage gets a stop where ``gap_m >= 0`` and
        ``gap_k_N_m > 0``.

    Returns
    -------
    CarriageRigConfig

    Raises
    ------
    ScenarioError
        Naming the keyword as ``rig.<keyword>`` (wrong count, non-number,
        negative, or an effect asked for that would not exist).
    """
    m = _per("rig.masses_kg", masses_kg, 3, strict=True)
    k = _per("rig.springs_N_m", springs_N_m, 4, strict=True)
    cs = _per("rig.spring_damping_N_s_m", spring_damping_N_s_m, 4)
    cb = _per("rig.bearing_damping_N_s_m", bearing_damping_N_s_m, 3)
    fc = _per("rig.coulomb_N", coulomb_N, 3)
    k3 = _per("rig.hardening_N_m3", hardening_N_m3, 4)
    bl = _per("rig.backlash_m", backlash_m, 4)
    kh = _per("rig.hysteresis_k_N_m", hysteresis_k_N_m, 4)
    fy = _per("rig.hysteresis_fy_N", hysteresis_fy_N, 4)
    if (any(kh) or any(fy)) and not any(a > 0 and b > 0 for a, b in zip(kh, fy, strict=True)):
        raise ScenarioError("rig.hysteresis_fy_N", hysteresis_fy_N,
                            "a Jenkins element needs both hysteresis_k_N_m and "
                            "hysteresis_fy_N > 0 on the same spring")
    gaps = (-1.0,) * 3 if gap_m is None else _per("rig.gap_m", gap_m, 3, minimum=None)
    gk = _per("rig.gap_k_N_m", gap_k_N_m, 3)
    side = _per("rig.gap_side", gap_side, 3, minimum=None)
    if any(s not in (-1.0, 0.0, 1.0) for s in side):
        raise ScenarioError("rig.gap_side", gap_side, "choose +1, -1 or 0 (both sides)")
    has_stop = [g >= 0 and kk > 0 for g, kk in zip(gaps, gk, strict=True)]
    if gap_m is not None and any(g >= 0 for g in gaps) and not any(has_stop):
        raise ScenarioError("rig.gap_k_N_m", gap_k_N_m, "a gapped stop needs gap_k_N_m > 0")
    carriages = []
    for i in range(3):
        stop = {}
        if has_stop[i]:
            stop = {"stop_gap_m": gaps[i], "stop_stiffness_N_m": gk[i],
                    "stop_side": int(side[i])}
        carriages.append(CarriageSpec(m[i], friction_N=fc[i], damping_N_s_m=cb[i], **stop))
    springs = tuple(SpringSpec(k[j], cs[j], cubic_N_m3=k3[j], backlash_m=bl[j],
                               hysteresis_stiffness_N_m=kh[j] if fy[j] > 0 else 0.0,
                               hysteresis_slip_N=fy[j] if kh[j] > 0 else 0.0)
                    for j in range(4))
    return CarriageRigConfig(tuple(carriages), springs, (_ACT, _FIX), timestep_s,
                             "discrepancy_rig")


def with_dissipation(config: CarriageRigConfig, *, bearing_damping_N_s_m=None,
                     coulomb_N=None, spring_damping_N_s_m=None) -> CarriageRigConfig:
    """``config`` with its bearing and spring dissipation replaced (section 3.2.5).

    The rig's damping has two sources, the linear bearings (absolute
    motion: viscous ``damping_N_s_m`` and Coulomb ``friction_N`` per
    carriage) and the springs (relative motion).  These are the *assumed*
    values of :mod:`vlab.rigs.params` (Figure 3.9 is not in the text); this
    lets a scenario vary them on any named configuration.

    Parameters
    ----------
    config : CarriageRigConfig
    bearing_damping_N_s_m, coulomb_N : float or sequence, optional
        One number for every carriage or one per carriage (N.s/m, N).
    spring_damping_N_s_m : float or sequence, optional
        One number for every spring or one per spring slot (``None`` slots
        included and left empty), N.s/m.

    Raises
    ------
    ScenarioError
        Naming ``rig.<keyword>`` (wrong count, non-number, negative).
    """
    from dataclasses import replace

    n, ns = len(config.carriages), len(config.springs)
    carriages = list(config.carriages)
    for key, field_name, value in (("rig.bearing_damping_N_s_m", "damping_N_s_m",
                                    bearing_damping_N_s_m),
                                   ("rig.coulomb_N", "friction_N", coulomb_N)):
        if value is None:
            continue
        if n == 0:
            raise ScenarioError(key, value, f"rig {config.name} has no carriage")
        for i, v in enumerate(_per(key, value, n)):
            carriages[i] = replace(carriages[i], **{field_name: v})
    springs = list(config.springs)
    if spring_damping_N_s_m is not None:
        for j, v in enumerate(_per("rig.spring_damping_N_s_m", spring_damping_N_s_m, ns)):
            if springs[j] is not None:
                springs[j] = replace(springs[j], damping_N_s_m=v)
    return replace(config, carriages=tuple(carriages), springs=tuple(springs))


def with_stiffness_scale(config: CarriageRigConfig, scale: float) -> CarriageRigConfig:
    """``config`` with every spring rate multiplied by ``scale`` (-).

    The physical substructure's stiffness ratio: the critical value of
    ``rig.stiffness_scale`` in a stability margin is the critical stiffness
    ratio of the physical part (for test C of section 5.3.4, the coupling
    stiffness from actuator to actuator, 1.02 kN/mm at 1).  Only the linear
    rates scale; damping, hardening, free play and hysteresis are kept.

    Raises
    ------
    ScenarioError
        ``rig.stiffness_scale`` not a positive finite number, or a
        configuration with no spring.
    """
    from dataclasses import replace

    if isinstance(scale, bool) or not isinstance(scale, (int, float)) \
            or not math.isfinite(scale) or not scale > 0:
        raise ScenarioError("rig.stiffness_scale", scale, "must be a number > 0")
    if not any(s is not None for s in config.springs):
        raise ScenarioError("rig.stiffness_scale", scale, f"rig {config.name} has no spring")
    springs = tuple(None if s is None else replace(s, stiffness_N_m=s.stiffness_N_m * scale)
                    for s in config.springs)
    return replace(config, springs=springs)


#: Named configurations for the scenario layer.
CONFIGS: dict[str, Callable[..., CarriageRigConfig]] = {
    "figure_3_6": figure_3_6,
    "preliminary_3_3": preliminary_3_3,
    "preliminary_3_3_emulated": preliminary_3_3_emulated,
    "test_a": test_a,
    "test_b": test_b,
    "test_c": test_c,
    "dof10_physical": dof10_physical,
    "three_carriage": three_carriage,
    "discrepancy_rig": discrepancy_rig,
}


def make_rig(name: str, *, meshes: bool = True, **kw):
    """Build the :class:`~vlab.rigs.carriage.CarriageRig` of a named configuration."""
    from vlab.rigs.carriage import CarriageRig

    if name not in CONFIGS:
        raise ScenarioError("rig.name", name, f"choose one of {sorted(CONFIGS)}")
    return CarriageRig(CONFIGS[name](**kw), meshes=meshes)
