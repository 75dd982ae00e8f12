"""The contracts between vlab's parts: one protocol per role.

The roles follow the loop of section 6.2 of the reference (and OpenFresco's
element -> site -> setup -> control chain): an :class:`Integrator` solves the
numerical substructure in RTS form; a :class:`Predictor` turns the desired
interface displacement into the command (chapter 5); an :class:`Estimator`
tracks the delay and amplitude the prediction uses; an :class:`OuterLoop`
modifies the command every sub-step (MCSmd, section 5.2.4); a
:class:`Plant` is the transfer system plus the physical substructure (an
ideal plant, none, or the servo-hydraulic actuators on a MuJoCo
:class:`Rig`); a :class:`Twin` replays a lab record (the discrepancy
workflow).  Every value crossing these seams is in SI units; interface
vectors are 1-D float arrays, one entry per interface DOF, in interface
order; :class:`~vlab.core.types.InterfaceState` carries a measurement.

Each protocol names ``linear_model()``, the slot the stability-margin
analysis fills: a component that cannot be linearised yet raises
:class:`NotImplementedError` there, which the contract checker
(:mod:`vlab.contracts`) reports as "no linear model yet", not as a failure.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from vlab.core.types import InterfaceState

__all__ = [
    "ActuatorHandle",
    "BatchedPlant",
    "Estimator",
    "Integrator",
    "LinearModel",
    "OuterLoop",
    "Plant",
    "Predictor",
    "Rig",
    "SubstepGenerator",
    "Twin",
]


@dataclass(frozen=True)
class LinearModel:
    """A linear time-invariant model in state-space form, ``x' = A x + B u``, ``y = C x + D u``.

    Discrete-time (``x[k+1] = A x[k] + B u[k]``) when ``dt_s`` is set,
    continuous-time when it is ``None``.  Input and output names say what the
    columns and rows are (``"act1_com_m"``, ``"act1_force_N"``); units are SI.
    Kept free of any LTI library so the core imports numpy only; the margins
    layer converts it (e.g. to a python-control ``StateSpace``).

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices (``n x n``, ``n x m``, ``p x n``, ``p x m``).
    dt_s : float or None
        Sample period (s) of a discrete model, ``None`` for continuous time.
    inputs, outputs : tuple of str
        Names of the ``m`` inputs and ``p`` outputs.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt_s: float | None = None
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = np.shape(self.A)[0] if np.ndim(self.A) == 2 else 0
        m = np.shape(self.B)[1] if np.ndim(self.B) == 2 else 0
        p = np.shape(self.C)[0] if np.ndim(self.C) == 2 else 0
        shapes = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for name, want in shapes.items():
            if np.shape(getattr(self, name)) != want:
                raise ValueError(f"LinearModel.{name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {want}")


@dataclass(frozen=True)
class ActuatorHandle:
    """Resolved MuJoCo addresses of one rig actuator, for the transfer layer's hot loop.

    The plant asks the rig once (:meth:`Rig.actuator_handle`), then reads and
    writes the MuJoCo arrays directly at the physics rate.

    Attributes
    ----------
    qpos, dof : int
        ``qpos`` and ``qvel``/``qacc`` addresses of the piston-rod joint.
    ctrl : int
        Index of its force actuator in ``data.ctrl``.
    load_cell_mass_kg : float
        Mass between the load cell and the piston that the cell's reading
        includes (0 when lumped elsewhere).
    wq, wv : ndarray
        Length ``nq`` / ``nv``: the load-cell force (N, positive pushing the
        specimen along +x) is ``load_cell_mass_kg * qacc[dof] + wq @ qpos +
        wv @ qvel`` (linearised at rest).
    load_cell : callable or None
        ``load_cell(data) -> N``, the exact link force at the current state,
        used instead of the linearisation where the rig provides it.
    """

    qpos: int
    dof: int
    ctrl: int
    load_cell_mass_kg: float
    wq: np.ndarray
    wv: np.ndarray
    load_cell: Callable[[Any], float] | None = field(default=None, compare=False)


