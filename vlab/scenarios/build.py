"""Turn a validated :class:`~vlab.scenarios.loader.Scenario` into a runnable experiment.

This is the one place that knows how scenario keys map onto the layers:
numerical model and integrator, plant, excitation, compensation, safety,
and the executive that joins them.  :func:`build_experiment` runs one short
step per layer (clocks, numerical, excitation, plant, integrator, external
force, compensation, safety, tasks).  The numerical model and the
excitation are registry entries (:data:`vlab.numerical.builders.MODELS`,
:data:`vlab.hybrid.excitation.EXCITATIONS`); their parameters come from
:meth:`Scenario.params`, so their defaults are their dataclass fields'.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vlab.analysis.prerecord import is_run_folder, record_from_run
from vlab.core.clocks import Clocks
from vlab.core.errors import ScenarioError, renamed
from vlab.core.registry import Entry
from vlab.hybrid.excitation import EXCITATIONS, SineSweep
from vlab.hybrid.executive import (
    Compensation,
    HybridExecutive,
    RunResult,
    SafetyLimits,
    TaskSettings,
)
from vlab.hybrid.openloop import OffsetCommand, OpenLoopTest
from vlab.numerical.builders import MODELS
from vlab.numerical.model import StructuralModel
from vlab.scenarios.loader import Scenario
from vlab.scenarios.mujoco_plant import build_mujoco_plant
from vlab.scenarios.resources import check_memory, run_bytes
from vlab.scenarios.schema import PLANTS
from vlab.transfer.plants import IdealPlant, LinearPhysicalSubstructure, NoPlant, physical_chain
from vlab.transfer.registry import PLANTS as TRANSFER_PLANTS

__all__ = [
    "PLANTS",
    "Experiment",
    "build_experiment",
    "build_numerical",
    "build_open_loop",
    "build_physical",
]

#: domain parameter -> scenario key (with the unit scale), for :func:`renamed` around
#: each layer's constructor: the clocks and the integrator, the sweep, the limits
_CLOCK_KEYS = {"main_step_s": ("main_step_ms", 1e3), "sub_step_s": ("sub_step_ms", 1e3)}
_WAVE_KEYS = {"amplitude_m": ("excitation.amplitude_mm", 1e3), "duration_s": "duration_s"}
_SAFETY_KEYS = {"stroke_m": ("safety.stroke_mm", 1e3),
                "max_displacement_m": "safety.max_displacement_m"}
_COMPENSATION_KEYS = {"delay_s": ("compensation.delay_ms", 1e3)}
_TASK_KEYS = {"substep_extra_s": ("tasks.substep_extra_us", 1e6)}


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
        extra = {"numerical": {"n_dof": len(self.dof_names), "peak_disp_m": peak}, **self.notes}
        if self.plant_name == "benchmark":  # J1-J9, nominal and perturbed (Silva et al. 2020)
            from vlab.scenarios.benchmark_eval import benchmark_summary

            extra["benchmark"] = benchmark_summary(self.scenario, result, build=build_experiment)
        return extra


@dataclass
class _Drive:
    """The excitation of a hybrid test, as the layers see it.

    ``support_motion`` (a sine sweep ``t -> (d, v)``) drives either the
    physical side (``applied_to = "physical"``: the rig's excitation actuator)
    or the numerical model's moving supports; ``ground`` is a ground
    acceleration ``t -> a`` (m/s^2).
    """

    support_motion: Any = None
    ground: Any = None
    applied_to: str = "numerical"

    @property
    def physical_motion(self) -> Any:
        """The motion the plant applies (``None`` unless applied to the physical side)."""
        return self.support_motion if self.applied_to == "physical" else None


@dataclass
class _PlantBuild:
    """A built plant with the interface matrices the integrator needs (``K_phys``, ``C_phys``)."""

    plant: Any
    K_N_m: Any = None
    C_N_s_m: Any = None
    notes: dict[str, Any] = field(default_factory=dict)


def _positive(sc: Scenario, key: str) -> float:
    val = float(sc.require(key))
    if not val > 0:
        raise ScenarioError(key, sc.require(key), "must be > 0")
    return val


def _clocks(sc: Scenario) -> tuple[Clocks, float]:
    """Main step and sub-step (section 6.2) and the experiment duration (s)."""
    with renamed(_CLOCK_KEYS):
        clocks = Clocks.from_ms(sc.require("main_step_ms"), sc.require("sub_step_ms"))
    return clocks, _positive(sc, "duration_s")


def _plant_name(sc: Scenario) -> str:
    """``plant``: an entry of the plant registry (:data:`vlab.transfer.registry.PLANTS`)."""
    return TRANSFER_PLANTS.entry(sc.require("plant")).name


def _entry(registry, sc: Scenario, ok: Callable[[Entry], bool], reason: str) -> Entry:
    """The entry selected by ``registry.key``, refused unless ``ok(entry)``."""
    name = sc.require(registry.key)
    if name not in registry or not ok(registry[name]):
        raise ScenarioError(registry.key, name, reason)
    return registry[name]


def build_numerical(sc: Scenario) -> tuple[StructuralModel, Any]:
    """Numerical substructure of the scenario; returns ``(model, extra)``.

    ``extra`` is the emulated-system description for ``emulated-mdof``
    (with the physical part), else ``None``.
    """
    import vlab.numerical.buildings  # noqa: F401  (registers building-20storey)

    entry = _entry(MODELS, sc, lambda e: True,
                   f"unknown model; choose one of {', '.join(MODELS)}")
    params = sc.params(entry.params, MODELS.prefix)
    with renamed({"plant": "plant"}, prefix=MODELS.prefix):
        return entry.factory(params, plant=sc.require("plant"))


def build_physical(sc: Scenario, emulated: Any) -> LinearPhysicalSubstructure:
    """Numerical model of the physical substructure for the ``ideal`` plant.

    With neither ``physical.masses_kg`` nor ``physical.springs_N_mm`` set, an
    ``emulated-mdof`` scenario takes the emulated system's physical part;
    otherwise a ``chain`` with no masses unless given.
    """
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
            force_scale=float(sc.get("physical.force_scale")),
        )
    kind = sc.get("physical.model")
    if kind != "chain":
        raise ScenarioError("physical.model", kind, "unknown physical model; choose chain")
    masses = sc.get("physical.masses_kg")
    springs = sc.require("physical.springs_N_mm")
    try:
        springs_N_m = [float(k) * 1e3 for k in springs]
    except (TypeError, ValueError):
        raise ScenarioError("physical.springs_N_mm", springs, "must be a list of numbers") from None
    return physical_chain(
        [] if masses is None else masses,
        springs_N_m,
        spring_damping_N_s_m=float(sc.get("physical.spring_damping_N_s_m")),
        absolute_damping_N_s_m=float(sc.get("physical.absolute_damping_N_s_m")),
        force_scale=float(sc.get("physical.force_scale")),
    )


def build_experiment(sc: Scenario) -> Experiment:
    """Build the :class:`Experiment` of a scenario (raises ScenarioError on bad input)."""
    clocks, duration = _clocks(sc)
    n_sub = duration / clocks.sub_step_s
    check_memory("duration_s", duration, run_bytes(n_sub, n_sub / clocks.substeps_per_main, 1, 1))
    n_dof = sc.get("numerical.n_dof", None)
    if isinstance(n_dof, int) and not isinstance(n_dof, bool):
        check_memory("numerical.n_dof", n_dof, run_bytes(0, 0, n_dof, 1))
    plant_name = _plant_name(sc)
    experiment = sc.get("experiment")
    if experiment == "open-loop":
        return build_open_loop(sc, clocks, duration)
    if experiment != "hybrid":
        if experiment == "discrepancy":
            raise ScenarioError("experiment", experiment, "this scenario is a twin for vlab "
                                "discrepancy, not a test to run: vlab discrepancy --scenario "
                                f"{sc.name} --measured FILE.csv --out DIR")
        raise ScenarioError("experiment", experiment, "choose hybrid or open-loop")
    model, emulated = build_numerical(sc)
    if model.n_interface == 0 and plant_name != "none":
        raise ScenarioError(
            "numerical.interface_dofs", [], "a hybrid plant needs at least one interface DOF"
        )
    check_memory("duration_s", duration, run_bytes(
        n_sub, n_sub / clocks.substeps_per_main, model.n_dof, model.n_interface))
    drive = _excitation(sc, model, plant_name, duration)
    built = _build_plant(plant_name, sc, clocks, model, emulated, drive)
    integ = _integrator(sc, model, clocks, built)
    external_force = _external_force(sc, model, drive, duration)
    comp = _compensation(sc)
    exe = HybridExecutive(integ, built.plant, clocks, external_force, comp,
                          _safety(sc, plant_name), _tasks(sc))
    actuators = [f"act{i + 1}" for i in range(model.n_interface)]
    return Experiment(
        scenario=sc,
        executive=exe,
        clocks=clocks,
        duration_s=duration,
        integrator_name=sc.require("integrator"),
        plant_name=plant_name,
        compensation=comp,
        actuator_names=actuators if plant_name != "mujoco" else built.notes["rig"]["interface"],
        dof_names=list(model.dof_names),
        notes=built.notes,
    )


def _excitation(sc: Scenario, model: StructuralModel, plant_name: str,
                duration: float) -> _Drive:
    """``excitation.*`` of a hybrid test: which waveform drives which side."""
    entry = _entry(EXCITATIONS, sc, lambda e: e.params.hybrid,
                   "choose " + ", ".join(n for n, e in EXCITATIONS.items() if e.params.hybrid))
    params = sc.params(entry.params, EXCITATIONS.prefix)
    with renamed(_WAVE_KEYS, prefix=EXCITATIONS.prefix):
        wave = entry.factory(params, duration)
    if entry.params.applies == "ground":
        return _Drive(ground=wave)
    if entry.params.applies == "none":
        return _Drive()
    applied = params.applied_to
    if applied == "physical" and plant_name == "none":
        raise ScenarioError("excitation.applied_to", applied,
                            "plant 'none' has no physical substructure to excite")
    if applied == "numerical" and not model.moving_supports:
        raise ScenarioError("excitation.applied_to", applied,
                            "the numerical model has no moving support")
    return _Drive(support_motion=wave, applied_to=applied)


def _build_plant(name: str, sc: Scenario, clocks: Clocks, model: StructuralModel,
                 emulated: Any, drive: _Drive) -> _PlantBuild:
    """The plant called ``name`` (the one dispatch on ``plant``)."""
    return {"mujoco": _mujoco_plant, "ideal": _ideal_plant, "none": _no_plant,
            "benchmark": _benchmark_plant}[name](sc, clocks, model, emulated, drive)


def _mujoco_plant(sc, clocks, model, emulated, drive) -> _PlantBuild:
    plant, info = build_mujoco_plant(sc, clocks.sub_step_s, model.n_interface,
                                     drive.physical_motion,
                                     force_scale=float(sc.get("physical.force_scale")))
    K, C = info.pop("K_N_m"), info.pop("C_N_s_m")
    return _PlantBuild(plant, K, C, {"rig": info})


def _ideal_plant(sc, clocks, model, emulated, drive) -> _PlantBuild:
    physical = build_physical(sc, emulated)
    if physical.n_u != model.n_interface:
        raise ScenarioError(
            "physical.model",
            physical.n_u,
            f"interface size differs from the numerical one ({model.n_interface})",
        )
    plant = IdealPlant(physical, clocks.sub_step_s, drive.physical_motion)
    # the direct interface spring governs the high-frequency coupling seen by the scheme
    K = physical.force_scale * physical.K[: physical.n_u, : physical.n_u]
    return _PlantBuild(plant, K, physical.interface_damping())


def _benchmark_plant(sc, clocks, model, emulated, drive) -> _PlantBuild:
    """The RTHS benchmark's plant with the same draw as the numerical model's specimen."""
    from vlab.numerical.benchmark_problem import plant_draw
    from vlab.transfer.benchmark import BenchmarkPlant
    from vlab.transfer.registry import BenchmarkPlantParams

    if sc.get("numerical.model") != "rths-benchmark":
        raise ScenarioError("plant", "benchmark", 'needs numerical.model = "rths-benchmark"')
    if drive.physical_motion is not None:
        raise ScenarioError("excitation.applied_to", "physical",
                            "the benchmark's specimen has no excitation actuator")
    with renamed({"plant_draw": "numerical.plant_draw"}):
        params = plant_draw(int(sc.get("numerical.plant_draw")))
    settings = sc.params(BenchmarkPlantParams, "benchmark.")  # checked: perturbed_plants >= 0
    plant = BenchmarkPlant(params, clocks.sub_step_s, seed=int(sc.get("seed")),
                           noise=bool(settings.noise))
    K = np.array([[params.k_e_N_m]])
    C = np.array([[params.c_e_N_s_m]])
    return _PlantBuild(plant, K, C)


def _no_plant(sc, clocks, model, emulated, drive) -> _PlantBuild:
    return _PlantBuild(NoPlant(model.n_interface, clocks.sub_step_s))


def _integrator(sc: Scenario, model: StructuralModel, clocks: Clocks, built: _PlantBuild):
    """``integrator`` (with ``alpha``/``eos_gain``) on the main step, ``K_phys``/``C_phys``."""
    from vlab.numerical.integrators import make_integrator

    # set keys only: each scheme applies its own defaults (its registry entry's parameters)
    params = {k: float(sc.values[k]) for k in ("alpha", "eos_gain") if k in sc.values}
    with renamed(_CLOCK_KEYS):
        return make_integrator(
            sc.require("integrator"),
            model,
            clocks.main_step_s,
            substeps=clocks.substeps_per_main,
            physical_stiffness_N_m=built.K_N_m,
            physical_damping_N_s_m=built.C_N_s_m,
            **params,
        )


def _external_force(sc: Scenario, model: StructuralModel, drive: _Drive, duration: float):
    """External force ``t -> F`` (N): ground motion, numerical-support sweeps or none."""
    ground = drive.ground
    if ground is not None:

        def external_force(t: float) -> np.ndarray:
            return model.ground_force(ground(t))

        return external_force
    if drive.support_motion is not None and drive.applied_to == "numerical":
        return _support_excitation(sc, model, drive.support_motion, duration)
    n = model.n_dof

    def no_force(t: float) -> np.ndarray:
        return np.zeros(n)

    return no_force


def _compensation(sc: Scenario) -> Compensation:
    """``compensation.*``: predictor, estimator and each algorithm's parameters (section 2.3)."""
    general = ("predictor", "estimator", "delay_ms", "amplitude_factor")
    table = {
        k.split(".", 1)[1]: v
        for k, v in sc.values.items()
        if k.startswith("compensation.") and k.count(".") == 1
        and k.split(".", 1)[1] not in general
    }
    record = None
    if sc.get("compensation.estimator") == "pre-recorded" and is_run_folder(
            table.get("record", "")):  # the reference's two-pass procedure, section 5.2.3.4
        record = record_from_run(table["record"])
    with renamed(_COMPENSATION_KEYS, prefix="compensation."):
        return Compensation(
            predictor=sc.require("compensation.predictor"),
            estimator=sc.require("compensation.estimator"),
            delay_s=float(sc.require("compensation.delay_ms")) * 1e-3,
            amplitude_factor=float(sc.require("compensation.amplitude_factor")),
            params=table,
            record=record,
        )


def _safety(sc: Scenario, plant_name: str) -> SafetyLimits:
    """``safety.*``: the executive's stroke and divergence limits."""
    with renamed(_SAFETY_KEYS):
        return SafetyLimits(
            stroke_m=float(sc.get("safety.stroke_mm")) * 1e-3,
            max_displacement_m=float(sc.get("safety.max_displacement_m")),
            check_stroke=plant_name != "none",
        )


def _tasks(sc: Scenario) -> TaskSettings:
    """``tasks.*``: task timing of section 6.2 (cost model, sub-step generator)."""
    extra_us = sc.values.get("tasks.substep_extra_us")  # only the dsp model takes it
    with renamed(_TASK_KEYS, prefix="tasks."):
        return TaskSettings(
            cost_model=sc.get("tasks.cost_model"),
            cost_scale=sc.get("tasks.cost_scale"),
            substep_extra_s=None if extra_us is None else float(extra_us) * 1e-6,
            generator=sc.get("tasks.generator"),
            decay_substeps=sc.get("tasks.decay_substeps"),
        )


def _open_loop_waveform(sc: Scenario, length_s: float):
    """The open-loop command waveform of ``excitation.*`` (sine sweep or triangle)."""
    entry = _entry(EXCITATIONS, sc, lambda e: e.params.open_loop,
                   "an open-loop test needs "
                   + " or ".join(n for n, e in EXCITATIONS.items() if e.params.open_loop))
    params = sc.params(entry.params, EXCITATIONS.prefix)
    with renamed(_WAVE_KEYS, prefix=EXCITATIONS.prefix):
        return entry.factory(params, length_s)


def _ramp(sc: Scenario, duration: float) -> tuple[float, float]:
    """Open-loop centre (m) and ramp time (s): ``ramp_s`` defaults to 1 s with an offset."""
    offset = float(sc.get("excitation.offset_mm")) * 1e-3
    ramp = sc.get("excitation.ramp_s")
    ramp = float(ramp if ramp is not None else (1.0 if offset else 0.0))
    if not 0.0 <= ramp < duration:
        raise ScenarioError("excitation.ramp_s", ramp, f"must be in [0, duration_s = {duration:g})")
    if offset and ramp == 0.0:
        raise ScenarioError("excitation.ramp_s", ramp, "an offset needs a ramp time > 0 s")
    return offset, ramp


def _opposition(sc: Scenario, length_s: float, ramp: float) -> dict[str, OffsetCommand]:
    """``opposition.*``: a second actuator sweeping against the test (section 4.4.9)."""
    actuator = sc.get("opposition.actuator")
    if actuator is None:
        return {}
    with renamed({"amplitude_m": ("opposition.amplitude_mm", 1e3)}, prefix="opposition."):
        wave = SineSweep(
            float(sc.require("opposition.amplitude_mm")) * 1e-3,
            float(sc.get("opposition.f_start_hz")),
            float(sc.require("opposition.f_end_hz")),
            length_s,
        )
    return {actuator: OffsetCommand(wave, 0.0, ramp)}


def build_open_loop(sc: Scenario, clocks: Clocks, duration: float) -> Experiment:
    """``experiment = "open-loop"``: the excitation sweep straight to the actuators.

    The Chapter 4 characterisation tests: no numerical substructure; every
    ``rig.interface`` actuator follows the sine sweep ``excitation.*``
    (desired output = command) on the MuJoCo plant.
    """
    if sc.require("plant") != "mujoco":
        raise ScenarioError("plant", sc.require("plant"), "an open-loop test needs plant=mujoco")
    offset, ramp = _ramp(sc, duration)
    wave = _open_loop_waveform(sc, duration - ramp)
    interface = sc.get("rig.interface")
    n_if = len(interface) if isinstance(interface, list) else 0
    drives = _opposition(sc, duration - ramp, ramp)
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


# ---- chapter 5 scenarios (sections 5.3.2-5.3.4): per-support sweeps ----
# Tests A/B/C and the section 3.3/4.2 tests excite the numerical substructure
# through moving supports (Figures 3.10, 5.2, 5.5, 5.7); the chain ends are
# numerical.left / numerical.right (vlab.numerical.builders.ChainParams).
#   excitation.support_f_end_hz       one sweep end frequency per moving support,
#       in model order (test C: g1 0-3 Hz, g2 0-4 Hz); default excitation.f_end_hz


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
        with renamed({"f_end_hz": "excitation.support_f_end_hz"}):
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
