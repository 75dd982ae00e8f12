"""The compiled DSP sub-step of the servo-hydraulic plant (numba), physics stepped in C.

:meth:`ServoHydraulicPlant.advance <vlab.transfer.servo.ServoHydraulicPlant.advance>`
has a plain-Python reference, the chain of objects of
:mod:`vlab.transfer.actuator` and :mod:`vlab.transfer.controller`.  This
module is the same sub-step written over flat arrays (layout in
:mod:`vlab.transfer.layout`) and compiled with numba:
for every physics step of the sub-step, the 8800 control period when one
starts (command chain, feedback transducer, PIDL law with delta-P
stabilisation), the valve, chamber and seal-friction step of each actuator
(:meth:`HydraulicActuator.step <vlab.transfer.actuator.HydraulicActuator.step>`),
then MuJoCo's ``mj_step`` called straight from the compiled loop through its
C entry point, with no Python round trip per physics step.  The equations
and the order of the floating-point operations are the reference's, so the
two paths agree to the last bit (``tests/transfer/test_kernel.py``).

:func:`compiled_sub_step` gives the compiled :func:`sub_steps`, or ``None`` with a
one-line notice when numba is missing or cannot compile; the plant then
runs the reference path.  Compilation is cached on disk (numba's
``cache=True``), so it is paid once per installation, not per run.
"""

from __future__ import annotations

import ctypes
import math
import sys
from collections.abc import Callable
from pathlib import Path

from vlab.transfer.layout import (
    C_AHP,
    C_ALAG,
    C_CHAIN_A,
    C_CHAIN_LSB,
    C_KD,
    C_KDP,
    C_KI,
    C_LSB0,
    C_MLC,
    C_P,
    C_SCALE,
    C_SIGMA0,
    C_T,
    I_CHAIN_I,
    I_CI,
    I_DA,
    I_DRIVE,
    I_FORCE_MODE,
    I_NBUF,
    I_NWQ,
    I_NWV,
    I_QA,
    N_CONST,
    N_INT,
    N_STATE,
    S_CMD,
    S_DPPREV,
    S_EPREV,
    S_FLC,
    S_HP,
    S_INT,
    S_P1,
    S_P2,
    S_U,
    S_UCTRL,
    S_UPID,
    S_URAW,
    S_VV,
    S_XV,
    S_Y,
)

__all__ = ["compiled_sub_step", "mj_step_c", "step_many", "sub_steps"]


def _jit(fn):
    """``numba.njit(cache=True)`` when numba imports, else the plain function."""
    try:
        import numba
    except ImportError:
        return fn
    return numba.njit(cache=True, nogil=True)(fn)


