"""The findings' computations (schelling.studies.rule_variants) at small sizes: they are the
package's own functions, and the thawing time of logit moves follows exp(1/(2 tau))."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from schelling import rules
from schelling.errors import SchellingError
from schelling.figures import variants as variants_figure
from schelling.studies import rule_variants as variants
from schelling.wellmixed import WellMixed
from schelling.wellmixed.jamming import jamming_point

matplotlib.use("Agg")


def test_asymmetric_study_is_the_jamming_point_of_the_model():
    ds = variants.compute("asymmetric", pairs=((3, 4),), tol=1e-3, rho=(0.02, 0.1),
                          progress=False)
    jp = jamming_point(WellMixed(9, rule=rules.threshold(3, 4)), tol=1e-3, eigen=False)
    assert (float(ds["rho_c_low"][0]), float(ds["rho_c_high"][0])) == jp.bracket
    assert ds["x_inf"].shape == (1, 2)
    assert variants_figure.draw(ds).get_xlabel().startswith("vacancy")


def test_thawing_time_grows_like_exp_of_half_over_tau():
    """Logit moves at rho = 0.05 (jammed at tau = 0): the city segregates after a time
    ~ exp(c / tau) with c = 1/2, the utility gap of a destination at the threshold (measured
    0.48-0.50 between tau = 0.1 and 0.04); c = 1 or 1/4 is far out of the band."""
    ds = variants.compute("thaw", thaw_temperatures=(0.1, 0.07, 0.05), fit_below=0.1,
                          progress=False)
    assert np.all(np.isfinite(ds["t_segregate"]))
    assert np.all(np.diff(ds["t_segregate"].values) > 0)
    assert 0.42 < ds.attrs["fit_slope"] < 0.58
    variants_figure.draw(ds)


def test_unknown_study():
    with pytest.raises(SchellingError, match="no study"):
        variants.compute("colour")
