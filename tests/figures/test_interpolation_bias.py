"""The lattice row's crossing: its uncertainty includes the linear interpolation's bias."""

from __future__ import annotations

import numpy as np
import pytest

from schelling.figures._base import first_crossing
from schelling.report.rows import interpolation_bias

RHO = np.round(np.arange(0.02, 0.31, 0.01), 10)


def test_a_straight_curve_has_no_interpolation_bias():
    mean = 0.45 - 2.0 * (RHO - 0.1)
    i = int(np.searchsorted(RHO, first_crossing(RHO, mean, 0.25)) - 1)
    assert interpolation_bias(RHO, mean, 0.25, i) == pytest.approx(0.0, abs=1e-12)


def test_the_bias_is_the_distance_from_the_linear_to_the_true_crossing():
    # a cubic curve: the four-point cubic is exact, so the bias is the linear error itself
    x0 = 0.1152
    mean = 0.25 - 3.0 * (RHO - x0) - 5e4 * (RHO - x0) ** 3
    linear = first_crossing(RHO, mean, 0.25)
    i = int(np.searchsorted(RHO, linear) - 1)
    bias = interpolation_bias(RHO, mean, 0.25, i)
    assert bias == pytest.approx(abs(linear - x0), rel=1e-6)
    assert bias > 1e-5  # the line misses the crossing by a measurable amount
    # the runs' error alone (what the row gave before) would not have covered it
    from schelling.report.rows import _crossing_error

    sem = np.full_like(RHO, 1e-5)
    assert _crossing_error(RHO, mean, sem, 0.25, i) < abs(linear - x0)