@runtime_checkable
class Plant(Protocol):
    """Transfer system + physical substructure behind one call sequence per sub-step.

    ``reset(d0)`` once, then every sub-step ``command(c)``, ``advance()``,
    ``measure()``.  Commands are interface displacements (m); the
    measurement's ``force_N`` is the force the physical part exerts on the
    numerical one.  ``reset`` must restore the initial state completely (a
    second run after it is bit-identical: noise generators rewound too), and
    ``measure`` must not change the state.
    """

    def reset(self, d0: np.ndarray) -> None:
        """Back to rest at interface displacement ``d0`` (m)."""

    def command(self, c_com: np.ndarray) -> None:
        """The command (m per interface DOF) for the next sub-step."""

    def advance(self) -> None:
        """Advance the plant by one sub-step."""

    def measure(self) -> InterfaceState:
        """The measured interface state at the end of the sub-step (side-effect free)."""

    def controller_gains(self) -> Mapping[str, np.ndarray]:
        """Inner-loop gains per interface actuator to record (``{"inner_p": ...}``), or ``{}``."""

    def linear_model(self) -> LinearModel:
        """Interface command (m) -> measured displacement (m) and force (N), linearised."""


@runtime_checkable
class BatchedPlant(Plant, Protocol):
    """A plant that also runs several sub-steps in one call (its compiled kernel).

    ``advance_many(commands, out)`` is ``command(row)``, ``advance()``,
    ``measure()`` for each row of ``commands`` (sub-steps x interface DOFs),
    writing displacement, velocity, acceleration and force into
    ``out[k, :, 0..3]``; it returns ``(rows completed, the tripped
    TestAborted or None)`` instead of raising.  Results equal the single
    calls' to the last bit; ``kernels`` says which path runs.
    """

    kernels: str

    def advance_many(self, commands: np.ndarray, out: np.ndarray) -> tuple[int, Any]:
        """Sub-steps with one command row each; measurements into ``out``."""


