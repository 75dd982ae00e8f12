"""The RTHS benchmark problem's definition: its frame, its specimen, its plant draws.

Silva, Gomez, Dyke et al., "Benchmark control problem for real-time hybrid
simulation", Mechanical Systems and Signal Processing 142 (2020) 106617.  The
published numbers are ``vlab/data/rths_benchmark/benchmark.json`` (a
transcription of the public MATLAB code, ``F1_input_file.m``): building cases
1-4 (``M``, ``K``, ``C`` of the 3-storey frame), the first-storey specimen
(``m_e``, ``k_e``, ``zeta_e``), the transfer system's nominal parameters and
their uncertainty.

This module holds the definition (the numerical layer is the lowest that needs
it) and the numerical substructure, ``numerical.model = "rths-benchmark"``:
the frame minus the specimen, ``MN = M - ME``, ``KN = K - KE``, ``CN = C - CE``
with ``ME``, ``KE``, ``CE`` the specimen on the first floor (json
``physical_substructure.placement``), partitioned with the *same* draw of
``k_e`` as the plant (``numerical.plant_draw``).  The specimen sits on the lab
floor and feels no ground acceleration, so the numerical substructure carries
the whole frame's ground force ``-M iota a_g`` (as the benchmark's
``B_ns = -(MN \\ M) iota`` does): its ground influence is ``diag(M) / diag(MN)``.
The transfer system that drives the specimen is
:class:`vlab.transfer.benchmark.BenchmarkPlant`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from functools import lru_cache
from importlib import resources
from numbers import Real
from typing import Any

import numpy as np

from vlab.core.errors import ParameterError
from vlab.core.params import param
from vlab.numerical import buildings as _buildings  # noqa: F401 -- registered before this one
from vlab.numerical.builders import MODELS
from vlab.numerical.model import StructuralModel

__all__ = ["BenchmarkFrameParams", "BenchmarkParams", "CASES", "benchmark_frame",
           "load_benchmark", "nominal_params", "perturbed_params", "plant_draw"]

#: building cases of the benchmark (json ``cases``)
CASES = (1, 2, 3, 4)
#: seed of the perturbed plants' draws (``F1_input_file.m`` seeds its generator with 123)
DRAW_SEED = 123

#: json keys of the perturbed parameters -> BenchmarkParams fields
_UNCERTAIN = {"beta1": "beta1", "beta2": "beta2", "a3": "a3", "k_e_N_m": "k_e_N_m"}


@lru_cache(maxsize=1)
def _benchmark_text() -> str:
    return resources.files("vlab.data").joinpath("rths_benchmark/benchmark.json").read_text()


def load_benchmark() -> dict[str, Any]:
    """The benchmark definition (``vlab/data/rths_benchmark/benchmark.json``), a fresh dict."""
    return json.loads(_benchmark_text())


@dataclass(frozen=True)
class BenchmarkParams:
    """The benchmark's actuator and specimen (json ``plant``, ``physical_substructure``).

    Attributes
    ----------
    gain : float
        Command gain of the actuator model (-).
    a1_beta0, a2, beta1, beta2, a3 : float
        Servo-valve numerator, control-structure-interaction gain, servo-valve
        denominator coefficients and actuator pole (the benchmark's units).
    m_e_kg, k_e_N_m, zeta_e : float
        Specimen mass (kg), stiffness (N/m) and damping ratio (-).
    """

    gain: float
    a1_beta0: float
    a2: float
    beta1: float
    beta2: float
    a3: float
    m_e_kg: float
    k_e_N_m: float
    zeta_e: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            ok = v >= 0 if f.name == "zeta_e" else v > 0
            if isinstance(v, bool) or not (isinstance(v, Real) and math.isfinite(v) and ok):
                raise ParameterError(f.name, v, "must be a finite number > 0 (zeta_e >= 0)")

    @property
    def c_e_N_s_m(self) -> float:
        """Specimen damping ``2 zeta_e sqrt(k_e m_e)`` (N s/m), from the (perturbed) stiffness."""
        return 2.0 * self.zeta_e * math.sqrt(self.k_e_N_m * self.m_e_kg)


def nominal_params() -> BenchmarkParams:
    """The nominal plant of the benchmark (json ``plant.nominal``)."""
    b = load_benchmark()
    pl, ph = b["plant"], b["physical_substructure"]
    return BenchmarkParams(
        gain=pl["gain"], a1_beta0=pl["a1_beta0"], a2=pl["a2"], beta1=pl["nominal"]["beta1"],
        beta2=pl["nominal"]["beta2"], a3=pl["nominal"]["a3"], m_e_kg=ph["m_e_kg"],
        k_e_N_m=ph["k_e_N_m"], zeta_e=ph["zeta_e"])


def perturbed_params(n: int, seed: int) -> list[BenchmarkParams]:
    """``n`` perturbed plants: beta1, beta2, a3, k_e each normal(nominal, sigma).

    Sigmas from json ``plant.uncertainty_sigma``; the draws come from
    ``numpy.random.default_rng(seed)`` in the order beta1, beta2, a3, k_e per
    plant, a non-positive draw is rejected and drawn again.  ``c_e`` follows
    the perturbed ``k_e`` (as ``F1_input_file.m`` computes it).  Note that the
    benchmark also partitions the structure with the perturbed ``k_e``
    (``KN = K - KE``), so the numerical substructure must use it too.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ParameterError("n", n, "must be an integer >= 0")
    sigma = load_benchmark()["plant"]["uncertainty_sigma"]
    nom = nominal_params()
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        values = {}
        for key, name in _UNCERTAIN.items():
            mean = getattr(nom, name)
            v = -1.0
            while v <= 0.0:
                v = float(rng.normal(mean, sigma[key]))
            values[name] = v
        out.append(BenchmarkParams(**{**nom.__dict__, **values}))
    return out




def plant_draw(index: int, seed: int = DRAW_SEED) -> BenchmarkParams:
    """Plant ``index`` of the benchmark: 0 the nominal one, ``k >= 1`` the k-th perturbed draw.

    The k-th draw is the same whatever else is drawn (the first ``k`` plants of
    :func:`perturbed_params` with ``seed``).
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ParameterError("plant_draw", index, "must be a whole number >= 0 (0 = nominal)")
    return nominal_params() if index == 0 else perturbed_params(index, seed)[-1]


def _case_matrices(case: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(case, bool) or case not in CASES:
        raise ParameterError("case", case, f"must be one of the benchmark's building cases {CASES}")
    c = load_benchmark()["cases"][str(case)]
    return tuple(np.array(c[k], float) for k in ("M", "K", "C"))  # type: ignore[return-value]


def benchmark_frame(case: int, specimen: BenchmarkParams | None = None, *,
                    whole: bool = False) -> StructuralModel:
    """The frame of building ``case`` (1-4): the numerical substructure, or ``whole``.

    Parameters
    ----------
    case : int
        Building case (json ``cases``).
    specimen : BenchmarkParams, optional
        The plant draw whose ``m_e``, ``k_e``, ``c_e`` are taken out of the first
        floor (default: the nominal plant).
    whole : bool
        ``True``: the whole 3-storey frame (the reference structure of the
        evaluation criteria J4-J9), with no interface.

    Returns
    -------
    StructuralModel
        Floors ``floor1..floor3``; interface DOF 0 (the first floor) unless ``whole``.
    """
    M, K, C = _case_matrices(case)
    if whole:
        return StructuralModel(np.diag(M), C, K, dof_names=("floor1", "floor2", "floor3"),
                               name=f"RTHS benchmark building case {case}")
    sp = nominal_params() if specimen is None else specimen
    MN, KN, CN = M.copy(), K.copy(), C.copy()
    MN[0, 0] -= sp.m_e_kg
    KN[0, 0] -= sp.k_e_N_m
    CN[0, 0] -= sp.c_e_N_s_m
    m, mn = np.diag(M), np.diag(MN)
    return StructuralModel(mn, CN, KN, interface_dofs=[0],
                           dof_names=("floor1", "floor2", "floor3"), ground_influence=m / mn,
                           name=f"RTHS benchmark building case {case}, numerical substructure")


@dataclass(frozen=True)
class BenchmarkFrameParams:
    """``numerical.*`` of the RTHS benchmark's frame (Silva et al. 2020)."""

    case: int = param(1, lo=1, hi=4, doc="building case of the RTHS benchmark (1-4)")
    plant_draw: int = param(0, lo=0, doc="plant of the benchmark: 0 nominal, k the k-th "
                                         "perturbed draw (seed 123); sets the specimen's k_e")


@MODELS.register("rths-benchmark", params=BenchmarkFrameParams,
                 doc="the RTHS benchmark's 3-storey frame minus its first-storey specimen")
def _benchmark_model(p: BenchmarkFrameParams, *, plant: str) -> tuple[StructuralModel, Any]:
    """The numerical substructure of ``case`` with the draw's specimen taken out."""
    return benchmark_frame(int(p.case), plant_draw(int(p.plant_draw))), None
