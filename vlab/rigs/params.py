"""Configuration data of the three-carriage development rig (sections 3.2-3.3).

Every physical property is named once here, with its unit in the name and
its source in the reference thesis.  The dataclasses validate themselves and
raise :class:`vlab.core.ScenarioError` naming the offending key and value.

Values the thesis gives only in a figure (Figure 3.9: bearing friction and
viscous damping) are *assumed* defaults, marked as such below.  The bearing
friction and viscous damping of a carriage are proportional to its moving
mass (the bearing load): the 151 kg carriage of Table 6.2 gets that table's
180 N.s/m as its linear-viscous equivalent over the section 3.2.5 bearing
test (5, 50, 100, ..., 400 mm/s), split 1 N : 5 N.s/m between Coulomb
friction and viscous damping; the carriages of Table 4.3 (45-105 kg) then
average the "~100 N.s/m" of section 4.4.7 with their spring
(docs/actuator-calibration.md, "Section 4.2 stability edge").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vlab.core import ScenarioError
from vlab.core.checks import check_number

__all__ = [
    "DIE_SPRING_RATES_N_M",
    "CALIBRATED_STIFF_SPRING_N_M",
    "CARRIAGE_MASSES_KG",
    "EMPTY_CARRIAGE_MASS_KG",
    "BALLAST_PLATE_MASS_KG",
    "PISTON_MASS_KG",
    "PISTON_WITH_LOAD_CELL_MASS_KG",
    "LOAD_CELL_REACTING_MASS_KG",
    "SPRING_DAMPING_N_S_M",
    "BEARING_FRICTION_N",
    "BEARING_DAMPING_N_S_M",
    "BEARING_FRICTION_N_PER_KG",
    "BEARING_DAMPING_N_S_M_PER_KG",
    "BEARING_REFERENCE_MASS_KG",
    "BEARING_REFERENCE_LINEAR_N_S_M",
    "ACTUATOR_RATING_N",
    "CarriageSpec",
    "SpringSpec",
    "EndSpec",
    "CarriageRigConfig",
]

#: Nominal Bordignon die-spring rates, section 3.2.3.2 (23, 44, 62 N/mm).
DIE_SPRING_RATES_N_M = {"soft": 23.0e3, "medium": 44.0e3, "stiff": 62.0e3}
#: Calibrated rate of the welded stiff die spring, section 3.2.3.2 / Figure 3.7.
CALIBRATED_STIFF_SPRING_N_M = 65.2e3
#: Total moving masses of the three main carriage configurations, section 3.2.5.
CARRIAGE_MASSES_KG = (45.0, 85.0, 105.0)
#: Lightest moving carriage assembly (no ballast), section 3.2.5.
EMPTY_CARRIAGE_MASS_KG = 45.0
#: One ballast plate (45 -> 85 kg is two plates, 105 kg three), section 3.2.4.
BALLAST_PLATE_MASS_KG = 20.0
#: Piston rod of the 10 kN Instron actuator without load cell, section 3.1.1.
PISTON_MASS_KG = 7.0
#: Piston fitted with the load cell, section 3.1.1.
PISTON_WITH_LOAD_CELL_MASS_KG = 11.0
#: Dynamically reacting mass of the load cell, section 3.2.5.
LOAD_CELL_REACTING_MASS_KG = 0.23
#: Relative (spring) viscous damping per spring, Table 6.2.
SPRING_DAMPING_N_S_M = 10.0
#: Carriage of Table 6.2 whose bearings the table's absolute damping describes (DOF 11), kg.
BEARING_REFERENCE_MASS_KG = 151.0
#: Linear-viscous equivalent of those bearings over the section 3.2.5 test, Table 6.2.
BEARING_REFERENCE_LINEAR_N_S_M = 180.0
#: Coulomb friction per viscous damping of the bearings -- ASSUMED (Figure 3.9 not in the
#: text; 20 N with 100 N.s/m before the Section 4.2 recalibration), N per N.s/m.
_BEARING_FC_PER_C = 0.2
#: sum(v) / sum(v^2) over the section 3.2.5 test velocities (5, 50, ..., 400 mm/s), s/m:
#: the through-origin linear fit of ``F_c + c v`` is ``c + F_c * _BEARING_TEST_MOMENT``.
_BEARING_TEST_MOMENT = (0.005 + 0.05 * 36) / (0.005 ** 2 + 0.05 ** 2 * 204)
#: Bearing viscous damping per kg of carriage -- ASSUMED: the Table 6.2 reference carriage
#: has the linear equivalent 180 N.s/m (0.698 N.s/m per kg).
BEARING_DAMPING_N_S_M_PER_KG = BEARING_REFERENCE_LINEAR_N_S_M / (
    BEARING_REFERENCE_MASS_KG * (1.0 + _BEARING_FC_PER_C * _BEARING_TEST_MOMENT))
#: Bearing Coulomb friction per kg of carriage -- ASSUMED (0.140 N per kg).
BEARING_FRICTION_N_PER_KG = _BEARING_FC_PER_C * BEARING_DAMPING_N_S_M_PER_KG
#: Bearing Coulomb friction of the 45 kg empty carriage -- ASSUMED (6.3 N).
BEARING_FRICTION_N = BEARING_FRICTION_N_PER_KG * 45.0
#: Bearing viscous damping of the 45 kg empty carriage -- ASSUMED (31.4 N.s/m).
BEARING_DAMPING_N_S_M = BEARING_DAMPING_N_S_M_PER_KG * 45.0
#: Dynamic rating of the 10 kN actuators, Table 3.1.
ACTUATOR_RATING_N = 10.0e3

_END_KINDS = ("actuator", "fixed", "free")


_check_number = check_number  # the shared rule (vlab.core.checks)


@dataclass(frozen=True)
class CarriageSpec:
    """One carriage on its linear bearings (section 3.2.4-3.2.5).

    Parameters
    ----------
    mass_kg : float
        Total moving mass, kg.  From 45 kg up the carriage is the 45 kg
        empty assembly plus 20 kg ballast plates (the last one partial) as
        separate geoms; below 45 kg (e.g. the 35 kg of Figure 3.6) the
        carriage body itself carries the mass.
    friction_N : float or None
        Bearing Coulomb friction, N (MuJoCo ``frictionloss``); ``None``:
        :data:`BEARING_FRICTION_N_PER_KG` times ``mass_kg`` (assumed).
    damping_N_s_m : float or None
        Bearing (absolute) viscous damping, N.s/m (joint ``damping``);
        ``None``: :data:`BEARING_DAMPING_N_S_M_PER_KG` times ``mass_kg``
        (assumed).  The bearing load is the carriage's weight, so both scale
        with the moving mass.
    stop_gap_m : float or None
        ``None``: no stop.  A number adds a gapped spring stop between the
        carriage and the frame (the dead-zone gap of section 5.3.3): it
        pushes back with ``stop_stiffness_N_m`` once the carriage has
        travelled ``stop_gap_m`` from rest towards ``stop_side``.
    stop_stiffness_N_m : float
        Rate of the stop spring, N/m (> 0 with a stop).
    stop_side : int
        ``+1``: the stop closes when the carriage moves +x; ``-1``: -x;
        ``0``: both sides (a symmetric dead zone).
    """

    mass_kg: float = 45.0
    friction_N: float | None = None
    damping_N_s_m: float | None = None
    stop_gap_m: float | None = None
    stop_stiffness_N_m: float = 0.0
    stop_side: int = 1

    def __post_init__(self) -> None:
        _check_number("carriage.mass_kg", self.mass_kg, strict=True)
        if self.friction_N is None:
            object.__setattr__(self, "friction_N", BEARING_FRICTION_N_PER_KG * self.mass_kg)
        if self.damping_N_s_m is None:
            object.__setattr__(self, "damping_N_s_m", BEARING_DAMPING_N_S_M_PER_KG * self.mass_kg)
        _check_number("carriage.friction_N", self.friction_N)
        _check_number("carriage.damping_N_s_m", self.damping_N_s_m)
        _check_number("carriage.stop_stiffness_N_m", self.stop_stiffness_N_m)
        if self.stop_gap_m is not None:
            _check_number("carriage.stop_gap_m", self.stop_gap_m)
            _check_number("carriage.stop_stiffness_N_m", self.stop_stiffness_N_m, strict=True)
        if self.stop_side not in (-1, 0, 1):
            raise ScenarioError("carriage.stop_side", self.stop_side, "choose +1, -1 or 0 (both)")

    @property
    def ballast_kg(self) -> tuple[float, ...]:
        """Masses of the ballast plates, kg (empty for <= 45 kg)."""
        extra = self.mass_kg - EMPTY_CARRIAGE_MASS_KG
        plates: list[float] = []
        while extra > 1e-9:
            plates.append(min(BALLAST_PLATE_MASS_KG, extra))
            extra -= plates[-1]
        return tuple(plates)

    @property
    def body_mass_kg(self) -> float:
        """Mass of the carriage body without ballast plates, kg."""
        return min(self.mass_kg, EMPTY_CARRIAGE_MASS_KG)


@dataclass(frozen=True)
class SpringSpec:
    """A coil/die spring between two nodes of the chain (section 3.2.3.2).

    Parameters
    ----------
    stiffness_N_m : float
        Spring rate, N/m (> 0).  The catalogue rates are in
        :data:`DIE_SPRING_RATES_N_M`.
    damping_N_s_m : float
        Relative viscous damping of the spring, N.s/m.
    gap_m : float or None
        ``None`` for a normal spring working in tension and compression.  A
        number makes it the gapped spring of test B (section 5.3.3): it
        pushes only in compression, after the carriage has travelled
        ``gap_m`` towards the stationary platform.  Only allowed between a
        carriage and a fixed end.
    slider_friction_N : float
        Coulomb friction of the anti-buckling slider of the gapped spring, N
        (only with ``gap_m``).
    cubic_N_m3 : float
        Hardening term: tension ``k e + k3 e^3`` (MuJoCo tendon stiffness
        polynomial), N/m^3.
    backlash_m : float
        Total free play in the spring's end fittings, m: no elastic force
        while ``|e| < backlash_m / 2`` (MuJoCo dead-band ``springlength``).
    hysteresis_stiffness_N_m, hysteresis_slip_N : float
        A Jenkins (elastic - perfectly plastic) element in parallel with
        the spring: stiffness (N/m) up to the slip force (N), a Masing
        hysteresis loop (MuJoCo ``springyield`` tendon).  Both or neither.
    """

    stiffness_N_m: float
    damping_N_s_m: float = SPRING_DAMPING_N_S_M
    gap_m: float | None = None
    slider_friction_N: float = 0.0
    cubic_N_m3: float = 0.0
    backlash_m: float = 0.0
    hysteresis_stiffness_N_m: float = 0.0
    hysteresis_slip_N: float = 0.0

    def __post_init__(self) -> None:
        _check_number("spring.stiffness_N_m", self.stiffness_N_m, strict=True)
        _check_number("spring.damping_N_s_m", self.damping_N_s_m)
        if self.gap_m is not None:
            _check_number("spring.gap_m", self.gap_m)
        _check_number("spring.slider_friction_N", self.slider_friction_N)
        if self.slider_friction_N > 0 and self.gap_m is None:
            raise ScenarioError("spring.slider_friction_N", self.slider_friction_N,
                                "a slider exists only on a gapped spring (set gap_m)")
        _check_number("spring.cubic_N_m3", self.cubic_N_m3)
        _check_number("spring.backlash_m", self.backlash_m)
        _check_number("spring.hysteresis_stiffness_N_m", self.hysteresis_stiffness_N_m)
        _check_number("spring.hysteresis_slip_N", self.hysteresis_slip_N)
        if (self.hysteresis_stiffness_N_m > 0) != (self.hysteresis_slip_N > 0):
            raise ScenarioError("spring.hysteresis_slip_N", self.hysteresis_slip_N,
                                "give both hysteresis_stiffness_N_m and hysteresis_slip_N (> 0)")
        if self.gap_m is not None and self.nonlinear:
            raise ScenarioError("spring.gap_m", self.gap_m,
                                "a gapped spring takes no hardening, backlash or hysteresis")

    @property
    def nonlinear(self) -> bool:
        """True when hardening, backlash or hysteresis is switched on."""
        return bool(self.cubic_N_m3 > 0 or self.backlash_m > 0 or self.hysteresis_slip_N > 0)

    @classmethod
    def die(cls, rate: str = "stiff", *, calibrated: bool = True, **kw: float) -> SpringSpec:
        """A catalogue die spring (section 3.2.3.2).

        Parameters
        ----------
        rate : {"soft", "medium", "stiff"}
            23, 44 or 62 N/mm nominal.
        calibrated : bool
            For ``"stiff"``, use the calibrated 65.2 N/mm (Figure 3.7).
        """
        if rate not in DIE_SPRING_RATES_N_M:
            raise ScenarioError("spring.rate", rate,
                                f"choose one of {sorted(DIE_SPRING_RATES_N_M)}")
        k = DIE_SPRING_RATES_N_M[rate]
        if rate == "stiff" and calibrated:
            k = CALIBRATED_STIFF_SPRING_N_M
        return cls(stiffness_N_m=k, **kw)


@dataclass(frozen=True)
class EndSpec:
    """One end of the chain (Figure 3.4).

    Parameters
    ----------
    kind : {"actuator", "fixed", "free"}
        ``"actuator"``: a 10 kN actuator piston rod on its own slide joint,
        driven by :meth:`CarriageRig.apply_actuator_force` or prescribed
        kinematically; ``"fixed"``: a fixed support (or a locked actuator);
        ``"free"``: nothing (the end spring must be absent).
    load_cell : bool
        Actuator only: the piston carries the load cell (11 kg moving, of
        which 0.23 kg reacts on the specimen side) instead of the bare 7 kg
        piston.
    """

    kind: str = "actuator"
    load_cell: bool = True

    def __post_init__(self) -> None:
        if self.kind not in _END_KINDS:
            raise ScenarioError("end.kind", self.kind, f"choose one of {list(_END_KINDS)}")

    @property
    def rod_mass_kg(self) -> float:
        """Piston-rod body mass excluding the load-cell reacting mass, kg."""
        if not self.load_cell:
            return PISTON_MASS_KG
        return PISTON_WITH_LOAD_CELL_MASS_KG - LOAD_CELL_REACTING_MASS_KG


@dataclass(frozen=True)
class CarriageRigConfig:
    """A configuration of the in-line rig: ``end1 - s0 - c1 - s1 - ... - end2``.

    Parameters
    ----------
    carriages : tuple of CarriageSpec
        0 to 3 carriages in series (0 = spring tested against a fixed
        carriage, section 3.2.5).
    springs : tuple of SpringSpec or None
        ``len(carriages) + 1`` springs; ``springs[i]`` links node ``i`` to
        node ``i + 1`` where node 0 is end 1 and the last node is end 2.
        ``None`` means no spring there.
    ends : tuple of EndSpec
        End 1 (at -x) and end 2 (at +x).
    timestep_s : float
        MuJoCo physics step, s (default 0.1 ms).
    name : str
        Label used in the model and in messages.
    """

    carriages: tuple[CarriageSpec, ...]
    springs: tuple[SpringSpec | None, ...]
    ends: tuple[EndSpec, EndSpec] = field(default=(EndSpec(), EndSpec()))
    timestep_s: float = 1.0e-4
    name: str = "carriage_rig"

    def __post_init__(self) -> None:
        object.__setattr__(self, "carriages", tuple(self.carriages))
        object.__setattr__(self, "springs", tuple(self.springs))
        object.__setattr__(self, "ends", tuple(self.ends))
        n = len(self.carriages)
        if n > 3:
            raise ScenarioError("rig.carriages", n, "the rig has at most three carriages")
        for c in self.carriages:
            if not isinstance(c, CarriageSpec):
                raise ScenarioError("rig.carriages", c, "each carriage must be a CarriageSpec")
        if len(self.springs) != n + 1:
            raise ScenarioError("rig.springs", len(self.springs),
                                f"need {n + 1} springs (None for absent) for {n} carriages")
        if len(self.ends) != 2 or not all(isinstance(e, EndSpec) for e in self.ends):
            raise ScenarioError("rig.ends", self.ends, "need two EndSpec (end 1, end 2)")
        ts = _check_number("rig.timestep_s", self.timestep_s, strict=True)
        if ts > 1e-3:
            raise ScenarioError("rig.timestep_s", ts, "physics step must be <= 1 ms")
        for i, s in enumerate(self.springs):
            if s is None:
                continue
            if not isinstance(s, SpringSpec):
                raise ScenarioError(f"rig.springs[{i}]", s, "must be a SpringSpec or None")
            touches_free = (i == 0 and self.ends[0].kind == "free") or (
                i == n and self.ends[1].kind == "free")
            if touches_free:
                raise ScenarioError(f"rig.springs[{i}]", s, "a spring cannot end on a free end")
            if s.gap_m is not None:
                at_fixed = (i == 0 and self.ends[0].kind == "fixed" and n > 0) or (
                    i == n and self.ends[1].kind == "fixed" and n > 0)
                if not at_fixed:
                    raise ScenarioError(f"rig.springs[{i}].gap_m", s.gap_m,
                                        "a gapped spring must link a carriage to a fixed platform")
        if n == 0 and self.ends[0].kind != "actuator" and self.ends[1].kind != "actuator":
            raise ScenarioError("rig.ends", self.ends, "a rig without carriages needs an actuator")
