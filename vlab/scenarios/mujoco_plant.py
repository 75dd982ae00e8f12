"""Scenario keys of the MuJoCo plant: rig, actuators, controllers, interlocks.

``plant = "mujoco"`` builds a :class:`~vlab.transfer.servo.ServoHydraulicPlant`
on a named rig configuration (:data:`vlab.rigs.configs.CONFIGS`):

* ``rig.config`` -- the configuration (``test_a``, ``dof10_physical``, ...),
  or ``column`` for the two-storey column rig of chapter 7
  (:class:`~vlab.rigs.column.ColumnRig`, actuators ``act1``/``act2`` on the
  first/second-floor beams);
* ``rig.interface`` -- rig actuators joined to the numerical interface DOFs,
  in their order (default ``["act1"]``);
* ``rig.excitation_actuator`` -- the actuator that applies a physical-side
  sine sweep (section 6.5; default: the rig's other actuator);
* ``rig.spring_N_mm``, ``rig.spring_hardening_N_m3``, ``rig.mass_kg``,
  ``rig.damping_N_s_m`` -- parameters of the Chapter 4 specimens
  (:data:`vlab.rigs.specimens.SPECIMENS`: ``spring_test``, ``sdof``,
  ``opposed_sdof``);
* ``rig.bearing_damping_N_s_m``, ``rig.coulomb_N``, ``rig.spring_damping_N_s_m`` -- the
  assumed bearing and spring dissipation (:mod:`vlab.rigs.params`), on the discrepancy rig
  and on any named carriage configuration
  (:func:`vlab.rigs.configs.with_dissipation`);
* ``rig.timestep_ms`` -- MuJoCo physics step (default 0.1 ms, two per
  controller period);
* ``actuator.<field>`` / ``controller.<field>`` -- any field of
  :class:`~vlab.transfer.actuator.ActuatorParams` /
  :class:`~vlab.transfer.controller.ControllerParams` (SI units as the
  field name says), shared by every actuator;
* ``interlock.stroke_mm``, ``interlock.force_kN``, ``interlock.velocity_m_s``;
* ``seed`` -- measurement-noise seed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from vlab.core.errors import ScenarioError, renamed
from vlab.transfer.actuator import ActuatorParams
from vlab.transfer.controller import ControllerParams

__all__ = ["build_mujoco_plant", "section_params"]

_DISCREPANCY_KEYS = ("masses_kg", "springs_N_m", "spring_damping_N_s_m", "bearing_damping_N_s_m",
                     "coulomb_N", "hardening_N_m3", "backlash_m", "hysteresis_k_N_m",
                     "hysteresis_fy_N", "gap_m", "gap_k_N_m", "gap_side")
#: rig.* keys that also apply to every named carriage configuration (the assumed dissipation)
_DISSIPATION_KEYS = ("spring_damping_N_s_m", "bearing_damping_N_s_m", "coulomb_N")
_SPECIMEN_KEYS = ("rig.spring_N_mm", "rig.spring_hardening_N_m3", "rig.mass_kg",
                  "rig.damping_N_s_m")

#: InterlockLimits field -> scenario key (with the unit scale)
_INTERLOCK_KEYS = {"stroke_m": ("interlock.stroke_mm", 1e3),
                   "force_N": ("interlock.force_kN", 1e-3),
                   "velocity_m_s": "interlock.velocity_m_s"}

#: ``rig.config`` of the chapter 7 column rig (:class:`vlab.rigs.column.ColumnRig`).
COLUMN = "column"


def section_params(sc, prefix: str, cls: type):
    """``cls`` built from the scenario's ``<prefix>.<field>`` keys (unset fields keep defaults).

    For the plant's own parameter dataclasses (``ActuatorParams``,
    ``ControllerParams``); an invalid value raises ``ScenarioError`` naming
    ``<prefix>.<field>``.
    """
    kw = {}
    for f in dataclasses.fields(cls):
        v = sc.get(f"{prefix}.{f.name}")
        if v is not None:
            kw[f.name] = float(v) if isinstance(v, int) and f.type not in ("int", int) else v
    try:
        return cls(**kw)
    except ScenarioError as exc:
        key = exc.key if exc.key.startswith(prefix) else f"{prefix}.{exc.key}"
        raise ScenarioError(key, exc.value, exc.reason) from None


def build_mujoco_plant(sc, sub_step_s: float, n_interface: int,
                       sweep: Callable | None, *, force_scale: float = 1.0,
                       drives: dict[str, Callable[[float], float]] | None = None
                       ) -> tuple[Any, dict]:
    """The servo-hydraulic MuJoCo plant of a scenario.

    Parameters
    ----------
    sc : Scenario
    sub_step_s : float
        DSP sub-step (s).
    n_interface : int
        Numerical interface DOFs (``rig.interface`` must name as many actuators).
    sweep : callable or None
        Physical-side excitation ``t -> (disp, vel)`` driven by
        ``rig.excitation_actuator``.
    force_scale : float
        Interface force multiplier.
    drives : dict, optional
        More rig actuators on their own command ``t -> m`` (the opposing
        actuator of section 4.4.9), checked against the rig.

    Returns
    -------
    plant : ServoHydraulicPlant
    info : dict
        ``rig_config``, ``interface``, ``excitation_actuator`` and the direct
        interface stiffness/damping matrices ``K_N_m``/``C_N_s_m`` (already
        multiplied by ``force_scale``).
    """
    from vlab.transfer.servo import ServoHydraulicPlant

    config = _rig_config(sc)
    with renamed({"timestep_s": ("rig.timestep_ms", 1e3)}):
        rig = _make_rig(config, _rig_kwargs(sc, config))
    names = list(rig.interface_names)
    interface = _interface(sc, config, names, n_interface)
    commands, exc = _commands(sc, config, names, interface, sweep, drives or {})
    held = [n for n in names if n not in interface and n not in commands]
    for n in held:  # hydraulics on, holding the central position (a "stationary" actuator)
        commands[n] = 0.0
    with renamed({"sub_step_s": ("sub_step_ms", 1e3), "force_scale": "physical.force_scale"}):
        plant = ServoHydraulicPlant(
            rig, tuple(interface), sub_step_s=sub_step_s, drives=commands,
            actuator=section_params(sc, "actuator", ActuatorParams),
            controller=section_params(sc, "controller", ControllerParams),
            limits=_interlocks(sc), force_scale=force_scale, seed=int(sc.get("seed")),
            kernels=sc.get("kernels"),
        )
    K, C = rig.interface_stiffness(list(interface))  # what the specimen presents (both rigs)
    info = {"rig_config": config, "interface": list(interface), "excitation_actuator": exc,
            "held": held,
            "K_N_m": force_scale * K, "C_N_s_m": force_scale * C}
    return plant, info


def _rig_config(sc) -> str:
    """``rig.config``: a carriage-rig configuration, a chapter 4 specimen or the column."""
    from vlab.rigs.configs import CONFIGS
    from vlab.rigs.specimens import SPECIMENS

    available = sorted({*CONFIGS, *SPECIMENS, COLUMN})
    config = sc.get("rig.config")
    if config not in available:
        raise ScenarioError("rig.config", config,
                            f"plant 'mujoco' needs a rig; choose one of {available}")
    return config


def _rig_kwargs(sc, config: str) -> dict[str, Any]:
    """Keyword arguments of the rig builder: physics step, specimen and discrepancy keys."""
    from vlab.rigs.specimens import SPECIMENS

    dt_ms = float(sc.get("rig.timestep_ms"))
    if not dt_ms > 0:
        raise ScenarioError("rig.timestep_ms", dt_ms, "must be > 0 ms")
    kw: dict[str, Any] = {"timestep_s": dt_ms * 1e-3}
    reads = SPECIMENS[config][1] if config in SPECIMENS else {}
    for key in _SPECIMEN_KEYS:
        val = sc.get(key)
        if val is None:
            continue
        if key not in reads:
            raise ScenarioError(key, val, f"not a parameter of rig.config = {config}")
        if not float(val) >= 0 or (key == "rig.mass_kg" and not float(val) > 0):
            raise ScenarioError(key, val, "must be > 0" if key == "rig.mass_kg" else "must be >= 0")
        kwarg, scale = reads[key]
        kw[kwarg] = float(val) * scale
    # the discrepancy reference rig's own keys (docs/discrepancy.md): its keyword arguments;
    # the assumed bearing/spring dissipation also on the other named carriage configurations
    from vlab.rigs.configs import CONFIGS

    for name in _DISCREPANCY_KEYS:
        val = sc.get(f"rig.{name}")
        if val is None:
            continue
        if config != "discrepancy_rig" and not (name in _DISSIPATION_KEYS and config in CONFIGS):
            raise ScenarioError(f"rig.{name}", val, "only used with rig.config = discrepancy_rig"
                                if name not in _DISSIPATION_KEYS else
                                f"only used with a carriage configuration {sorted(CONFIGS)}")
        kw[name] = val
    scale = sc.get("rig.stiffness_scale")
    if scale is not None:  # the physical stiffness ratio of a named carriage configuration
        if config not in CONFIGS or config == "discrepancy_rig":
            raise ScenarioError("rig.stiffness_scale", scale, "only used with a carriage "
                                f"configuration {sorted(set(CONFIGS) - {'discrepancy_rig'})}")
        kw["stiffness_scale"] = scale
    return kw


def _make_rig(config: str, kw: dict[str, Any]):
    """The carriage rig of ``config`` (chapters 4-6) or the column rig (chapter 7)."""
    if config == COLUMN:  # the two-storey column of chapter 7 (vlab.rigs.column)
        from vlab.rigs.column import ColumnRig, ColumnRigConfig

        return ColumnRig(ColumnRigConfig(timestep_s=kw["timestep_s"]))
    from vlab.rigs.carriage import CarriageRig
    from vlab.rigs.configs import CONFIGS, with_dissipation, with_stiffness_scale
    from vlab.rigs.specimens import SPECIMENS

    if config in SPECIMENS:
        return CarriageRig(SPECIMENS[config][0](**kw), meshes=False)
    if config == "discrepancy_rig":
        return CarriageRig(CONFIGS[config](**kw), meshes=False)
    extra = {k: kw.pop(k) for k in _DISSIPATION_KEYS if k in kw}
    scale = kw.pop("stiffness_scale", None)
    cfg = with_dissipation(CONFIGS[config](**kw), **extra)
    return CarriageRig(cfg if scale is None else with_stiffness_scale(cfg, scale), meshes=False)


def _interface(sc, config: str, names: list[str], n_interface: int) -> list[str]:
    """``rig.interface``: one rig actuator per numerical interface DOF."""
    interface = sc.get("rig.interface")
    if not all(isinstance(n, str) for n in interface) or len(interface) != n_interface:
        raise ScenarioError("rig.interface", interface,
                            f"need {n_interface} actuator name(s) from {names}")
    for n in interface:
        if n not in names:
            raise ScenarioError("rig.interface", n, f"rig {config} has actuators {names}")
    return interface


def _commands(sc, config: str, names: list[str], interface: list[str], sweep: Callable | None,
              extra: dict[str, Callable[[float], float]]
              ) -> tuple[dict[str, Callable[[float], float]], str | None]:
    """Commands of the actuators off the interface: the physical-side sweep and ``extra``.

    Returns the commands and the excitation actuator (``None`` without a sweep).
    """
    for n in extra:
        if n not in names or n in interface:
            raise ScenarioError("opposition.actuator", n,
                                f"choose a rig actuator not on the interface from {names}")
    commands = {}
    exc = sc.get("rig.excitation_actuator")
    if sweep is not None:
        if exc is None:
            spare = [n for n in names if n not in interface]
            if not spare:
                raise ScenarioError("rig.excitation_actuator", None,
                                    f"rig {config} has no actuator left to excite it")
            exc = spare[0]
        if exc not in names or exc in interface:
            raise ScenarioError("rig.excitation_actuator", exc,
                                f"choose a rig actuator not on the interface from {names}")
        commands[exc] = lambda t, s=sweep: float(s(t)[0][0])
    elif exc is not None:
        raise ScenarioError("rig.excitation_actuator", exc,
                            "only used with a sine sweep applied to the physical side")
    commands.update(extra)
    return commands, exc


def _interlocks(sc):
    """``interlock.*``: the plant's stroke, force and velocity interlocks (SI)."""
    from vlab.transfer.servo import InterlockLimits

    with renamed(_INTERLOCK_KEYS):
        return InterlockLimits(
            stroke_m=float(sc.get("interlock.stroke_mm")) * 1e-3,
            force_N=float(sc.get("interlock.force_kN")) * 1e3,
            velocity_m_s=float(sc.get("interlock.velocity_m_s")),
        )
