from __future__ import annotations

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.figures import fig3


def test_exponent_is_minus_one_half(fig3_ds):
    assert abs(fig3_ds.attrs["exponent"] + 0.5) < 0.05
    R = fig3_ds["R"].values
    assert np.all(np.diff(R) < 0)  # R diverges as rho -> rho_c
    assert abs(fig3_ds.attrs["rho_c"] - 0.0796145) < 2e-6
    # every point segregated: x_inf ~ 1e-5
    assert np.all(fig3_ds["x_inf"].values < 1e-3)


def test_draw(fig3_ds):
    ax = fig3.draw(fig3_ds)
    assert len(ax.lines) == 2
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.lines[1].get_linestyle() == "--"
    slope = np.diff(np.log(ax.lines[1].get_ydata()))[0] / np.diff(
        np.log(ax.lines[1].get_xdata()))[0]
    assert slope == pytest.approx(-0.5)


def test_delta_must_exceed_the_rho_c_tolerance():
    with pytest.raises(SchellingError, match="10 rho_c_tol"):
        fig3.compute(delta=(1e-7, 1e-3), rho_c_tol=1e-7)
