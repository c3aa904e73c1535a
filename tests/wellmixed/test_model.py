"""WellMixed: validation and the state space."""

import numpy as np
import pytest

from schelling import SchellingError, WellMixed


@pytest.mark.parametrize(("K", "T", "fragment"), [
    (1, 1, "K (residences per patch) must be at least 2"),
    (9, 0, "T must be between 1 and K-1 = 8; got T=0"),
    (9, 9, "T must be between 1 and K-1 = 8; got T=9"),
    (9, 12, "got T=12 for K=9"),
    (9.0, 3, "K must be an integer"),
    (9, True, "T must be an integer"),
])
def test_bad_parameters_are_refused_with_a_message(K, T, fragment):
    with pytest.raises(SchellingError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        WellMixed(K=K, T=T)


@pytest.mark.parametrize("K", [2, 3, 9, 30])
def test_state_space_enumerates_every_patch_once(K):
    S = WellMixed(K=K, T=1).states
    assert len(S) == (K + 1) * (K + 2) // 2
    assert np.all(S.a + S.b + S.v == K)
    assert len(set(zip(S.a.tolist(), S.b.tolist()))) == len(S)
    for s in range(len(S)):
        assert S.of_counts(int(S.a[s]), int(S.b[s])) == s


def test_of_counts_refuses_impossible_patches():
    with pytest.raises(SchellingError, match="no patch state"):
        WellMixed(9, 3).states.of_counts(5, 5)
