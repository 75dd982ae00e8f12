"""Test-session settings shared by every test directory.

Single-threaded BLAS: the small dense eigenvalue and solve calls of the
tests run several times faster without OpenBLAS threads competing for the
two cores of the CI machine (set before numpy is first imported).
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def pytest_collection_modifyitems(config, items):
    """Long studies (``-m slow``) get an hour before the hang timeout, not ten minutes."""
    import pytest

    for item in items:
        if item.get_closest_marker("slow") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(3600))
