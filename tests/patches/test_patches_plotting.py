"""Pictures of Model B on a graph return their Axes."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from schelling.patches import Patches
from schelling.patches.plotting import plot_compare, plot_map


def test_plots_return_axes():
    model = Patches("triangular:6x6", tau=0.45, kappa=0.1)
    ens = model.simulate(K=20000, rho=0.1, t_max=3, replicates=1, seed=0)
    cmp = model.compare(ens)
    _fig, axes = plt.subplots(1, 3)
    assert plot_compare(cmp, ax=axes[0]) is axes[0] and len(axes[0].lines) == 3
    alpha, beta = ens.densities(0, -1)
    assert plot_map(model.graph, alpha - beta, ax=axes[1]) is axes[1]
    assert len(axes[1].collections) == 2  # the edges and the patches
    chicago = Patches("chicago", tau=0.45, kappa=0.1)
    mode = chicago.rates(0.1).fastest_mode
    assert plot_map(chicago.graph, mode, ax=axes[2]) is axes[2]
    assert len(axes[2].collections) == 1  # the polygons
    plt.close("all")
