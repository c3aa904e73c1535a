"""Statistical: the twin's x_inf falls with rho across the lattice's jamming region.

On the lattice (K = 9 block, T = 3) the city jams (freezes: no acceptable move is left) for
rho up to about 0.11 and segregates from about 0.13 (Model A's mean field jams below
rho_c = 0.0796; the paper notes that the lattice's transition lies elsewhere).
"""

import numpy as np

from schelling.lattice import Lattice

RHOS = [0.06, 0.09, 0.11, 0.14]


def test_twin_x_inf_falls_with_rho_across_the_jamming_region():
    lat = Lattice(40)
    means, sems, frozen = [], [], []
    for k, rho in enumerate(RHOS):
        ens = lat.simulate(rho, 400, replicates=12, seed=100 + k)
        means.append(ens.x_final_mean)
        sems.append(ens.x_final_sem)
        frozen.append(ens.frozen_fraction)
    means, sems = np.array(means), np.array(sems)
    # each step down is larger than 2 standard errors of the difference (replicates are
    # independent, so the variance of a difference of means is the sum of the two SEM^2)
    drops = means[:-1] - means[1:]
    assert np.all(drops > 2 * np.hypot(sems[:-1], sems[1:])), (means, sems)
    assert means[0] > 0.4  # jammed near the well-mixed 0.5
    assert means[-1] < 0.1  # segregated
    assert frozen[0] == 1.0 and frozen[-1] == 0.0
