"""The servo-hydraulic plant's channels as flat arrays, for the compiled sub-step.

:class:`PackedChannels` copies the constants and state of the plant's
channel objects (:class:`~vlab.transfer.actuator.HydraulicActuator`,
:class:`~vlab.transfer.controller.PIDLController`,
:class:`~vlab.transfer.controller.CommandChain`, the four
:class:`~vlab.transfer.controller.Transducer` s) into the arrays
:func:`vlab.transfer.kernel.sub_step` works on, and back
(:meth:`PackedChannels.unpack`) whenever the objects are read.  The
transducers' noise is drawn from each transducer's own seeded generator in
the same 8192-value blocks as the reference, so the noise sequence is the
same.
"""

from __future__ import annotations

import numpy as np

from vlab.transfer import kernel as kn
from vlab.transfer import layout as lay
from vlab.transfer.controller import NOISE_BLOCK

__all__ = ["PackedChannels"]

# state columns of the actuator, the PIDL controller and the channel
_HYD = [lay.S_XV, lay.S_VV, lay.S_P1, lay.S_P2]
_PIDL = [lay.S_INT, lay.S_EPREV, lay.S_UCTRL, lay.S_URAW, lay.S_UPID, lay.S_HP, lay.S_DPPREV]
_CHANNEL = [lay.S_Y, lay.S_CMD, lay.S_U, lay.S_FLC]


def _lsb(full_scale: float, bits: int) -> float:
    """One code of a ``bits`` converter over +/-``full_scale`` (as ``controller.quantise``)."""
    return 2.0 * full_scale / (1 << bits)


