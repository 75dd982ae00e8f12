"""Matplotlib figures of a run for the HTML reports (Agg backend, no display).

Each function takes ``timeseries.npz`` content and returns a list of
``(caption, figure)``; :mod:`vlab.viz.report` embeds them as PNG.

* :func:`sync_figures` -- the three synchronisation plots of Figure 5.4
  (section 5.3 of the reference): actual output against command, command
  against desired output, actual against desired output with the 45 degree
  line.
* :func:`history_figures` -- time histories (desired/command/actual,
  synchronisation error, interface force, energy injected by the
  interface, numerical DOFs with the reference solution where present).
* :func:`spectrum_figures` -- amplitude spectra of the interface response
  against the reference (Figures 6.7 and 6.10).
* :func:`estimate_figures` -- delay and amplitude-factor histories
  (Figure 5.9) and task CPU time, when the run has them; a channel that is
  constant throughout is left out (:func:`constant_channels` names them, so
  the report can say why).
* :func:`loop_figures` -- force-displacement loops (Figure 7.8).
* :func:`abort_figures` -- the last seconds before an abort.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.signal import get_window  # noqa: E402

from vlab.viz.channels import interface_dofs, interface_energy_J, time_base  # noqa: E402

__all__ = [
    "MAX_POINTS",
    "thin",
    "sync_figures",
    "history_figures",
    "spectrum_figures",
    "amplitude_spectrum",
    "auto_fmax_hz",
    "estimate_figures",
    "constant_channels",
    "ESTIMATE_LABELS",
    "TASK_LABELS",
    "loop_figures",
    "abort_figures",
]

#: Most points drawn per line (longer series are thinned by a stride)
MAX_POINTS = 8000


def thin(*arrays: np.ndarray) -> list[np.ndarray]:
    """Every k-th sample of each array so that at most :data:`MAX_POINTS` remain."""
    n = max((np.shape(a)[0] for a in arrays), default=0)
    k = max(1, int(np.ceil(n / MAX_POINTS)))
    return [np.asarray(a)[::k] for a in arrays]


def _mm(a) -> np.ndarray:
    return np.asarray(a, float) * 1e3


def sync_figures(data, actuator_names) -> list[tuple[str, plt.Figure]]:
    """Figure 5.4 per actuator: d_act vs d_com, d_com vs d_des, d_act vs d_des (mm)."""
    out = []
    for j, name in enumerate(actuator_names):
        d_des, d_com, d_act = thin(*(_mm(data[k])[:, j] for k in ("d_des", "d_com", "d_act")))
        # constrained layout: the equal-aspect panels keep their labels inside the figure
        fig, axes = plt.subplots(1, 3, figsize=(12, 4.4), layout="constrained")
        for ax, (x, y, xl, yl) in zip(axes, (
            (d_com, d_act, "actuator command d_com (mm)", "actual output d_act (mm)"),
            (d_des, d_com, "desired output d_des (mm)", "actuator command d_com (mm)"),
            (d_des, d_act, "desired output d_des (mm)", "actual output d_act (mm)"),
        ), strict=True):
            ax.plot(x, y, lw=0.6)
            lim = float(np.nanmax(np.abs(np.concatenate([x, y])))) if x.size else 1.0
            lim = lim * 1.05 if lim > 0 else 1.0
            ax.plot([-lim, lim], [-lim, lim], color="0.5", lw=0.8, ls="--", label="45 deg")
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
        fig.suptitle(f"{name}: synchronisation plots (Figure 5.4)")
        out.append((f"{name}: synchronisation plots", fig))
    return out


def history_figures(data, actuator_names) -> list[tuple[str, plt.Figure]]:
    """Time histories per actuator, and of the numerical substructure."""
    out = []
    t = np.asarray(data["time_s"], float)
    for j, name in enumerate(actuator_names):
        fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
        tt, d_des, d_com, d_act, f = thin(t, *(np.asarray(data[k], float)[:, j] for k in (
            "d_des", "d_com", "d_act", "force_N")))
        axes[0].plot(tt, d_des * 1e3, label="desired d_des")
        axes[0].plot(tt, d_com * 1e3, label="command d_com", alpha=0.7)
        axes[0].plot(tt, d_act * 1e3, label="actual d_act", ls="--")
        axes[0].set_ylabel("displacement (mm)")
        axes[0].legend(loc="upper right", fontsize=8)
        axes[1].plot(tt, (d_act - d_des) * 1e3, color="C3")
        axes[1].set_ylabel("d_act - d_des (mm)")
        axes[2].plot(tt, f * 1e-3, color="C4")
        axes[2].set_ylabel("interface force (kN)")
        e = interface_energy_J(data["force_N"][:, j], data["d_act"][:, j], data["d_des"][:, j])
        axes[3].plot(*thin(t, e), color="C3")
        axes[3].set_ylabel("energy injected (J)")
        axes[3].set_xlabel("experiment time (s)")
        fig.suptitle(f"{name}: time histories")
        out.append((f"{name}: time histories", fig))
    tm = np.asarray(data.get("main_time_s", np.zeros(0)), float)
    disp = np.asarray(data.get("main_disp_m", np.zeros((0, 0))), float)
    if tm.size and disp.ndim == 2 and disp.shape[1]:
        fig, ax = plt.subplots(figsize=(10, 3.5))
        cols = sorted({0, disp.shape[1] - 1, *interface_dofs(data, len(actuator_names))})
        names = list(np.asarray(data.get("dof_names", [f"DOF {c + 1}" for c in cols])))
        ref = _reference(data)
        for c in cols:
            label = names[c] if c < len(names) else f"DOF {c + 1}"
            ax.plot(*thin(tm, disp[:, c] * 1e3), label=f"{label} (test)")
            if ref is not None and c < ref[1].shape[1]:
                ax.plot(*thin(ref[0], ref[1][:, c] * 1e3), ls="--", label=f"{label} (reference)")
        ax.set_ylabel("numerical displacement (mm)")
        ax.set_xlabel("experiment time (s)")
        ax.legend(fontsize=8, loc="upper right")
        out.append(("numerical substructure", fig))
    return out


def _reference(data) -> tuple[np.ndarray, np.ndarray] | None:
    if "reference_time_s" not in data or "reference_disp_m" not in data:
        return None
    tr = np.asarray(data["reference_time_s"], float)
    return tr, np.asarray(data["reference_disp_m"], float).reshape(tr.size, -1)


def amplitude_spectrum(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum (Hann window, amplitude-corrected): ``(f_hz, |X|)``.

    A sine of amplitude ``a`` shows a peak of about ``a`` at its frequency
    (the frequency-domain plots of Figures 6.7 and 6.10 of the reference).
    """
    t, x = np.asarray(t, float), np.asarray(x, float)
    if t.size < 4:
        return np.zeros(0), np.zeros(0)
    dt = float(np.median(np.diff(t)))
    w = get_window("hann", x.size)
    spec = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2.0 / w.sum()
    return np.fft.rfftfreq(x.size, dt), spec


