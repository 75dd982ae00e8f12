"""Servo-hydraulic actuator physics: servo-valve, oil chambers, seal friction.

The Oxford 10 kN actuators (section 3.1.1 of the reference): double-ended
piston, rod 44.5 mm, stroke +/-75 mm, +/-13 kN stall at 210 bar supply, oil
volume 115 cm^3, a Moog servo-valve rated 40 L/min.  The model is the
textbook valve-controlled symmetric cylinder (Merritt, *Hydraulic Control
Systems*, 1967, ch. 5):

* spool: second order, ``x_v'' = w_v^2 (u - x_v) - 2 z_v w_v x_v'``
  (``u`` the normalised valve drive, ``|x_v| <= 1``);
* orifice flow ``Q = K_v x_v sqrt(dp)`` through each metering land, with
  ``K_v`` sized from the rated flow at the rated valve drop (70 bar, i.e.
  35 bar per land), plus laminar leakage across the piston ``C_l (p1 - p2)``;
* chambers ``p1' = beta / V1 (Q1 - A v - C_l (p1 - p2))`` and
  ``p2' = beta / V2 (-Q2 + A v + C_l (p1 - p2))``,
  ``V1,2 = V0 +/- A x``, so the oil column stiffness at mid-stroke is
  ``k_h = 4 beta A^2 / V_t``;
* hydraulic force ``A (p1 - p2)``; seal friction: Coulomb (MuJoCo joint
  ``frictionloss`` on the piston, so sticking is exact) plus a Stribeck
  excess ``(F_s - F_c) exp(-(v / v_s)^2)`` and a viscous term.

The effective bulk modulus is not a datum: it is pinned by the three
measured oil-column frequencies of section 3.1.1 (130 Hz bare piston,
99 Hz with 9 kg, 38 Hz with about 120 kg added, piston with load cell
11 kg), see :func:`fit_oil_column_stiffness`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vlab.core.checks import check_number
from vlab.core.errors import ScenarioError

__all__ = [
    "OIL_COLUMN_MEASUREMENTS",
    "STROKE_M",
    "ActuatorParams",
    "HydraulicActuator",
    "fit_oil_column_stiffness",
]

BAR = 1.0e5

#: Stroke of the 10 kN actuators, +/-75 mm (section 3.1.1, Table 3.1 of the reference): the
#: one definition (piston travel, LVDT full scale, stroke interlock and abort defaults).
STROKE_M = 0.075

#: (added mass kg, natural frequency Hz) measured with the 11 kg piston + load
#: cell, section 3.1.1 ("about 130 Hz" for no added mass is the author's estimate).
OIL_COLUMN_MEASUREMENTS = ((0.0, 130.0), (9.0, 99.0), (120.0, 38.0))
PISTON_WITH_LOAD_CELL_KG = 11.0


def fit_oil_column_stiffness(
    measurements=OIL_COLUMN_MEASUREMENTS, piston_kg: float = PISTON_WITH_LOAD_CELL_KG
) -> float:
    """Oil-column stiffness (N/m) that best explains measured natural frequencies.

    Least squares on the relative frequency error of ``f = sqrt(k/m) / 2 pi``
    with ``m = piston_kg + added``; for the three points of section 3.1.1
    the fit gives about 7.5 MN/m (131, 97, 38.1 Hz).
    """
    m = np.array([piston_kg + a for a, _ in measurements])
    w = 2 * np.pi * np.array([f for _, f in measurements])
    # minimise sum((sqrt(k/m)/w - 1)^2) over s = sqrt(k): linear in s
    a = 1.0 / (np.sqrt(m) * w)
    s = float(np.sum(a) / np.sum(a * a))
    return s * s


@dataclass(frozen=True)
class ActuatorParams:
    """Physical parameters of one servo-hydraulic actuator (SI units).

    Attributes
    ----------
    rod_diameter_m : float
        Piston rod diameter (44.5 mm, section 3.1.1).
    stall_force_N : float
        Stall rating at supply pressure (13 kN); sizes the annulus area
        ``A = stall / p_s`` and hence the bore.
    supply_pressure_Pa, return_pressure_Pa : float
        210 bar supply, return taken as 0 (gauge).
    stroke_m : float
        +/-75 mm.
    oil_volume_m3 : float
        Total oil volume between valve and piston (115 cm^3).
    bulk_modulus_Pa : float or None
        Effective bulk modulus; ``None`` pins it to the measured oil-column
        frequencies (:func:`fit_oil_column_stiffness`).
    valve_rated_flow_m3_s : float
        Rated flow, 40 L/min, at ``valve_rated_drop_Pa`` (70 bar, both lands).
    valve_bandwidth_hz, valve_damping_ratio : float
        Spool dynamics (second order); 200 Hz, 0.7 by default (assumed: a
        40 L/min Moog series-760 class valve).
    leakage_m3_s_Pa : float
        Laminar cross-piston leakage coefficient (assumed 2e-13 m^3/(s Pa),
        i.e. 0.25 L/min at 210 bar).
    seal_coulomb_N, seal_static_N, stribeck_velocity_m_s, seal_viscous_N_s_m : float
        Seal friction: Coulomb level, break-away (static) level, Stribeck
        velocity and viscous coefficient (assumed 60 N, 120 N, 5 mm/s,
        200 N s/m; they produce the peak delays of Figure 4.3).
    max_velocity_m_s : float
        Manufacturer's maximum piston velocity (1.67 m/s), used by the interlock.
    """

    rod_diameter_m: float = 0.0445
    stall_force_N: float = 13.0e3
    supply_pressure_Pa: float = 210.0 * BAR
    return_pressure_Pa: float = 0.0
    stroke_m: float = STROKE_M
    oil_volume_m3: float = 115.0e-6
    bulk_modulus_Pa: float | None = None
    valve_rated_flow_m3_s: float = 40.0e-3 / 60.0
    valve_rated_drop_Pa: float = 70.0 * BAR
    valve_bandwidth_hz: float = 200.0
    valve_damping_ratio: float = 0.7
    leakage_m3_s_Pa: float = 2.0e-13
    seal_coulomb_N: float = 60.0
    seal_static_N: float = 120.0
    stribeck_velocity_m_s: float = 0.005
    seal_viscous_N_s_m: float = 200.0
    max_velocity_m_s: float = 1.67

    def __post_init__(self) -> None:
        for key in (
            "rod_diameter_m",
            "stall_force_N",
            "supply_pressure_Pa",
            "stroke_m",
            "oil_volume_m3",
            "valve_rated_flow_m3_s",
            "valve_rated_drop_Pa",
            "valve_bandwidth_hz",
            "valve_damping_ratio",
            "stribeck_velocity_m_s",
            "max_velocity_m_s",
        ):
            check_number(f"actuator.{key}", getattr(self, key), strict=True)
        for key in ("leakage_m3_s_Pa", "seal_coulomb_N", "seal_static_N", "seal_viscous_N_s_m"):
            check_number(f"actuator.{key}", getattr(self, key))
        check_number("actuator.return_pressure_Pa", self.return_pressure_Pa)
        if self.return_pressure_Pa >= self.supply_pressure_Pa:
            raise ScenarioError(
                "actuator.return_pressure_Pa", self.return_pressure_Pa, "must be below supply"
            )
        if self.bulk_modulus_Pa is not None:
            check_number("actuator.bulk_modulus_Pa", self.bulk_modulus_Pa, strict=True)
        if self.seal_static_N < self.seal_coulomb_N:
            raise ScenarioError(
                "actuator.seal_static_N", self.seal_static_N, "must be >= seal_coulomb_N"
            )
        if self.area_m2 * self.stroke_m >= self.oil_volume_m3 / 2:
            raise ScenarioError(
                "actuator.oil_volume_m3", self.oil_volume_m3, "too small for the swept volume"
            )

    # -------------------------------------------------------------- derived
    @property
    def area_m2(self) -> float:
        """Annulus (effective piston) area ``A = stall / (p_s - p_r)``, m^2."""
        return self.stall_force_N / (self.supply_pressure_Pa - self.return_pressure_Pa)

    @property
    def bore_m(self) -> float:
        """Cylinder bore implied by the area and rod, m (about 52.6 mm)."""
        return math.sqrt(4 * self.area_m2 / math.pi + self.rod_diameter_m**2)

    @property
    def effective_bulk_modulus_Pa(self) -> float:
        """``beta``: given, or pinned by the measured oil-column frequencies."""
        if self.bulk_modulus_Pa is not None:
            return float(self.bulk_modulus_Pa)
        return fit_oil_column_stiffness() * self.oil_volume_m3 / (4 * self.area_m2**2)

    @property
    def oil_column_stiffness_N_m(self) -> float:
        """``k_h = 4 beta A^2 / V_t`` at mid-stroke, N/m."""
        return 4 * self.effective_bulk_modulus_Pa * self.area_m2**2 / self.oil_volume_m3

    def oil_column_frequency_hz(self, moving_mass_kg: float) -> float:
        """Natural frequency of the oil column with ``moving_mass_kg`` on it, Hz."""
        return math.sqrt(self.oil_column_stiffness_N_m / moving_mass_kg) / (2 * math.pi)

    @property
    def valve_coefficient(self) -> float:
        """Valve ``K_v`` of ``Q = K_v x_v sqrt(dp_land)``, m^3/(s sqrt(Pa)), 35 bar per land."""
        return self.valve_rated_flow_m3_s / math.sqrt(0.5 * self.valve_rated_drop_Pa)

    @property
    def no_load_velocity_m_s(self) -> float:
        """Piston velocity with the valve fully open and no load, m/s."""
        dp = 0.5 * (self.supply_pressure_Pa - self.return_pressure_Pa)
        return self.valve_coefficient * math.sqrt(dp) / self.area_m2


class HydraulicActuator:
    """State and time stepping of one valve-controlled cylinder.

    Pure Python floats on the hot path (it runs twice per 0.2 ms sub-step).

    Parameters
    ----------
    params : ActuatorParams
    dt_s : float
        Physics step (s), the MuJoCo timestep.
    """

    __slots__ = (
        "p",
        "dt",
        "A",
        "beta",
        "V0",
        "Kv",
        "Cl",
        "ps",
        "pr",
        "dp_lin",
        "_phi",
        "_gam",
        "xv",
        "vv",
        "p1",
        "p2",
        "f_stribeck",
        "vs",
        "c_seal",
        "_k",
    )

    def __init__(self, params: ActuatorParams, dt_s: float) -> None:
        self.p = params
        self.dt = float(dt_s)
        self.A = params.area_m2
        self.beta = params.effective_bulk_modulus_Pa
        self.V0 = 0.5 * params.oil_volume_m3
        self.Kv = params.valve_coefficient
        self.Cl = params.leakage_m3_s_Pa
        self.ps = params.supply_pressure_Pa
        self.pr = params.return_pressure_Pa
        self.dp_lin = 0.2 * BAR  # below this the orifice law is linearised (no infinite gain)
        w = 2 * math.pi * params.valve_bandwidth_hz
        z = params.valve_damping_ratio
        # exact zero-order-hold discretisation of the spool: [x, v]' = F [x, v] + G u
        from scipy.linalg import expm

        F = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
        G = np.array([0.0, w * w])
        Mx = np.zeros((3, 3))
        Mx[:2, :2] = F * self.dt
        Mx[:2, 2] = G * self.dt
        E = expm(Mx)
        self._phi = tuple(float(v) for v in E[:2, :2].ravel())
        self._gam = (float(E[0, 2]), float(E[1, 2]))
        self.f_stribeck = params.seal_static_N - params.seal_coulomb_N
        self.vs = params.stribeck_velocity_m_s
        self.c_seal = params.seal_viscous_N_s_m
        self._k = (*self._phi, *self._gam, self.Kv, self.ps, self.pr, self.A, self.Cl,
                   self.beta * self.dt, self.V0, 1.0 / math.sqrt(self.dp_lin), self.dp_lin,
                   self.f_stribeck, self.vs, self.c_seal)
        self.reset()

    def reset(self, load_N: float = 0.0) -> None:
        """Spool at null, chambers at the pressures that hold ``load_N`` (N, +x)."""
        self.xv = 0.0
        self.vv = 0.0
        mid = 0.5 * (self.ps + self.pr)
        dp = load_N / self.A
        self.p1 = min(max(mid + 0.5 * dp, self.pr), self.ps)
        self.p2 = min(max(mid - 0.5 * dp, self.pr), self.ps)

    def _orifice(self, dp: float) -> tuple[float, float]:
        """``sqrt`` law with a linear region: returns (value, d value / d dp)."""
        if dp >= self.dp_lin:
            s = math.sqrt(dp)
            return s, 0.5 / s
        if dp <= -self.dp_lin:
            s = math.sqrt(-dp)
            return -s, 0.5 / s
        k = 1.0 / math.sqrt(self.dp_lin)
        return dp * k, k

    def step(self, u: float, x: float, v: float) -> float:
        """One physics step: valve drive ``u`` (-1..1), piston at ``x`` (m) moving at ``v`` (m/s).

        The fast path of :meth:`step_reference` (same equations, constants
        bound to locals, the orifice law inlined); a test checks they agree.
        Returns the net force on the piston (N, +x).
        """
        (p00, p01, p10, p11, g0, g1_, Kv, ps, pr, A, Cl, bdt, V0, kl, dpl,
         fst, vs, cs) = self._k
        xv0, vv0 = self.xv, self.vv
        xv = p00 * xv0 + p01 * vv0 + g0 * u
        vv = p10 * xv0 + p11 * vv0 + g1_ * u
        if xv > 1.0:
            xv, vv = 1.0, 0.0
        elif xv < -1.0:
            xv, vv = -1.0, 0.0
        self.xv, self.vv = xv, vv
        p1, p2 = self.p1, self.p2
        if xv >= 0.0:
            a, b = ps - p1, p2 - pr
            sgn = 1.0
        else:
            a, b = p1 - pr, ps - p2
            sgn = -1.0
        # sqrt law, linear within +/- dp_lin: value s and slope d
        if a >= dpl:
            s1 = math.sqrt(a)
            d1 = 0.5 / s1
        elif a <= -dpl:
            s1 = -math.sqrt(-a)
            d1 = -0.5 / s1
        else:
            s1, d1 = a * kl, kl
        if b >= dpl:
            s2 = math.sqrt(b)
            d2 = 0.5 / s2
        elif b <= -dpl:
            s2 = -math.sqrt(-b)
            d2 = -0.5 / s2
        else:
            s2, d2 = b * kl, kl
        kx = Kv * xv
        q1, q2 = kx * s1, kx * s2
        g1, g2 = sgn * kx * d1, sgn * kx * d2
        Av = A * v
        leak = Cl * (p1 - p2)
        c1 = bdt / (V0 + A * x)
        c2 = bdt / (V0 - A * x)
        p1 = p1 + c1 * (q1 - Av - leak) / (1.0 + c1 * (g1 + Cl))
        p2 = p2 + c2 * (-q2 + Av + leak) / (1.0 + c2 * (g2 + Cl))
        p1 = pr if p1 < pr else (ps if p1 > ps else p1)
        p2 = pr if p2 < pr else (ps if p2 > ps else p2)
        self.p1, self.p2 = p1, p2
        r = v / vs
        return A * (p1 - p2) - fst * math.exp(-r * r) * math.tanh(4.0 * r) - cs * v

    def step_reference(self, u: float, x: float, v: float) -> float:
        """One physics step, written plainly (the reference for :meth:`step`).

        Returns the net force on the piston (N, +x): hydraulic force minus
        the Stribeck excess and viscous seal friction (the Coulomb part is
        MuJoCo's joint ``frictionloss``).
        """
        # spool (exact ZOH), position limited by the valve body
        p00, p01, p10, p11 = self._phi
        xv = p00 * self.xv + p01 * self.vv + self._gam[0] * u
        vv = p10 * self.xv + p11 * self.vv + self._gam[1] * u
        if xv > 1.0:
            xv, vv = 1.0, 0.0
        elif xv < -1.0:
            xv, vv = -1.0, 0.0
        self.xv, self.vv = xv, vv
        # orifice flows (into chamber 1, out of chamber 2) and their pressure derivatives
        Kv, p1, p2 = self.Kv, self.p1, self.p2
        if xv >= 0.0:
            s1, d1 = self._orifice(self.ps - p1)
            s2, d2 = self._orifice(p2 - self.pr)
            q1, g1 = Kv * xv * s1, Kv * xv * d1  # g = -dQ/dp of the chamber
            q2, g2 = Kv * xv * s2, Kv * xv * d2
        else:
            s1, d1 = self._orifice(p1 - self.pr)
            s2, d2 = self._orifice(self.ps - p2)
            q1, g1 = Kv * xv * s1, -Kv * xv * d1
            q2, g2 = Kv * xv * s2, -Kv * xv * d2
        Av = self.A * v
        leak = self.Cl * (p1 - p2)
        c1 = self.beta * self.dt / (self.V0 + self.A * x)
        c2 = self.beta * self.dt / (self.V0 - self.A * x)
        # linearly implicit Euler on each chamber (stable whatever the orifice gain)
        p1 = p1 + c1 * (q1 - Av - leak) / (1.0 + c1 * (g1 + self.Cl))
        p2 = p2 + c2 * (-q2 + Av + leak) / (1.0 + c2 * (g2 + self.Cl))
        lo, hi = self.pr, self.ps
        self.p1 = lo if p1 < lo else (hi if p1 > hi else p1)
        self.p2 = lo if p2 < lo else (hi if p2 > hi else p2)
        f = self.A * (self.p1 - self.p2)
        # Stribeck excess over the Coulomb level, smoothed through zero velocity
        r = v / self.vs
        f -= self.f_stribeck * math.exp(-r * r) * math.tanh(4.0 * r) + self.c_seal * v
        return f

    @property
    def hydraulic_force_N(self) -> float:
        """``A (p1 - p2)``, N."""
        return self.A * (self.p1 - self.p2)
