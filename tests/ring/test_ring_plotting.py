"""Pictures of Model B return their Axes."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from schelling.ring import Ring, stability_diagram
from schelling.ring.plotting import plot_snapshot, plot_stability_diagram, plot_zeta


def test_plots_return_axes():
    ds = stability_diagram(0.1, rho=np.linspace(0.02, 0.98, 20), tau=np.linspace(0.1, 0.9, 15))
    ax = plot_stability_diagram(ds)
    assert len(ax.lines) == 2 and ax.get_xlabel() == r"$\tau$"
    ens = Ring(6, 0.45, 0.1).simulate(K=2000, rho=0.1, t_max=4, seed=0)
    _fig, axes = plt.subplots(1, 2)
    assert plot_zeta(ens, ax=axes[0]) is axes[0]
    assert len(axes[0].lines) == 3
    snap = ens.snapshot(4.0, replicate=0)
    assert plot_snapshot(snap["alpha"], snap["beta"], ax=axes[1]) is axes[1]
    plt.close("all")