@_jit
def sub_steps(step, mp, dp, qpos, qvel, qacc, ctrl, n_steps, j0, tick, ints, const, state,
              buf, wq_i, wq_w, wv_i, wv_w, noise, nk, drive, commands, limits, force_scale,
              out):
    """DSP sub-steps of every channel, one per row of ``commands``; returns the rows completed.

    Each sub-step: the interface channels hold their row of ``commands``;
    for every physics step, an 8800 control period when one starts (command
    chain, feedback transducer, PIDL law), the hydraulics of every channel,
    ``mj_step``; then the interlocks (stroke, force, velocity, a NaN fails
    them all) and the DSP's acquisition.  A tripped interlock ends the call
    before its row is written, the state left as it tripped.

    Parameters
    ----------
    step : callable
        ``mj_step(model*, data*)`` (:func:`mj_step_c`).
    mp, dp : int
        Addresses of the ``mjModel`` and ``mjData``.
    qpos, qvel, qacc, ctrl : ndarray
        The ``mjData`` arrays (views: the C step updates them in place).
    n_steps, j0, tick : int
        Physics steps per sub-step, physics steps since reset, physics steps
        per 8800 control period (section 3.1.3).
    ints, const, state : ndarray
        Per channel (rows, interface channels first): addresses and flags,
        constants, state.
    buf : ndarray
        Per channel: the command chain's latency ring (``ints[:, I_NBUF]`` used).
    wq_i, wq_w, wv_i, wv_w : ndarray
        Per channel: the load cell's linear weights on ``qpos`` and ``qvel``.
    noise : ndarray
        Row ``4 c + s``: the pre-drawn noise of transducer ``s`` of channel ``c``
        (enough for the call: :meth:`PackedChannels.ensure`).
    nk : ndarray
        Per noise row: next index, and (``nk[r + rows]``) the valid length.
    drive : ndarray
        Per channel: the drive command of each control period of the call.
    commands : ndarray
        ``(sub-steps, interface channels)``: the DSP output held over each sub-step.
    limits : ndarray
        Stroke (m), force (N) and velocity (m/s) interlocks.
    force_scale : float
        Interface force multiplier.
    out : ndarray
        ``(sub-steps, interface channels, 4)``: measured displacement (m),
        velocity (m/s), acceleration (m/s^2) and interface force (N).
    """
    n_ch, n_if = ints.shape[0], commands.shape[1]
    period = 0
    j = j0
    for k in range(commands.shape[0]):
        for c in range(n_if):
            state[c, S_CMD] = commands[k, c]
        for _ in range(n_steps):
            if j % tick == 0:  # a control period of the 8800 starts
                for c in range(n_ch):
                    if ints[c, I_DRIVE] != 0:
                        state[c, S_CMD] = drive[c, period]
                    _control_period(c, qpos, qvel, qacc, ints, const, state, buf, wq_i, wq_w,
                                    wv_i, wv_w, noise, nk)
                period += 1
            for c in range(n_ch):
                ctrl[ints[c, I_CI]] = _hydraulics(c, state[c, S_U], qpos[ints[c, I_QA]],
                                                  qvel[ints[c, I_DA]], const, state)
            step(mp, dp)
            j += 1
        for c in range(n_ch):
            x, v = qpos[ints[c, I_QA]], qvel[ints[c, I_DA]]
            f = _load_cell(c, qpos, qvel, qacc, ints, const, wq_i, wq_w, wv_i, wv_w)
            state[c, S_FLC] = f
            if not (abs(x) <= limits[0] and abs(f) <= limits[1] and abs(v) <= limits[2]):
                return k
        for c in range(n_if):
            da = ints[c, I_DA]
            out[k, c, 0] = _read(4 * c + 2, qpos[ints[c, I_QA]], const[c, C_LSB0 + 2],
                                 const[c, C_SIGMA0 + 2], noise, nk)
            out[k, c, 1] = qvel[da]
            out[k, c, 2] = qacc[da]
            out[k, c, 3] = -force_scale * _read(4 * c + 3, state[c, S_FLC],
                                                const[c, C_LSB0 + 3], const[c, C_SIGMA0 + 3],
                                                noise, nk)
    return commands.shape[0]


@_jit
def _control_period(c, qpos, qvel, qacc, ints, const, state, buf, wq_i, wq_w, wv_i, wv_w,
                    noise, nk):
    """One 8800 control period of channel ``c``: command chain, feedback, PIDL (section 3.1.1)."""
    ref = _chain(c, state[c, S_CMD], ints, const, state, buf)
    if ints[c, I_FORCE_MODE] != 0:
        fb = _read(4 * c + 1, _load_cell(c, qpos, qvel, qacc, ints, const, wq_i, wq_w, wv_i,
                                         wv_w), const[c, C_LSB0 + 1], const[c, C_SIGMA0 + 1],
                   noise, nk)
    else:
        fb = _read(4 * c, qpos[ints[c, I_QA]], const[c, C_LSB0], const[c, C_SIGMA0], noise, nk)
    state[c, S_U] = _pidl(c, ref, fb, (state[c, S_P1] - state[c, S_P2]) / const[c, 7], const,
                          state)


@_jit
def step_many(step, mp, dp, n_steps):
    """``n_steps`` calls of ``mj_step`` from compiled code, controls held (the physics alone)."""
    for _ in range(n_steps):
        step(mp, dp)


@_jit
def _read(r, value, lsb, sigma, noise, nk):
    """:meth:`Transducer.read <vlab.transfer.controller.Transducer.read>` on noise row ``r``."""
    if sigma != 0.0:
        value += noise[r, nk[r]]
        nk[r] += 1
    return round(value / lsb) * lsb