def spectrum_figures(data, actuator_names, *, f_max_hz: float | None = None
                     ) -> list[tuple[str, plt.Figure]]:
    """Amplitude spectra of the interface response (numerical when there is one)."""
    out = []
    tm = np.asarray(data.get("main_time_s", np.zeros(0)), float)
    disp = np.asarray(data.get("main_disp_m", np.zeros((0, 0))), float)
    ref = _reference(data)
    fig, ax = plt.subplots(figsize=(10, 3.5))
    drawn = False
    if tm.size > 4 and disp.ndim == 2 and disp.shape[1]:
        names = list(np.asarray(data.get("dof_names", [])))
        for c in interface_dofs(data, len(actuator_names)):
            label = names[c] if c < len(names) else f"DOF {c + 1}"
            ax.semilogy(*amplitude_spectrum(tm, disp[:, c] * 1e3), label=f"{label} (test)")
            if ref is not None and c < ref[1].shape[1]:
                ax.semilogy(*amplitude_spectrum(ref[0], ref[1][:, c] * 1e3), ls="--",
                            label=f"{label} (reference)")
            drawn = True
    else:
        t = np.asarray(data["time_s"], float)
        for j, name in enumerate(actuator_names):
            for key in ("d_des", "d_act"):
                ax.semilogy(*amplitude_spectrum(t, np.asarray(data[key], float)[:, j] * 1e3),
                            label=f"{name} {key}")
                drawn = True
    if not drawn:
        plt.close(fig)
        return out
    f_top = f_max_hz or auto_fmax_hz(data)
    ax.set_xlim(0, f_top)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (mm)")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("interface response spectrum (Figures 6.7, 6.10)")
    out.append(("interface response spectrum", fig))
    return out


def auto_fmax_hz(data) -> float:
    """Upper frequency of the spectra (Hz): twice the highest content of ``d_des`` (>= 5 Hz)."""
    t = np.asarray(data["time_s"], float)
    x = np.asarray(data["d_des"], float)
    if t.size < 8 or not np.any(x):
        return 50.0
    f, a = amplitude_spectrum(t, x[:, 0])
    above = f[a > 1e-3 * a.max()]
    return float(min(max(2.0 * above.max(), 5.0), f[-1])) if above.size else 50.0


#: estimate channel -> (axis label with unit, scale to that unit)
ESTIMATE_LABELS = {"delay_estimate_s": ("delay estimate (ms)", 1e3),
                   "amplitude_estimate": ("amplitude factor A (-)", 1.0)}
#: task channel -> axis label with unit
TASK_LABELS = {"main_cpu_us": "main-step CPU time (µs)", "sub_cpu_us": "sub-step CPU time (µs)",
               "turnaround_us": "turnaround (µs)",
               "extrapolated": "extrapolated sub-steps (count)"}


