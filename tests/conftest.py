"""Test-session settings shared by every test directory.

Single-threaded BLAS: the small dense eigenvalue and solve calls of the
tests run several times faster without OpenBLAS threads competing for the
two cores of the CI machine (set before numpy is first imported).
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
