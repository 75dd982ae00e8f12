"""Stability margins: how far a hybrid test is from instability.

* :mod:`vlab.margins.loop` -- a scenario's loop linearised into one
  discrete-time map per main step (the executive's own code on a linear
  plant);
* :mod:`vlab.margins.analytical` -- margins from it (spectral radius, the
  unstable mode, critical values of a scenario key, gain/phase margins);
* :mod:`vlab.margins.identify` -- the transfer system identified from vlab's
  own plant by a sweep;
* :mod:`vlab.margins.measured` -- the measured edge by bisection on full runs,
  and 2-D stability maps, on a Dask cluster;
* :mod:`vlab.margins.sensitivity` -- which assumed input decides the margin.
"""

__all__: list[str] = []
