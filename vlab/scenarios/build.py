"""Turn a validated :class:`~vlab.scenarios.loader.Scenario` into a runnable experiment.

This is the one place that knows how scenario keys map onto the layers:
numerical model and integrator, plant, excitation, compensation, safety,
and the executive that joins them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vlab.core.clocks import Clocks
from vlab.core.errors import ScenarioError
from vlab.hybrid.excitation import SineSweep, TriangleWave, load_ground_motion
from vlab.hybrid.executive import Compensation, HybridExecutive, RunResult, SafetyLimits
from vlab.hybrid.openloop import OffsetCommand, OpenLoopTest
from vlab.numerical.model import StructuralModel
from vlab.scenarios.loader import Scenario
from vlab.scenarios.mujoco_plant import build_mujoco_plant
from vlab.transfer.plants import IdealPlant, LinearPhysicalSubstructure, NoPlant, physical_chain

__all__ = [
    "Experiment",
    "build_experiment",
    "build_numerical",
    "build_open_loop",
    "build_physical",
]

PLANTS = ("mujoco", "ideal", "none")


@dataclass
class Experiment:
    """Everything needed to run one scenario."""

    scenario: Scenario
    executive: HybridExecutive
    clocks: Clocks
    duration_s: float
    integrator_name: str
    plant_name: str
    compensation: Compensation
    actuator_names: list[str]
    dof_names: list[str]
    notes: dict[str, Any] = field(default_factory=dict)

    def summary_extra(self, result: RunResult) -> dict[str, Any]:
        """Scenario-specific summary entries (peak numerical response)."""
        disp = result.main_disp_m
        peak = float(np.max(np.abs(disp))) if disp.size and np.all(np.isfinite(disp)) else None
        return {"numerical": {"n_dof": len(self.dof_names), "peak_disp_m": peak}, **self.notes}


def _num(sc: Scenario, key: str, *, positive: bool = True, minimum: float | None = None) -> float:
    val = float(sc.require(key))
    if positive and not val > 0:
        raise ScenarioError(key, sc.require(key), "must be > 0")
    if minimum is not None and val < minimum:
        raise ScenarioError(key, sc.require(key), f"must be >= {minimum:g}")
    return val


def build_numerical(sc: Scenario) -> tuple[StructuralModel, Any]:
    """Numerical substructure of the scenario; returns ``(model, extra)``.

    ``extra`` is the emulated-system description for ``emulated-mdof``
    (with the physical part), else ``None``.
    """
    from vlab.numerical import builders

    kind = sc.require("numerical.model")
    if kind == "emulated-mdof":
        nonlinear = bool(sc.get("numerical.nonlinear", True))
        n = sc.get("numerical.n_dof", 10)
        if n < 1:
            raise ScenarioError("numerical.n_dof", n, "must be >= 1")
        vals = {}
        for key, default in (
            ("top_mass_kg", 150.0),
            ("mass_kg", 150.0),
            ("spring_N_mm", 250.0),
            ("yield_kN", 2.0),
        ):
            full = f"numerical.{key}"
            vals[key] = float(sc.get(full, default))
            if not vals[key] > 0:
                raise ScenarioError(full, sc.get(full, default), "must be > 0")
        for key, default in (("spring_damping_N_s_m", 10.0), ("absolute_damping_N_s_m", 180.0)):
            full = f"numerical.{key}"
            vals[key] = float(sc.get(full, default))
            if vals[key] < 0:
                raise ScenarioError(full, sc.get(full, default), "damping must be >= 0")
        delta = float(sc.get("numerical.hardening_ratio", 0.5))
        if not 0.0 <= delta < 1.0:
            raise ScenarioError("numerical.hardening_ratio", delta, "must be in [0, 1)")
        em = builders.emulated_mdof(
            n,
            vals["top_mass_kg"],
            mass_kg=vals["mass_kg"],
            spring_N_m=vals["spring_N_mm"] * 1e3,
            yield_force_N=vals["yield_kN"] * 1e3 if nonlinear else None,
            hardening_ratio=delta,
            relative_damping_N_s_m=vals["spring_damping_N_s_m"],
            absolute_damping_N_s_m=vals["absolute_damping_N_s_m"],
        )
        return em.numerical, em
    if kind == "chain":
        masses = sc.require("numerical.masses_kg")
        springs = [float(k) * 1e3 for k in sc.require("numerical.springs_N_mm")]
        model = builders.chain(
            masses,
            springs,
            **_chain_ends(sc, len(masses), len(springs)),  # chapter 5 block below
            relative_damping_N_s_m=float(sc.get("numerical.spring_damping_N_s_m", 0.0)),
            absolute_damping_N_s_m=float(sc.get("numerical.absolute_damping_N_s_m", 0.0)),
            interface_dofs=sc.get("numerical.interface_dofs", [len(masses) - 1]),
        )
        return model, None
    if kind == "matrices":
        masses = sc.require("numerical.masses_kg")
        n = len(masses)
        K = sc.require("numerical.stiffness_N_m")
        C = sc.get("numerical.damping_N_s_m", [[0.0] * n for _ in range(n)])
        try:
            Karr = np.array(K, dtype=float)
            Carr = np.array(C, dtype=float)
            marr = np.array(masses, dtype=float)
        except (TypeError, ValueError):
            raise ScenarioError(
                "numerical.stiffness_N_m", K, "must be a matrix of numbers"
            ) from None
        try:
            model = StructuralModel(
                marr, Carr, Karr, interface_dofs=sc.get("numerical.interface_dofs", [n - 1])
            )
        except ScenarioError as exc:
            raise ScenarioError(f"numerical.{exc.key}", exc.value, exc.reason) from None
        return model, None
    if kind == "building-20storey":
        from vlab.numerical import buildings

        scale = float(sc.get("numerical.scale", 0.4))
        if not 0 < scale <= 1:
            raise ScenarioError("numerical.scale", sc.get("numerical.scale"), "must be in (0, 1]")
        plant = sc.require("plant")
        if plant not in ("none", "mujoco"):
            raise ScenarioError(
                "plant", plant, "building-20storey runs with plant=none or mujoco (column rig)"
            )
        building = buildings.building_20storey(
            scale=scale, tmd=bool(sc.get("numerical.tmd", False))
        )
        if plant == "mujoco":
            # section 7.2.1: storeys 1-2 of one column are the MuJoCo column rig (40 % specimen);
            # the numerical part lacks their four columns, interface DOFs = floors 1 and 2
            if abs(scale - 0.4) > 1e-12:
                raise ScenarioError("numerical.scale", scale, "the column rig is the 40 % model")
            return building.numerical, None
        return building.full, None
    raise ScenarioError(
        "numerical.model",
        kind,
        "unknown model; choose emulated-mdof, chain, matrices or building-20storey",
    )


def build_physical(sc: Scenario, emulated: Any) -> LinearPhysicalSubstructure:
    """Numerical model of the physical substructure for the ``ideal`` plant."""
    if (
        sc.get("physical.masses_kg") is None
        and sc.get("physical.springs_N_mm") is None
        and emulated is not None
    ):
        ph = emulated.physical
        return physical_chain(
            [ph.mass_kg],
            [ph.k_interface_N_m, ph.k_base_N_m],
            spring_damping_N_s_m=[ph.c_interface_N_s_m, ph.c_base_N_s_m],
            absolute_damping_N_s_m=ph.c_absolute_N_s_m,
            force_scale=float(sc.get("physical.force_scale", 1.0)),
        )
    kind = sc.get("physical.model", "chain")
    if kind != "chain":
        raise ScenarioError("physical.model", kind, "unknown physical model; choose chain")
    masses = sc.get("physical.masses_kg", [])
    springs = sc.require("physical.springs_N_mm")
    try:
        springs_N_m = [float(k) * 1e3 for k in springs]
    except (TypeError, ValueError):
        raise ScenarioError("physical.springs_N_mm", springs, "must be a list of numbers") from None
    return physical_chain(
        masses,
        springs_N_m,
        spring_damping_N_s_m=float(sc.get("physical.spring_damping_N_s_m", 0.0)),
        absolute_damping_N_s_m=float(sc.get("physical.absolute_damping_N_s_m", 0.0)),
        force_scale=float(sc.get("physical.force_scale", 1.0)),
    )


def build_experiment(sc: Scenario) -> Experiment:
    """Build the :class:`Experiment` of a scenario (raises ScenarioError on bad input)."""
    from vlab.numerical.integrators import make_integrator

    clocks = Clocks.from_ms(sc.require("main_step_ms"), sc.require("sub_step_ms"))
    duration = _num(sc, "duration_s")
    plant_name = sc.require("plant")
    if plant_name not in PLANTS:
        raise ScenarioError("plant", plant_name, f"unknown plant; choose one of {list(PLANTS)}")
    experiment = sc.get("experiment", "hybrid")
    if experiment == "open-loop":
        return build_open_loop(sc, clocks, duration)
    if experiment != "hybrid":
        raise ScenarioError("experiment", experiment, "choose hybrid or open-loop")
    model, emulated = build_numerical(sc)
    if model.n_interface == 0 and plant_name != "none":
        raise ScenarioError(
            "numerical.interface_dofs", [], "a hybrid plant needs at least one interface DOF"
        )

    kind = sc.require("excitation.kind")
    applied = sc.get("excitation.applied_to", "physical" if kind == "sine-sweep" else "numerical")
    support_motion = None
    ground = None
    if kind == "sine-sweep":
        sweep = SineSweep(
            float(sc.require("excitation.amplitude_mm")) * 1e-3,
            float(sc.get("excitation.f_start_hz", 0.0)),
            float(sc.require("excitation.f_end_hz")),
            duration,
        )
        if applied == "physical":
            if plant_name == "none":
                raise ScenarioError(
                    "excitation.applied_to",
                    applied,
                    "plant 'none' has no physical substructure to excite",
                )
            support_motion = sweep
        elif applied == "numerical":
            if not model.moving_supports:
                raise ScenarioError(
                    "excitation.applied_to", applied, "the numerical model has no moving support"
                )
            support_motion = sweep
        else:
            raise ScenarioError("excitation.applied_to", applied, "choose physical or numerical")
    elif kind == "ground-motion":
        ground = load_ground_motion(
            sc.get("excitation.record", "elcentro_1940_ns_peer"),
            float(sc.get("excitation.scale", 1.0)),
        )
    elif kind != "none":
        raise ScenarioError("excitation.kind", kind, "choose none, sine-sweep or ground-motion")

    physical = None
    notes: dict[str, Any] = {}
    K_phys = C_phys = None
    if plant_name == "mujoco":
        plant, info = build_mujoco_plant(
            sc,
            clocks.sub_step_s,
            model.n_interface,
            support_motion if applied == "physical" else None,
            force_scale=float(sc.get("physical.force_scale", 1.0)),
        )
        K_phys, C_phys = info.pop("K_N_m"), info.pop("C_N_s_m")
        notes["rig"] = info
    elif plant_name == "ideal":
        physical = build_physical(sc, emulated)
        if physical.n_u != model.n_interface:
            raise ScenarioError(
                "physical.model",
                physical.n_u,
                f"interface size differs from the numerical one ({model.n_interface})",
            )
        plant = IdealPlant(
            physical, clocks.sub_step_s, support_motion if applied == "physical" else None
        )
    else:
        plant = NoPlant(model.n_interface, clocks.sub_step_s)

    params: dict[str, Any] = {}
    if sc.get("alpha") is not None:
        params["alpha"] = float(sc.get("alpha"))
    if sc.get("eos_gain") is not None:
        params["eos_gain"] = float(sc.get("eos_gain"))
    name = sc.require("integrator")
    if physical is not None:
        # the direct interface spring governs the high-frequency coupling seen by the scheme
        K_phys = physical.force_scale * physical.K[: physical.n_u, : physical.n_u]
        C_phys = physical.interface_damping()
    integ = make_integrator(
        name,
        model,
        clocks.main_step_s,
        substeps=clocks.substeps_per_main,
        physical_stiffness_N_m=K_phys,
        physical_damping_N_s_m=C_phys,
        **params,
    )

    n = model.n_dof
    if ground is not None:

        def external_force(t: float) -> np.ndarray:
            return model.ground_force(ground(t))
    elif support_motion is not None and applied == "numerical":
        external_force = _support_excitation(sc, model, support_motion, duration)
    else:

        def external_force(t: float) -> np.ndarray:
            return np.zeros(n)

    comp_table = {
        k.split(".", 1)[1]: v
        for k, v in sc.values.items()
        if k.startswith("compensation.") and k.count(".") == 1
    }
    for k in ("predictor", "estimator", "delay_ms", "amplitude_factor"):
        comp_table.pop(k, None)
    comp = Compensation(
        predictor=sc.require("compensation.predictor"),
        estimator=sc.require("compensation.estimator"),
        delay_s=float(sc.require("compensation.delay_ms")) * 1e-3,
        amplitude_factor=float(sc.require("compensation.amplitude_factor")),
        params=comp_table,
    )
    safety = SafetyLimits(
        stroke_m=float(sc.get("safety.stroke_mm", 75.0)) * 1e-3,
        max_displacement_m=float(sc.get("safety.max_displacement_m", 5.0)),
        check_stroke=plant_name != "none",
    )
    from vlab.hybrid.executive import TaskSettings  # tasks.*: section 6.2 task timing

    extra_us = sc.get("tasks.substep_extra_us")
    tasks = TaskSettings(
        cost_model=sc.get("tasks.cost_model", "none"),
        cost_scale=sc.get("tasks.cost_scale", 1.0),
        substep_extra_s=None if extra_us is None else float(extra_us) * 1e-6,
        generator=sc.get("tasks.generator", "continuity"),
        decay_substeps=sc.get("tasks.decay_substeps"),
    )
    exe = HybridExecutive(integ, plant, clocks, external_force, comp, safety, tasks)
    actuators = [f"act{i + 1}" for i in range(model.n_interface)]
    return Experiment(
        scenario=sc,
        executive=exe,
        clocks=clocks,
        duration_s=duration,
        integrator_name=name,
        plant_name=plant_name,
        compensation=comp,
        actuator_names=actuators if plant_name != "mujoco" else notes["rig"]["interface"],
        dof_names=list(model.dof_names),
        notes=notes,
    )


def _open_loop_waveform(sc: Scenario, section: str, length_s: float):
    kind = sc.require(f"{section}.kind")
    if kind == "sine-sweep":
        return SineSweep(
            float(sc.require(f"{section}.amplitude_mm")) * 1e-3,
            float(sc.get(f"{section}.f_start_hz", 0.0)),
            float(sc.require(f"{section}.f_end_hz")),
            length_s,
        )
    if kind == "triangle":
        return TriangleWave(
            float(sc.require(f"{section}.amplitude_mm")) * 1e-3,
            float(sc.require(f"{section}.frequency_hz")),
            length_s,
        )
    raise ScenarioError(f"{section}.kind", kind, "an open-loop test needs sine-sweep or triangle")


def build_open_loop(sc: Scenario, clocks: Clocks, duration: float) -> Experiment:
    """``experiment = "open-loop"``: the excitation sweep straight to the actuators.

    The Chapter 4 characterisation tests: no numerical substructure; every
    ``rig.interface`` actuator follows the sine sweep ``excitation.*``
    (desired output = command) on the MuJoCo plant.
    """
    if sc.require("plant") != "mujoco":
        raise ScenarioError("plant", sc.require("plant"), "an open-loop test needs plant=mujoco")
    offset = float(sc.get("excitation.offset_mm", 0.0)) * 1e-3
    ramp = float(sc.get("excitation.ramp_s", 1.0 if offset else 0.0))
    if not 0.0 <= ramp < duration:
        raise ScenarioError("excitation.ramp_s", ramp, f"must be in [0, duration_s = {duration:g})")
    if offset and ramp == 0.0:
        raise ScenarioError("excitation.ramp_s", ramp, "an offset needs a ramp time > 0 s")
    wave = _open_loop_waveform(sc, "excitation", duration - ramp)
    interface = sc.get("rig.interface", ["act1"])
    n_if = len(interface) if isinstance(interface, list) else 0
    drives = {}
    opp = sc.get("opposition.actuator")
    if opp is not None:
        opp_wave = SineSweep(
            float(sc.require("opposition.amplitude_mm")) * 1e-3,
            float(sc.get("opposition.f_start_hz", 0.0)),
            float(sc.require("opposition.f_end_hz")),
            duration - ramp,
        )
        drives[opp] = OffsetCommand(opp_wave, 0.0, ramp)
    plant, info = build_mujoco_plant(sc, clocks.sub_step_s, n_if, None, drives=drives)
    info.pop("K_N_m")
    info.pop("C_N_s_m")
    cmd = [OffsetCommand(wave, offset, ramp)] * n_if
    test = OpenLoopTest(plant, cmd, clocks.sub_step_s)
    comp = Compensation(predictor="none", estimator="constant")
    info.update({"experiment": "open-loop", "centre_m": offset, "waveform_start_s": ramp})
    return Experiment(
        scenario=sc,
        executive=test,
        clocks=clocks,
        duration_s=duration,
        integrator_name="none",
        plant_name="mujoco",
        compensation=comp,
        actuator_names=list(interface),
        dof_names=[],
        notes={"rig": info},
    )


# ---- chapter 5 scenarios (sections 5.3.2-5.3.4): chain ends and per-support sweeps ----
# Tests A/B/C and the section 3.3/4.2 tests excite the numerical substructure
# through moving supports (Figures 3.10, 5.2, 5.5, 5.7).  Keys:
#   numerical.left / numerical.right  chain end: free | fixed | moving (default:
#       left free, right free with n-1 springs or fixed with n springs)
#   excitation.support_f_end_hz       one sweep end frequency per moving support,
#       in model order (test C: g1 0-3 Hz, g2 0-4 Hz); default excitation.f_end_hz
_ENDS = ("free", "fixed", "moving")


def _chain_ends(sc: Scenario, n_masses: int, n_springs: int) -> dict[str, str]:
    """``left``/``right`` end kinds of a ``chain`` model (checked against the spring count)."""
    right_default = "free" if n_springs == n_masses - 1 else "fixed"
    ends = {"left": sc.get("numerical.left", "free"),
            "right": sc.get("numerical.right", right_default)}
    for side, kind in ends.items():
        if kind not in _ENDS:
            raise ScenarioError(f"numerical.{side}", kind, f"choose one of {list(_ENDS)}")
    need = n_masses - 1 + sum(kind != "free" for kind in ends.values())
    if n_springs != need:
        raise ScenarioError("numerical.springs_N_mm", n_springs,
                            f"ends {ends['left']}/{ends['right']} need {need} springs")
    return ends


def _support_excitation(sc: Scenario, model: StructuralModel, sweep: SineSweep,
                        duration_s: float):
    """External force ``t -> F`` (N) of every moving support driven by its own sweep."""
    supports = model.moving_supports
    f_ends = sc.get("excitation.support_f_end_hz")
    if f_ends is None:
        sweeps = [sweep] * len(supports)
    else:
        if len(f_ends) != len(supports):
            raise ScenarioError("excitation.support_f_end_hz", f_ends,
                                f"need one frequency per moving support ({len(supports)})")
        sweeps = [SineSweep(sweep.amplitude_m, sweep.f_start_hz, float(f), duration_s)
                  for f in f_ends]
    pairs = list(zip(supports, sweeps, strict=True))
    n = model.n_dof

    def external_force(t: float) -> np.ndarray:
        F = np.zeros(n)
        for s, sw in pairs:
            d, v = sw(t)
            F[s.dof] += s.stiffness_N_m * float(d[0]) + s.damping_N_s_m * float(v[0])
        return F

    return external_force
# ---- end chapter 5 block ----