def constant_channels(data) -> dict[str, float]:
    """Estimate and task channels present but constant throughout: ``{key: value}``.

    Parameters
    ----------
    data : dict
        ``timeseries.npz`` content.

    Returns
    -------
    dict
        Channel -> its constant value in the unit of its axis label
        (:data:`ESTIMATE_LABELS`, :data:`TASK_LABELS`: the delay estimate in
        ms); :func:`estimate_figures` leaves these panels out.
    """
    out = {}
    for key in (*ESTIMATE_LABELS, *TASK_LABELS):
        if key not in data or (key in TASK_LABELS and time_base(data, key) is None):
            continue
        a = np.asarray(data[key], float)
        if a.size and np.all(np.isfinite(a)) and np.ptp(a) == 0:
            out[key] = float(a.flat[0]) * ESTIMATE_LABELS.get(key, ("", 1.0))[1]
    return out


def estimate_figures(data, actuator_names) -> list[tuple[str, plt.Figure]]:
    """Delay / amplitude-factor histories (Figure 5.9) and task CPU time, when present.

    Channels constant throughout (:func:`constant_channels`) are left out,
    and a figure with no channel left is not drawn.
    """
    out = []
    flat = constant_channels(data)
    panels = [(k, *ESTIMATE_LABELS[k]) for k in ESTIMATE_LABELS if k in data and k not in flat]
    if panels:
        fig, axes = plt.subplots(len(panels), 1, figsize=(10, 3 * len(panels)), sharex=True,
                                 squeeze=False)
        for ax, (key, lab, scale) in zip(axes[:, 0], panels, strict=True):
            tb = time_base(data, key)
            arr = np.asarray(data[key], float).reshape(np.shape(data[key])[0], -1)
            for c in range(arr.shape[1]):
                name = actuator_names[c] if arr.shape[1] == len(actuator_names) else f"c{c}"
                ax.plot(*thin(tb, arr[:, c] * scale), label=name)
            ax.set_ylabel(lab)
            ax.legend(fontsize=8, loc="upper right")
        axes[-1, 0].set_xlabel("experiment time (s)")
        fig.suptitle("delay and amplitude-factor estimates (Figure 5.9)")
        out.append(("delay and amplitude-factor estimates", fig))
    tasks = [k for k in TASK_LABELS if k in data and k not in flat
             and time_base(data, k) is not None]
    if tasks:
        fig, axes = plt.subplots(len(tasks), 1, figsize=(10, 2.4 * len(tasks)), sharex=True,
                                 squeeze=False)
        for ax, key in zip(axes[:, 0], tasks, strict=True):
            ax.plot(*thin(time_base(data, key), np.asarray(data[key], float)), lw=0.7)
            ax.set_ylabel(TASK_LABELS[key], fontsize=8)
        axes[-1, 0].set_xlabel("experiment time (s)")
        fig.suptitle("task CPU time" + (" and extrapolated sub-steps" if "extrapolated" in tasks
                                        else ""))
        out.append(("task timing", fig))
    return out


def loop_figures(data, actuator_names) -> list[tuple[str, plt.Figure]]:
    """Interface force against actual displacement, per actuator (Figure 7.8)."""
    n = len(actuator_names)
    if not n:
        return []
    fig, axes = plt.subplots(1, n, figsize=(5 * n, 4.2), squeeze=False)
    for j, (ax, name) in enumerate(zip(axes[0], actuator_names, strict=True)):
        d, f = thin(_mm(data["d_act"])[:, j], np.asarray(data["force_N"], float)[:, j] * 1e-3)
        ax.plot(d, f, lw=0.6)
        ax.set_xlabel(f"{name} actual displacement (mm)")
        ax.set_ylabel("interface force (kN)")
        ax.set_title(name)
    fig.suptitle("force-displacement loops (Figure 7.8)")
    return [("force-displacement loops", fig)]


def abort_figures(data, actuator_names, abort_time_s: float | None, reason: str,
                  window_s: float = 2.0) -> list[tuple[str, plt.Figure]]:
    """The last ``window_s`` seconds before the abort, with its reason."""
    t = np.asarray(data["time_s"], float)
    if not t.size:
        return []
    t_end = float(abort_time_s) if abort_time_s is not None else float(t[-1])
    sel = (t >= t_end - window_s) & (t <= t_end + 1e-12)
    if not sel.any():
        sel = slice(None)
    fig, axes = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    for j, name in enumerate(actuator_names):
        axes[0].plot(t[sel], _mm(data["d_des"])[sel, j], label=f"{name} d_des")
        axes[0].plot(t[sel], _mm(data["d_act"])[sel, j], ls="--", label=f"{name} d_act")
        axes[1].plot(t[sel], np.asarray(data["force_N"], float)[sel, j] * 1e-3, label=name)
    for ax in axes:
        ax.axvline(t_end, color="C3", lw=1.0)
    axes[0].set_ylabel("displacement (mm)")
    axes[0].legend(fontsize=8, loc="upper left")
    axes[1].set_ylabel("interface force (kN)")
    axes[1].set_xlabel("experiment time (s)")
    fig.suptitle(f"last {window_s:g} s before the abort: {reason}", fontsize=10)
    return [("last seconds before the abort", fig)]