@_jit
def _load_cell(c, qpos, qvel, qacc, ints, const, wq_i, wq_w, wv_i, wv_w):
    """Load-cell force (N): reacting mass times acceleration plus the linear link force."""
    f = const[c, C_MLC] * qacc[ints[c, I_DA]]
    for k in range(ints[c, I_NWQ]):
        f += wq_w[c, k] * qpos[wq_i[c, k]]
    for k in range(ints[c, I_NWV]):
        f += wv_w[c, k] * qvel[wv_i[c, k]]
    return f


@_jit
def _chain(c, dsp_output, ints, const, state, buf):
    """:meth:`CommandChain.update <vlab.transfer.controller.CommandChain.update>`."""
    lsb = const[c, C_CHAIN_LSB]
    x = round(dsp_output / lsb) * lsb
    y = x + const[c, C_CHAIN_A] * (state[c, S_Y] - x)
    state[c, S_Y] = y
    n = ints[c, I_NBUF]
    if n == 0:
        return y
    i = ints[c, I_CHAIN_I]
    out = buf[c, i]
    buf[c, i] = y
    ints[c, I_CHAIN_I] = (i + 1) % n
    return out


@_jit
def _pidl(c, reference, feedback, load_pressure, const, state):
    """:meth:`PIDLController.update <vlab.transfer.controller.PIDLController.update>`."""
    e = (reference - feedback) * const[c, C_SCALE]
    raw = const[c, C_P] * e + state[c, S_INT] + const[c, C_KD] * (e - state[c, S_EPREV]) \
        / const[c, C_T]
    state[c, S_EPREV] = e
    a_hp = const[c, C_AHP]
    state[c, S_HP] = a_hp * (state[c, S_HP] + load_pressure - state[c, S_DPPREV])
    state[c, S_DPPREV] = load_pressure
    u_pid = state[c, S_UPID] + const[c, C_ALAG] * (raw - state[c, S_UPID])
    state[c, S_UPID] = u_pid
    u = u_pid - const[c, C_KDP] * state[c, S_HP]
    if u > 1.0:
        u = 1.0
    elif u < -1.0:
        u = -1.0
    ki = const[c, C_KI]
    if ki != 0.0 and not ((u >= 1.0 and e > 0) or (u <= -1.0 and e < 0)):
        state[c, S_INT] += ki * const[c, C_T] * e
    state[c, S_URAW] = raw
    state[c, S_UCTRL] = u
    return u


@_jit
def _hydraulics(c, u, x, v, const, state):
    """:meth:`HydraulicActuator.step <vlab.transfer.actuator.HydraulicActuator.step>`.

    Spool by its exact zero-order hold, chamber pressures by linearly
    implicit Euler on the orifice law (sqrt, linear within ``dp_lin``),
    Stribeck excess and viscous seal friction; returns the piston force (N).
    """
    k = const[c]
    p00, p01, p10, p11, g0, g1_ = k[0], k[1], k[2], k[3], k[4], k[5]
    kv, ps, pr, area, cl, bdt, v0, kl, dpl = k[6], k[7], k[8], k[9], k[10], k[11], k[12], \
        k[13], k[14]
    fst, vs, cs = k[15], k[16], k[17]
    xv0, vv0 = state[c, S_XV], state[c, S_VV]
    xv = p00 * xv0 + p01 * vv0 + g0 * u
    vv = p10 * xv0 + p11 * vv0 + g1_ * u
    if xv > 1.0:
        xv, vv = 1.0, 0.0
    elif xv < -1.0:
        xv, vv = -1.0, 0.0
    state[c, S_XV], state[c, S_VV] = xv, vv
    p1, p2 = state[c, S_P1], state[c, S_P2]
    if xv >= 0.0:
        a, b = ps - p1, p2 - pr
        sgn = 1.0
    else:
        a, b = p1 - pr, ps - p2
        sgn = -1.0
    s1, d1 = _orifice(a, kl, dpl)
    s2, d2 = _orifice(b, kl, dpl)
    kx = kv * xv
    q1, q2 = kx * s1, kx * s2
    g1, g2 = sgn * kx * d1, sgn * kx * d2
    av = area * v
    leak = cl * (p1 - p2)
    c1 = bdt / (v0 + area * x)
    c2 = bdt / (v0 - area * x)
    p1 = p1 + c1 * (q1 - av - leak) / (1.0 + c1 * (g1 + cl))
    p2 = p2 + c2 * (-q2 + av + leak) / (1.0 + c2 * (g2 + cl))
    p1 = pr if p1 < pr else (ps if p1 > ps else p1)
    p2 = pr if p2 < pr else (ps if p2 > ps else p2)
    state[c, S_P1], state[c, S_P2] = p1, p2
    r = v / vs
    return area * (p1 - p2) - fst * math.exp(-r * r) * math.tanh(4.0 * r) - cs * v


