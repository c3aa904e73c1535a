from __future__ import annotations

import numpy as np

from schelling import WellMixed
from schelling.figures import fig2


def test_shapes_and_physics(fig2_ds, tiny):
    s = tiny["fig2"]
    assert fig2_ds["x_sim"].shape == (s.runs, s.n_t)
    assert fig2_ds["x_mf"].shape == (s.n_t,)
    # the theory starts from the well-mixed state (x near 1/2) and stays jammed to t = 500
    assert 0.45 < fig2_ds["x_mf"].values[0] <= 0.5
    assert fig2_ds["x_mf"].values[-1] > 0.4
    assert np.all((fig2_ds["x_sim"].values >= 0) & (fig2_ds["x_sim"].values <= 1))


def test_a_run_can_be_rerun_alone(fig2_ds, tiny):
    s = tiny["fig2"]
    seed = int(fig2_ds.attrs["simulation_seed"])
    one = WellMixed(s.K, s.T).simulate(N=s.N, rho=s.rho, t_max=s.t_max, seed=seed,
                                       replicate_ids=[2], t_eval=fig2_ds["t"].values)
    np.testing.assert_array_equal(one.x.values[0], fig2_ds["x_sim"].values[2])


def test_draw(fig2_ds, tiny):
    ax = fig2.draw(fig2_ds)
    assert len(ax.lines) == tiny["fig2"].runs + 1
    assert ax.lines[-1].get_color() == "black"
