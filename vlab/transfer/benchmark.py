"""The RTHS benchmark's transfer system and specimen as a vlab plant (Silva et al. 2020).

Silva, Gomez, Dyke et al., "Benchmark control problem for real-time hybrid
simulation", Mechanical Systems and Signal Processing 142 (2020) 106617.  The
numbers come from ``vlab/data/rths_benchmark/benchmark.json`` (a transcription of
the public MATLAB code, repository ``lihongweiseu/RTHS_benchmark_SMC``, commit
e27f618: ``F1_input_file.m``; keys ``plant``, ``physical_substructure``,
``instrumentation``).

Model (json ``plant.structure``): the servo-valve ``Gs`` drives the actuator
``Ga`` whose force ``p`` acts on the specimen ``Gest`` (``m_e``, ``c_e``,
``k_e``, json ``physical_substructure``); the specimen velocity feeds back
through ``a2 s`` (control-structure interaction) and its displacement ``y0``
closes the servo loop::

    q'' + beta1 q' + beta2 q = a1_beta0 (gain u - y0)
    p'  = -a3 p + q - a2 y0'
    m_e y0'' + c_e y0' + k_e y0 = p

so that ``y0 / u = gain * feedback(Gs * G0, 1)`` with ``G0 = feedback(Ga * Gest,
a2 s)``, the json's ``G_plant``.  States ``[q, q', p, y0, y0']``.

What the Simulink models of that repository show (read from the XML):

* ``vRTHS_MDOF_SimRT_PI.slx`` (the model run with the benchmark's sample PI
  controller, ``F2_controller_PI.m``): in ``ACTUATOR MODEL`` the command
  passes a Gain block ``gain`` before the servo-valve sum ``|+-`` (minus the
  specimen displacement ``X_int``), i.e. ``e = gain u - y0`` as above.  ``vRTHS_MDOF_SimRT.slx``
  (the SMC study's copy) has no ``gain`` block at all, so its plant is
  ``G_plant / gain``; this module follows the benchmark (gain on the command),
  which is also what makes ``X_m / u`` equal ``G_plant``.  The measured
  displacement is ``y0`` itself (sensor gain ``Gsnsr_DT = 1``).  Placing
  ``gain`` on the command rather than on the sensor (``X_m = gain y0``) gives
  the same ``X_m / u`` and keeps the measured force consistent with the
  measured displacement (``F = m_e y0'' + c_e y0' + k_e y0``).
* A Saturate block ``+/-8900`` sits on the actuator force ``p`` (output of
  ``1/(s+a3)``); the benchmark's evaluation stops a run whose
  ``max|Force_act| >= 8900`` (in ``F4_evaluation.m``, commented out in this
  copy).  Here the run is aborted (:class:`~vlab.core.errors.TestAborted`)
  when ``|F|`` reaches :data:`ACTUATOR_FORCE_LIMIT_N`, so the clipped regime
  is never simulated.
* ``SENSORS``: ``x_m = X_int + BLWN(rms_noise_DT)`` and ``f_e = F +
  BLWN(rms_noise_FT)``, Band-Limited White Noise blocks with sample time
  ``dt_rths``: the json's ``displacement_noise_rms`` (6.25e-14 m^2 s) and
  ``force_noise_rms`` (1.16e-3 N^2 s) are noise *powers* ``P``, the samples
  have standard deviation ``sqrt(P * fs)`` (16 um and 2.18 N).  ``f_e`` goes
  through a Unit Delay into the numerical substructure's force input with
  ``-MN^-1``: the force on the numerical part is ``-f_e``.  That one-sample
  delay belongs to the integration loop, not to this plant.
* The converters are in ``controller_model.slx`` (the controller the PI model
  references), at ``dt_rths``: A/D = Saturation then Quantizer, D/A =
  Quantizer then Saturation, limits ``+/-sat_limit`` (3.8) and interval
  ``quantize_int`` (2^-18).  No gain surrounds them, so they act on signals in
  metres (the "Volts" of ``F1_input_file.m`` is a comment): the clip is +/-3.8 m
  and the step 3.815 um.  A D/A converts the command to the plant, an A/D the
  tracking error ``y_p - x_m`` (and the target); the measured force is not
  converted.  Here the D/A acts on the command and the A/D on the measured
  displacement -- the same as converting the error, since the predicted
  target ``y_p`` is already on the grid (up to rounding ties).  The force
  carries noise only.  The Quantizer is ``q round(u / q)`` (MATLAB ``round``,
  ties away from zero).  The SMC copy ``vRTHS_MDOF_SimRT.slx`` has no
  converter blocks, although ``F1_input_file.m`` still defines ``sat_limit_*``
  and ``quantize_int``.

The plant runs at ``fs = 4096`` Hz (json ``instrumentation.fs_Hz``): the D/A
output is held (zero-order hold, exact discretisation) for each 1/4096 s step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import matrix_balance
from scipy.signal import cont2discrete

from vlab.core.errors import ScenarioError, TestAborted
from vlab.core.protocols import LinearModel
from vlab.core.types import InterfaceState
from vlab.numerical.benchmark_problem import (
    BenchmarkParams,
    load_benchmark,
)

__all__ = [
    "ACTUATOR_FORCE_LIMIT_N",
    "FS_HZ",
    "BenchmarkPlant",
    "continuous_state_space",
    "quantize",
    "transfer_function",
]

#: actuator force capacity (N), json ``instrumentation.actuator_force_limit_N``
ACTUATOR_FORCE_LIMIT_N = 8900.0
#: the benchmark's sampling rate (Hz), json ``instrumentation.fs_Hz``
FS_HZ = 4096.0
_DT = 1.0 / FS_HZ
def continuous_state_space(params: BenchmarkParams
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Continuous state space, input command ``u`` (m), outputs ``[X_m (m), F (N)]``.

    States ``[q, q', p, y0, y0']``; ``X_m = y0`` is the specimen (measured)
    displacement, ``F = p`` the actuator force on the specimen (positive
    pushing it along ``+y0``).  Noise and converters are not included.
    """
    p = params
    m, c, k = p.m_e_kg, p.c_e_N_s_m, p.k_e_N_m
    A = np.array([
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-p.beta2, -p.beta1, 0.0, -p.a1_beta0, 0.0],
        [1.0, 0.0, -p.a3, 0.0, -p.a2],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0 / m, -k / m, -c / m],
    ])
    B = np.array([[0.0], [p.a1_beta0 * p.gain], [0.0], [0.0], [0.0]])
    C = np.array([[0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0]])
    return A, B, C, np.zeros((2, 1))


