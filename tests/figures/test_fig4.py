from __future__ import annotations

import numpy as np

from schelling.figures import fig4


def test_shapes_and_linear_theory(fig4_ds, tiny):
    s = tiny["fig4"]
    n_t = fig4_ds.sizes["t"]
    assert fig4_ds["zeta_sim"].shape == (s.replicates, n_t)
    assert fig4_ds["zeta_lin"].shape == (s.replicates, n_t)
    assert fig4_ds["alpha"].shape == (len(s.snapshot_times), s.N)
    # eq. (5) at rho = 1 - 2 tau: rate rho(1-rho)/kappa - rho = 0.8, D_zeta = -0.4
    assert fig4_ds.attrs["rate_linear"] == 0.8
    assert abs(fig4_ds.attrs["D_zeta"] + 0.4) < 1e-12
    # the linear prediction starts from the run's own initial state and grows
    np.testing.assert_allclose(fig4_ds["zeta_lin"].values[:, 0], fig4_ds["zeta_sim"].values[:, 0])
    assert np.all(fig4_ds["zeta_lin"].values[:, -1] > 10 * fig4_ds["zeta_lin"].values[:, 0])


def test_snapshots_conserve_agents(fig4_ds):
    total = (fig4_ds["alpha"] + fig4_ds["beta"] + fig4_ds["gamma"]).values
    np.testing.assert_allclose(total, 1.0)
    # agents only hop between patches: the totals are the same at both snapshots
    a = fig4_ds["alpha"].sum("patch").values
    np.testing.assert_allclose(a, a[0], rtol=0, atol=1e-12)


def test_alternating_mode_grows_near_linear_rate(fig4_ds):
    # K = 1e4 is noisy: 2 runs, each fitted over a short stretch; a generous bound
    rates = fig4_ds["rate_mode_sim"].values
    assert np.all(np.isfinite(rates))
    assert np.all(np.abs(rates - 0.8) < 0.25)


def test_draw(fig4_ds):
    ax = fig4.draw(fig4_ds)
    assert len(ax.lines) == 2
    assert ax.get_yscale() == "log"
    assert ax.lines[1].get_linestyle() == "--"
    assert len(ax.figure.axes) == 3  # two snapshots above
    snap = ax.figure.axes[0]
    assert len(snap.patches) == 3 * fig4_ds.sizes["patch"]  # A, B, vacancies per patch