class PackedChannels:
    """Constants and state of every channel of a plant, one row each.

    Parameters
    ----------
    channels : sequence of servo channels
        The plant's channels (interface first), at rest (just reset).
    steps_per_sub_step, steps_per_period : int
        The plant's two integer clocks (physics steps).
    """

    def __init__(self, channels, steps_per_sub_step: int,
                 steps_per_period: int) -> None:
        n = len(channels)
        self.channels = list(channels)
        self.per_sub, self.tick = int(steps_per_sub_step), int(steps_per_period)
        self.ints = np.zeros((n, lay.N_INT), dtype=np.int64)
        self.const = np.zeros((n, lay.N_CONST))
        self.state = np.zeros((n, lay.N_STATE))
        nbuf = max([len(ch.chain.buf) for ch in channels] + [1])
        self.buf = np.zeros((n, nbuf))
        nwq = max([len(ch.wq) for ch in channels] + [1])
        nwv = max([len(ch.wv) for ch in channels] + [1])
        self.wq_i, self.wq_w = np.zeros((n, nwq), dtype=np.int64), np.zeros((n, nwq))
        self.wv_i, self.wv_w = np.zeros((n, nwv), dtype=np.int64), np.zeros((n, nwv))
        self.noise = np.zeros((4 * n, 2 * NOISE_BLOCK))
        self.nk = np.zeros(8 * n, dtype=np.int64)
        self.drive = np.zeros((n, 1))
        self.driven = [c for c, ch in enumerate(channels) if ch.drive is not None]
        for c, ch in enumerate(channels):
            self._constants(c, ch)
        self.pack()

    def _constants(self, c: int, ch) -> None:
        """Row ``c`` of ``ints``, ``const`` and the load-cell weights."""
        ctrl, chain = ch.ctrl, ch.chain
        self.ints[c, [lay.I_QA, lay.I_DA, lay.I_CI]] = ch.qa, ch.da, ch.ci
        self.ints[c, lay.I_FORCE_MODE] = int(ch.force_mode)
        self.ints[c, lay.I_DRIVE] = int(ch.drive is not None)
        self.ints[c, lay.I_NBUF] = len(chain.buf)
        self.ints[c, lay.I_NWQ], self.ints[c, lay.I_NWV] = len(ch.wq), len(ch.wv)
        for k, (i, w) in enumerate(ch.wq):
            self.wq_i[c, k], self.wq_w[c, k] = i, w
        for k, (i, w) in enumerate(ch.wv):
            self.wv_i[c, k], self.wv_w[c, k] = i, w
        row = self.const[c]
        row[:18] = ch.hyd._k
        pidl = [lay.C_P, lay.C_KI, lay.C_KD, lay.C_T, lay.C_ALAG, lay.C_SCALE, lay.C_KDP, lay.C_AHP]
        row[pidl] = (
            ctrl.P, ctrl.Ki, ctrl.Kd, ctrl.T, ctrl.a_lag, ctrl.scale, ctrl.Kdp, ctrl.a_hp)
        row[lay.C_CHAIN_LSB], row[lay.C_CHAIN_A] = _lsb(chain.fs, chain.bits), chain.a
        row[lay.C_MLC] = ch.mlc
        for s, t in enumerate((ch.lvdt, ch.lc, ch.dsp_adc, ch.dsp_force_adc)):
            row[lay.C_LSB0 + s], row[lay.C_SIGMA0 + s] = _lsb(t.fs, t.bits), t.sigma

    # ---------------------------------------------------------------- state
    def pack(self) -> None:
        """Objects -> arrays (after a reset of the objects): state, chain rings, fresh noise."""
        st = self.state
        for c, ch in enumerate(self.channels):
            h, p, chain = ch.hyd, ch.ctrl, ch.chain
            st[c, _HYD] = h.xv, h.vv, h.p1, h.p2
            st[c, _PIDL] = p.integral, p.e_prev, p.u, p.u_raw, p.u_pid, p.hp, p.dp_prev
            st[c, _CHANNEL] = chain.y, ch.cmd, ch.u, ch.f_lc
            self.buf[c, :len(chain.buf)] = chain.buf
            self.ints[c, lay.I_CHAIN_I] = chain.i
        rows = self.noise.shape[0]
        self.nk[:] = 0
        for r in range(rows):
            if self._transducer(r).sigma:
                self._draw(r)
            else:  # a noise-free transducer reads none
                self.nk[rows + r] = np.iinfo(np.int64).max

    def unpack(self) -> None:
        """Arrays -> objects, so that readouts of the channel objects see the current state."""
        st = self.state
        for c, ch in enumerate(self.channels):
            h, p, chain = ch.hyd, ch.ctrl, ch.chain
            h.xv, h.vv, h.p1, h.p2 = (float(v) for v in st[c, _HYD])
            p.integral, p.e_prev, p.u, p.u_raw, p.u_pid, p.hp, p.dp_prev = (
                float(v) for v in st[c, _PIDL])
            chain.y, ch.cmd, ch.u, ch.f_lc = (float(v) for v in st[c, _CHANNEL])
            chain.buf = [float(v) for v in self.buf[c, :len(chain.buf)]]
            chain.i = int(self.ints[c, lay.I_CHAIN_I])

    def _transducer(self, r: int):
        ch = self.channels[r // 4]
        return (ch.lvdt, ch.lc, ch.dsp_adc, ch.dsp_force_adc)[r % 4]

    def _draw(self, r: int) -> None:
        """Row ``r``: keep its unread values, append the transducer's next block."""
        t = self._transducer(r)
        rows = self.noise.shape[0]
        k, n = self.nk[r], self.nk[rows + r]
        left = n - k
        self.noise[r, :left] = self.noise[r, k:n]
        self.noise[r, left:left + NOISE_BLOCK] = t.draw_block()
        self.nk[r], self.nk[rows + r] = 0, left + NOISE_BLOCK

    def ensure(self, n_sub: int) -> None:
        """Enough noise in every row for ``n_sub`` sub-steps (each reads a row at most once
        per control period and once for the DSP)."""
        rows = self.noise.shape[0]
        reads = n_sub * (self.per_sub // self.tick + 2)
        if (self.nk[rows:] - self.nk[:rows]).min() >= reads:
            return
        width = reads + NOISE_BLOCK
        if self.noise.shape[1] < width:  # a longer batch than any before
            grown = np.zeros((rows, width))
            grown[:, :self.noise.shape[1]] = self.noise
            self.noise = grown
        for r in range(rows):
            while self.nk[rows + r] - self.nk[r] < reads:
                self._draw(r)

    def read_dsp(self, c: int, disp_m: float, force_N: float) -> tuple[float, float]:
        """The DSP's LVDT and load-cell readings of channel ``c`` now (the kernel's ``_read``)."""
        row = self.const[c]
        return (kn._read(4 * c + 2, disp_m, row[lay.C_LSB0 + 2], row[lay.C_SIGMA0 + 2], self.noise,
                         self.nk),
                kn._read(4 * c + 3, force_N, row[lay.C_LSB0 + 3], row[lay.C_SIGMA0 + 3], self.noise,
                         self.nk))

    # ---------------------------------------------------------------- drives
    def evaluate_drives(self, t0_s: float, dt_s: float, j0: int, n_sub: int) -> None:
        """The driven channels' commands at the control periods of the next ``n_sub`` sub-steps.

        The times are MuJoCo's own clock, ``time += timestep`` per physics
        step, so the drive sees the same time as in the reference path.
        """
        n_steps = n_sub * self.per_sub
        periods = -(-n_steps // self.tick) + 1
        if self.drive.shape[1] < periods:
            self.drive = np.zeros((self.drive.shape[0], periods))
        t, k = t0_s, 0
        for j in range(j0, j0 + n_steps):
            if j % self.tick == 0:
                for c in self.driven:
                    self.drive[c, k] = self.channels[c].drive(t)
                k += 1
            t += dt_s