def transfer_function(params: BenchmarkParams) -> Any:
    """``G_plant`` (command -> measured displacement) built as the json / F1 state it.

    ``Gest = 1/(m_e s^2 + c_e s + k_e)``, ``Ga = 1/(s + a3)``, ``Gs =
    a1_beta0/(s^2 + beta1 s + beta2)``, ``G0 = feedback(Ga Gest, a2 s)``,
    ``G_plant = gain feedback(Gs G0, 1)`` (a python-control ``TransferFunction``).
    """
    import control

    p = params
    s = control.tf("s")
    gest = control.tf([1.0], [p.m_e_kg, p.c_e_N_s_m, p.k_e_N_m])
    ga = control.tf([1.0], [1.0, p.a3])
    gs = control.tf([p.a1_beta0], [1.0, p.beta1, p.beta2])
    g0 = control.feedback(ga * gest, p.a2 * s)
    return p.gain * control.feedback(gs * g0, 1)


def quantize(x: float, step: float) -> float:
    """Simulink Quantizer: ``step * round(x / step)``, ties away from zero (MATLAB ``round``)."""
    r = x / step
    return step * math.copysign(math.floor(abs(r) + 0.5), r)


class BenchmarkPlant:
    """The benchmark's actuator + specimen with its converters and sensors (a vlab Plant).

    Per sub-step the D/A output of the command is held over ``sub_step_s /
    (1/4096 s)`` steps of the exact zero-order-hold discretisation; at its end
    the measured displacement (noise, then A/D) and force (noise) are sampled.
    ``measure().vel_m_s`` and ``acc_m_s2`` are the specimen's velocity and
    acceleration from the model's states: the benchmark measures neither.

    Parameters
    ----------
    params : BenchmarkParams
        Nominal (:func:`vlab.numerical.benchmark_problem.nominal_params`) or perturbed plant.
    sub_step_s : float
        Sub-step (s), a whole multiple of 1/4096 s.
    seed : int
        Seed of the sensor-noise generator (rewound by :meth:`reset`).
    noise : bool
        ``False`` turns the sensor noise off (converters stay).
    linear : bool
        ``True``: the plant's linear model alone, for the linearised loop of
        :mod:`vlab.margins` (no noise, no converters, no force limit), with
        :meth:`state_vector` / :meth:`set_state_vector`.
    """

    name = "benchmark"
    n_interface = 1

    def __init__(self, params: BenchmarkParams, sub_step_s: float, *, seed: int = 0,
                 noise: bool = True, linear: bool = False) -> None:
        t = float(sub_step_s)
        n = round(t * FS_HZ) if math.isfinite(t) else 0
        if n < 1 or abs(t - n * _DT) > 1e-12:
            raise ScenarioError("sub_step_ms", t * 1e3, "must be a whole multiple of 1/4096 s "
                                "(0.244140625 ms), the benchmark's sampling period")
        inst = load_benchmark()["instrumentation"]
        self.params = params
        self.t = n * _DT
        self.n_fs = n
        self.seed = seed
        self.linear = bool(linear)
        self.noise = bool(noise) and not self.linear
        self.saturation = float(inst["ad_da_saturation_V"])
        self.quantum = 2.0 ** -18
        self.force_limit_N = ACTUATOR_FORCE_LIMIT_N
        self.disp_noise_std_m = math.sqrt(inst["displacement_noise_rms"] * FS_HZ)
        self.force_noise_std_N = math.sqrt(inst["force_noise_rms"] * FS_HZ)
        A, B, C, D = continuous_state_space(params)
        self._lin = (A, B, C, D)
        # balance the states (a1_beta0 ~ 2e13 against 1/m_e ~ 0.03) before the matrix exponential
        _, (scale, _) = matrix_balance(A, permute=False, separate=True)
        Ab = A * scale[None, :] / scale[:, None]
        Bb = B / scale[:, None]
        Ad, Bd, _, _, _ = cont2discrete((Ab, Bb, C * scale[None, :], D), _DT, method="zoh")
        self._Ad = np.ascontiguousarray(Ad)
        self._bd = np.ascontiguousarray(Bd[:, 0])
        self._scale = scale
        # rows on the balanced state: y0, y0', y0'' (no direct input term), and p
        self._out = np.vstack([np.eye(5)[3], np.eye(5)[4], A[4]]) * scale[None, :]
        self._p_scale = float(scale[2])
        self._x_unit = -np.linalg.solve(Ab, Bb[:, 0])  # rest state per metre of held command
        self.tripped: str | None = None
        self.reset(np.zeros(1))

    # ------------------------------------------------------------------ converters
    def _da(self, u: float) -> float:
        if self.linear:
            return u
        s = self.saturation
        return min(max(quantize(u, self.quantum), -s), s)

    def _ad(self, y: float) -> float:
        if self.linear:
            return y
        s = self.saturation
        return quantize(min(max(y, -s), s), self.quantum)

    def _sample(self) -> None:
        """Sensor readings at the current time (noise drawn here, never in measure())."""
        y0, v, a = self._out @ self._z
        f = self._z[2] * self._p_scale
        nd = nf = 0.0
        if self.noise:
            nd, nf = self._rng.standard_normal(2)
        self._meas = (self._ad(y0 + self.disp_noise_std_m * nd), v, a,
                      f + self.force_noise_std_N * nf)

    # ------------------------------------------------------------------ protocol
    def reset(self, d0: np.ndarray) -> None:
        """At rest at specimen displacement ``d0`` (m), the command holding it; noise rewound."""
        d = float(np.asarray(d0, float).reshape(1)[0])
        u0 = d / float(self._out[0] @ self._x_unit)
        self._z = self._x_unit * u0
        self._u = self._da(u0)
        self._k = 0
        self.time_s = 0.0
        self.tripped = None
        self._rng = np.random.default_rng(self.seed)
        self._sample()

    def command(self, c_com: np.ndarray) -> None:
        """Command (m) for the next sub-step, through the D/A (quantise, clip)."""
        c = np.asarray(c_com, float).reshape(-1)
        if c.size != 1:
            raise ValueError(f"expected 1 command value, got {c.size}")
        self._u = self._da(float(c[0]))

    def advance(self) -> None:
        """One sub-step: ``n`` steps of 1/4096 s with the D/A output held; force interlock."""
        Ad, bd, u, z = self._Ad, self._bd, self._u, self._z
        lim = self.force_limit_N / self._p_scale
        for _ in range(self.n_fs):
            z = Ad @ z + bd * u
            self._k += 1
            if not abs(z[2]) < lim and not self.linear:  # NaN fails too
                self._z = z
                self.time_s = self._k * _DT
                self._trip(float(z[2] * self._p_scale))
        self._z = z
        self.time_s = self._k * _DT
        self._sample()

    def _trip(self, f: float) -> None:
        if math.isfinite(f):
            reason = (f"actuator act1 force limit +/-{self.force_limit_N / 1e3:g} kN "
                      f"reached ({f / 1e3:+.2f} kN)")
        else:
            reason = "actuator act1 non-finite state"
        self.tripped = reason
        raise TestAborted(reason, self.time_s)

    def measure(self) -> InterfaceState:
        """Measured displacement (m), model velocity/acceleration, force on the numerical part."""
        x, v, a, f = self._meas
        return InterfaceState.trusted(self.time_s, np.array([x]), np.array([v]),
                                      np.array([a]), np.array([-f]))

    def state_vector(self) -> np.ndarray:
        """The (balanced) state and the held command, flattened (the linearised loop's state)."""
        return np.concatenate([self._z, [self._u]])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector` (the readings are taken again, without noise)."""
        x = np.asarray(x, float)
        self._z, self._u = x[:5].copy(), float(x[5])
        self._sample()

    def state(self) -> np.ndarray:
        """The physical state ``[q, q', p, y0, y0']`` (a copy)."""
        return self._z * self._scale

    def controller_gains(self) -> dict[str, np.ndarray]:
        """The benchmark's plant has no inner-loop gains to record."""
        return {}

    def linear_model(self) -> LinearModel:
        """Continuous model: command (m) -> ``[X_m (m), force on the numerical part (N)]``.

        Without the converters, the noise and the 1/4096 s hold.
        """
        A, B, C, D = self._lin
        C = C * np.array([[1.0], [-1.0]])
        return LinearModel(A.copy(), B.copy(), C, D.copy(), None, ("act1_com_m",),
                           ("act1_disp_m", "act1_force_N"))