@_jit
def _orifice(dp, kl, dpl):
    """``sqrt`` orifice law linear within ``+/- dpl``: (value, slope)."""
    if dp >= dpl:
        s = math.sqrt(dp)
        return s, 0.5 / s
    if dp <= -dpl:
        s = -math.sqrt(-dp)
        return s, -0.5 / s
    return dp * kl, kl


_COMPILED: list = []  # [(kernel, mj_step)] or [(None, None)], filled on first use

_WARM_UP_XML = """<mujoco><option timestep="1e-4"/><worldbody><body><joint name="x" type="slide"
axis="1 0 0"/><geom size="0.1" mass="1"/></body></worldbody><actuator><motor joint="x"/></actuator>
</mujoco>"""


def mj_step_c():
    """MuJoCo's C ``mj_step(const mjModel*, mjData*)`` as a ctypes function."""
    import mujoco

    here = Path(mujoco.__file__).parent
    libs = sorted(here.glob("libmujoco.so*")) + sorted(here.glob("libmujoco*.dylib"))
    if not libs:
        raise OSError(f"no libmujoco in {here}")
    fn = ctypes.CDLL(str(libs[0])).mj_step
    fn.argtypes = (ctypes.c_void_p, ctypes.c_void_p)
    fn.restype = None
    return fn


def _warm_up(kernel, step) -> None:
    """Compile (or load from the cache) the kernel's one signature on a one-body model."""
    import mujoco
    import numpy as np

    m = mujoco.MjModel.from_xml_string(_WARM_UP_XML)
    d = mujoco.MjData(m)
    f, i = np.zeros((1, N_CONST)), np.zeros((1, N_INT), dtype=np.int64)
    f[0, [7, 12, 14, 16]] = 1.0  # p_s, V0, dp_lin, v_s: no division by zero
    f[0, C_CHAIN_LSB] = f[0, C_T] = 1.0
    f[0, C_LSB0:C_LSB0 + 4] = 1.0
    z = np.zeros((1, 1))
    kernel(step, m._address, d._address, d.qpos, d.qvel, d.qacc, d.ctrl, 1, 0, 1, i, f,
           np.zeros((1, N_STATE)), z.copy(), np.zeros((1, 1), dtype=np.int64), z.copy(),
           np.zeros((1, 1), dtype=np.int64), z.copy(), np.zeros((4, 1)),
           np.zeros(8, dtype=np.int64), z.copy(), np.zeros((1, 1)), np.ones(3), 1.0,
           np.zeros((1, 1, 4)))


def compiled_sub_step() -> tuple[Callable | None, Callable | None]:
    """``(kernel, mj_step)`` compiled with numba, or ``(None, None)`` with a notice on stderr.

    The notice is printed once per process; the plant then runs the
    plain-Python reference path, which gives the same results, slower.
    """
    if not _COMPILED:
        try:
            import numba  # noqa: F401 - only to know it is there

            step = mj_step_c()
            _warm_up(sub_steps, step)
            _COMPILED.append((sub_steps, step))
        except Exception as exc:  # noqa: BLE001 - any failure means: run the reference
            why = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            sys.stderr.write(f"vlab: compiled kernels unavailable ({type(exc).__name__}: {why}); "
                             "running the reference Python path\n")
            _COMPILED.append((None, None))
    return _COMPILED[0]
