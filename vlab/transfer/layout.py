"""The settings of ``kernels`` and the column layout of the packed channel arrays.

Kept apart from :mod:`vlab.transfer.kernel` so that the plant, the scenario
schema and :mod:`vlab.transfer.packed` can name them without importing
numba (which the kernel module does when it is imported).
"""

from __future__ import annotations

__all__ = ["COMPILED", "KERNELS", "REFERENCE"]

#: the settings of the top-level ``kernels`` key
COMPILED, REFERENCE = "compiled", "reference"
KERNELS = (COMPILED, REFERENCE)

# -- columns of the packed arrays (vlab.transfer.packed writes them) ---------
# int columns
I_QA, I_DA, I_CI, I_FORCE_MODE, I_DRIVE, I_NBUF, I_CHAIN_I, I_NWQ, I_NWV = range(9)
N_INT = 9
# constant columns: the actuator's 18 (HydraulicActuator._k), then controller and chain
C_P, C_KI, C_KD, C_T, C_ALAG, C_SCALE, C_KDP, C_AHP = range(18, 26)
C_CHAIN_LSB, C_CHAIN_A, C_MLC = 26, 27, 28
C_LSB0, C_SIGMA0 = 29, 33  # four transducers: 8800 LVDT, 8800 load cell, DSP LVDT, DSP load cell
N_CONST = 37
# state columns
(S_XV, S_VV, S_P1, S_P2, S_INT, S_EPREV, S_UCTRL, S_URAW, S_UPID, S_HP, S_DPPREV, S_Y,
 S_CMD, S_U, S_FLC) = range(15)
N_STATE = 15
