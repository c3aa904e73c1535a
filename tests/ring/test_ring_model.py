"""Model B's parameters are validated when the model is made."""

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.ring import Ring


def test_valid_ring_normalises_types():
    ring = Ring(np.int64(10), 0.45, 0.1)
    assert ring.N == 10 and isinstance(ring.N, int)
    assert ring.parameters == {"N": 10, "tau": 0.45, "kappa": 0.1}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"N": 2, "tau": 0.45, "kappa": 0.1}, "at least 3"),
        ({"N": 10.5, "tau": 0.45, "kappa": 0.1}, "integer"),
        ({"N": 10, "tau": 0.0, "kappa": 0.1}, "tau"),
        ({"N": 10, "tau": 1.0, "kappa": 0.1}, "tau"),
        ({"N": 10, "tau": 0.45, "kappa": 0.0}, "kappa"),
        ({"N": 10, "tau": 0.45, "kappa": -1.0}, "kappa"),
        ({"N": 10, "tau": 0.45, "kappa": float("nan")}, "kappa"),
        ({"N": 10, "tau": "x", "kappa": 0.1}, "tau"),
    ],
)
def test_bad_parameters(kwargs, message):
    with pytest.raises(SchellingError, match=message):
        Ring(**kwargs)


def test_K_too_small_for_threshold():
    ring = Ring(10, 0.45, 0.1)
    assert ring.check_K(3) == 3  # T = 1.35: at least one agent
    assert ring.check_K(1e6) == 1_000_000
    with pytest.raises(SchellingError, match="too small"):
        ring.check_K(2)  # T = 0.9 < 1
    with pytest.raises(SchellingError, match="too small"):
        Ring(10, 0.95, 0.1).check_K(10)  # K - T = 0.5 < 1
    with pytest.raises(SchellingError, match="integer"):
        ring.check_K(10.5)
    with pytest.raises(SchellingError, match="at least 2"):
        ring.check_K(1)


def test_theta_is_the_papers_smoothed_step():
    ring = Ring(5, 0.4, 0.1)
    assert ring.theta(0.0) == 0.5
    assert ring.theta(0.05) == pytest.approx((1 + np.tanh(1.0)) / 2)
    assert ring.theta(-1.0) < 1e-15