@runtime_checkable
class Rig(Protocol):
    """A MuJoCo model of a lab rig: named actuators (interfaces) and named readouts.

    Attributes ``model``/``data`` are the MuJoCo model and data; ``timestep_s``
    the physics step, ``time_s`` the rig's clock.
    """

    model: Any
    data: Any

    @property
    def timestep_s(self) -> float:
        """MuJoCo physics step (s)."""

    @property
    def time_s(self) -> float:
        """Rig time (s)."""

    def actuator_handle(self, name: str) -> ActuatorHandle:
        """Addresses of actuator ``name`` for the plant's hot loop."""

    def interface_stiffness(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Linear stiffness (N/m) and damping (N s/m) matrices of the specimen at ``names``."""

    def apply_actuator_force(self, name: str, force_N: float) -> None:
        """Force (N) of actuator ``name`` until changed."""

    def prescribe(self, name: str, disp_m: float, vel_m_s: float = 0.0,
                  acc_m_s2: float = 0.0) -> None:
        """Drive actuator ``name`` kinematically from now on."""

    def release(self, name: str) -> None:
        """Return actuator ``name`` to force control."""

    def step(self, n: int = 1) -> None:
        """``n`` physics steps."""

    def read(self, name: str) -> float:
        """One named readout (SI units)."""

    def measure(self) -> dict[str, float]:
        """Every named readout."""

    def reset(self) -> None:
        """Back to the initial state."""


@runtime_checkable
class Integrator(Protocol):
    """A time integrator in RTS form (chapter 6 of the reference, Eq. 6.4-6.21).

    Attributes ``name`` (scenario name), ``T`` (main step, s), ``model``
    (:class:`~vlab.numerical.model.StructuralModel`), ``d`` (current
    displacements, m) and ``substep_feedback`` (``True`` for the digital
    sub-step feedback schemes, which command every sub-step themselves).
    """

    name: str
    T: float
    substep_feedback: bool

    def start(self, F0: np.ndarray, f0_if: np.ndarray) -> None:
        """Initial state under external force ``F0`` and interface force ``f0_if`` (N)."""

    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Target displacements (m) of the next main step under ``F_next`` (N)."""

    def substep_target(self, k: int, f_if_prev: np.ndarray) -> np.ndarray:
        """Sub-step ``k`` target of the sub-step feedback schemes (Eq. 6.17)."""

    def complete(self, f_if: np.ndarray, d_eff: np.ndarray, v_eff: np.ndarray) -> None:
        """Accept the measured interface force and achieved motion; end the main step."""

    def state_vector(self) -> np.ndarray:
        """The scheme's full state (for amplification matrices)."""

    def set_state_vector(self, x: np.ndarray) -> None:
        """Restore a state from :meth:`state_vector`."""

    def linear_model(self) -> LinearModel:
        """One main step as a discrete linear map (the amplification matrix)."""


@runtime_checkable
class Predictor(Protocol):
    """Forward prediction of the command (Eq. 5.1-5.6): main-step and sub-step calls."""

    def command(self, d_des_next: np.ndarray, delay_s: np.ndarray,
                amplitude_factor: np.ndarray) -> np.ndarray:
        """Main-step command (m) for the next main point, predicted ``delay_s`` ahead."""

    def substep(self, d_sub: np.ndarray, delay_s: np.ndarray,
                amplitude_factor: np.ndarray) -> np.ndarray:
        """Sub-step command (m) from the generator's output (identity for main-step schemes)."""

    def linear_model(self, delay_s: Any = 0.0, amplitude_factor: Any = 1.0) -> LinearModel:
        """The predictor as a linear filter at the main step for a frozen delay and amplitude."""

    def state_vector(self) -> np.ndarray:
        """The history the next command uses, flattened (the linearised loop's state)."""

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""


@runtime_checkable
class Estimator(Protocol):
    """Delay and amplitude estimation (section 5.2.3), updated at the main or sub rate."""

    rate: Literal["main", "sub"]

    @property
    def delay_s(self) -> np.ndarray:
        """Current delay estimate per actuator (s)."""

    @property
    def amplitude_factor(self) -> np.ndarray:
        """Current amplitude factor per actuator (actual / command)."""

    def update(self, time_s: float, d_des: np.ndarray, d_act: np.ndarray,
               d_des_next: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """New ``(delay_s, amplitude_factor)`` after one observation."""

    def linear_model(self) -> LinearModel:
        """The estimator frozen at its current values (a constant)."""


@runtime_checkable
class OuterLoop(Protocol):
    """A controller around the inner loop that modifies every sub-step command (section 5.2.4)."""

    @property
    def delay_s(self) -> np.ndarray:
        """Delay the prediction uses (s)."""

    @property
    def amplitude_factor(self) -> np.ndarray:
        """Amplitude factor the prediction uses."""

    def modify(self, time_s: float, command: np.ndarray, d_act_prev: np.ndarray) -> np.ndarray:
        """The modified command (m) from the command and the last measured output."""

    def gains(self) -> Mapping[str, np.ndarray]:
        """Adaptive gains to record this sub-step (``{"mcsmd_KR": ...}``)."""

    def linear_model(self) -> LinearModel:
        """The controller with its gains frozen."""


@runtime_checkable
class SubstepGenerator(Protocol):
    """Main-step results -> sub-step commands (Eq. 6.1-6.3, section 6.2.5)."""

    strategy: str
    late_substeps: int

    def push(self, time_s: float, d_com: np.ndarray) -> None:
        """A new main-point command (m) for time ``time_s``."""

    def next(self, time_s: float) -> np.ndarray:
        """The command (m) at sub-step time ``time_s``."""

    def state_vector(self) -> np.ndarray:
        """Main-step points and last command (m), flattened (the linearised loop's state)."""

    def set_state_vector(self, x: np.ndarray) -> None:
        """Restart at ``t = 0`` from :meth:`state_vector` values."""


@runtime_checkable
class Twin(Protocol):
    """A digital twin of a lab rig for the discrepancy workflow (docs/discrepancy.md).

    Immutable (a frozen dataclass): :meth:`with_effect` returns a new twin and
    leaves this one unchanged.  :meth:`replay` is deterministic and side-effect
    free: two replays of one record are bit-identical.  Physical effects act
    inside the replay, sensor effects (``y = g y^(t - tau) + o``) on its output
    (:meth:`apply_sensors`), so the workflow can size a sensor effect without
    replaying.
    """

    effects: Sequence[Any]
    #: names of the record channels the replay is compared with
    compared: Sequence[str]

    @classmethod
    def from_scenario(cls, sc: Any) -> Twin:
        """The nominal twin of a scenario (raises ScenarioError naming the bad key)."""

    def with_effect(self, effect: Any) -> Twin:
        """A copy with one more effect."""

    def replay(self, measured: Any, *, timestep_s: float) -> dict[str, np.ndarray]:
        """The twin's compared channels (SI), one value per record sample, under the
        record's measured input; ``timestep_s`` is the physics step (s)."""

    def apply_sensors(self, sim: Mapping[str, np.ndarray], dt_s: float) -> dict[str, np.ndarray]:
        """The twin's sensor effects applied to simulated channels sampled every ``dt_s``."""

    def vocabulary(self) -> Sequence[str]:
        """The effect names this twin can add."""

    def example_effect(self, name: str) -> Any:
        """A small effect of vocabulary entry ``name`` (for the contract checker)."""
