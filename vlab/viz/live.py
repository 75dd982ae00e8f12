"""Live Rerun stream of a running experiment (``vlab run --viewer`` / ``--connect URL``).

While the executive runs, :class:`LiveSink` receives, about every simulated
second, the rows logged since the previous call and sends each series as one
``rr.send_columns`` batch (the same entity paths and ``sim_time`` timeline
as ``recording.rrd``, see :mod:`vlab.viz.recording`)::

    /actuators/actK/d_des_mm, d_com_mm, d_act_mm, sync_error_mm, force_kN
    /numerical/<dof>_mm
    /events                              abort reason of an aborted run

The 3D scene, energies and estimates are not streamed (they need the whole
run); they are in ``recording.rrd``, which every run still writes.

:func:`open_live` makes the stream: ``viewer=True`` spawns the Rerun viewer,
``connect_url`` connects to a viewer already open.  Without a display
(neither ``$DISPLAY`` nor ``$WAYLAND_DISPLAY`` on Linux) or when the spawn
fails, it returns no sink and a one-line notice, and the run falls back to
the file.  The executive never imports this module: the CLI passes the sink
as a callable (:func:`vlab.runs.run_scenario`).
"""

from __future__ import annotations

import os
import sys

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from vlab.viz.channels import decimation_stride

__all__ = ["LiveSink", "has_display", "open_live"]

#: window key -> (entity leaf, scale to the logged unit); d_act - d_des is added
_SERIES = {"d_des": ("d_des_mm", 1e3), "d_com": ("d_com_mm", 1e3), "d_act": ("d_act_mm", 1e3),
           "force_N": ("force_kN", 1e-3)}


def has_display() -> bool:
    """Whether a viewer window can open: an X11 or Wayland display (always on macOS/Windows)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _time(t: np.ndarray) -> list:
    return [rr.TimeColumn("sim_time", duration=np.asarray(t, float))]


def _scalars(rec: rr.RecordingStream, path: str, t: np.ndarray, v: np.ndarray) -> None:
    rec.send_columns(path, indexes=_time(t),
                     columns=rr.Scalars.columns(scalars=np.asarray(v, np.float64)))


class LiveSink:
    """Sends each batch of a running experiment to a Rerun stream.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The stream (connected to a viewer, or any other sink).
    record_rate_hz : float, optional
        Decimate the sub-step series to about this rate (``--record-rate``).
    """

    def __init__(self, rec: rr.RecordingStream, record_rate_hz: float | None = None) -> None:
        self.rec = rec
        self.record_rate_hz = record_rate_hz
        self.batches = 0  # calls that sent data
        self._styled = False
        self._entities: list[str] = []

    def _style(self, actuators: list[str], dofs: list[str]) -> None:
        for a in actuators:
            for leaf in (*(v[0] for v in _SERIES.values()), "sync_error_mm"):
                path = f"/actuators/{a}/{leaf}"
                self.rec.log(path, rr.SeriesLines(names=f"{a} {leaf}"), static=True)
                self._entities.append(path)
        self._entities += [f"/numerical/{d}_mm" for d in dofs]
        self.rec.send_blueprint(rrb.Blueprint(rrb.Vertical(
            rrb.TimeSeriesView(name="interface displacements (mm)", origin="/actuators",
                               contents=["/actuators/**/d_des_mm", "/actuators/**/d_com_mm",
                                         "/actuators/**/d_act_mm"]),
            rrb.TimeSeriesView(name="synchronisation error d_act - d_des (mm)",
                               origin="/actuators", contents=["/actuators/**/sync_error_mm"]),
            rrb.TimeSeriesView(name="interface force (kN)", origin="/actuators",
                               contents=["/actuators/**/force_kN"]),
            rrb.TimeSeriesView(name="numerical substructure (mm)", origin="/numerical"),
        ), collapse_panels=True))
        self._styled = True

    def __call__(self, t_s: float, window: dict) -> None:
        """Send the rows of ``window`` (the last second) as one batch per series.

        ``window`` holds ``time_s`` and ``d_des``/``d_com``/``d_act``/``force_N``
        (rows x actuators), ``actuator_names``, and optionally ``main_time_s``,
        ``main_disp_m`` (rows x DOFs) and ``dof_names``.
        """
        t = np.asarray(window.get("time_s", ()), float)
        actuators = list(window.get("actuator_names", ()))
        dofs = list(window.get("dof_names", ()))
        if not self._styled:
            self._style(actuators, dofs)
        sent = False
        if t.size:
            k = decimation_stride(t, self.record_rate_hz)
            for j, a in enumerate(actuators):
                for key, (leaf, scale) in _SERIES.items():
                    if key in window:
                        _scalars(self.rec, f"/actuators/{a}/{leaf}", t[::k],
                                 np.asarray(window[key])[::k, j] * scale)
                if "d_act" in window and "d_des" in window:
                    err = np.asarray(window["d_act"])[::k, j] - np.asarray(window["d_des"])[::k, j]
                    _scalars(self.rec, f"/actuators/{a}/sync_error_mm", t[::k], err * 1e3)
            sent = True
        tm = np.asarray(window.get("main_time_s", ()), float)
        if tm.size and dofs:
            disp = np.asarray(window["main_disp_m"], float)
            for j, d in enumerate(dofs):
                _scalars(self.rec, f"/numerical/{d}_mm", tm, disp[:, j] * 1e3)
            sent = True
        self.batches += int(sent)

    def close(self, summary: dict | None = None) -> None:
        """Log an aborted run's reason on ``/events``, flush and disconnect."""
        if summary and summary.get("status") == "aborted":
            t_ab = float(summary.get("abort_time_s") or summary.get("sim_duration_s") or 0.0)
            self.rec.send_columns("/events", indexes=_time([t_ab]), columns=rr.TextLog.columns(
                text=[f"aborted: {summary.get('abort_reason')}"], level=["ERROR"]))
        self.rec.flush()
        self.rec.disconnect()


def open_live(viewer: bool = False, connect_url: str | None = None, *,
              record_rate_hz: float | None = None,
              application_id: str = "vlab") -> tuple[LiveSink | None, str | None]:
    """Open the live stream; returns ``(sink, notice)``.

    Parameters
    ----------
    viewer : bool
        Spawn a Rerun viewer and stream to it (``--viewer``).
    connect_url : str, optional
        Stream to a viewer already open at this URL (``--connect``), e.g.
        ``rerun+http://127.0.0.1:9876/proxy``.
    record_rate_hz : float, optional
        Decimation of the streamed series.

    Returns
    -------
    sink : LiveSink or None
        ``None`` when nothing is streamed (no display, or the spawn failed).
    notice : str or None
        One line for the user when falling back to the file.
    """
    if not viewer and not connect_url:
        return None, None
    if connect_url:
        rec = rr.RecordingStream(application_id)
        try:
            rec.connect_grpc(connect_url)
        except Exception as exc:  # noqa: BLE001 - a bad URL: fall back to the file
            return None, (f"live stream: cannot connect to {connect_url} ({exc}); "
                          "writing recording.rrd only")
        return LiveSink(rec, record_rate_hz), None
    if not has_display():
        return None, ("live stream: no display ($DISPLAY/$WAYLAND_DISPLAY unset), "
                      "writing recording.rrd only")
    rec = rr.RecordingStream(application_id)
    try:
        rec.spawn(hide_welcome_screen=True)
    except Exception as exc:  # noqa: BLE001 - viewer missing or failed to start
        return None, f"live stream: Rerun viewer did not start ({exc}); writing recording.rrd only"
    return LiveSink(rec, record_rate_hz), None
