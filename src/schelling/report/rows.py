"""The verdict rows: each of the paper's numbers or claims beside ours, with the tolerance it
was decided with (the :mod:`schelling.report` docstring says how each is derived)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..figures import ALL_FIGURES, get
from ..results import read_provenance

#: The paper's value of rho_c (K = 9, T = 3), and half a unit of its last printed digit.
PAPER_RHO_C = 0.079615
PAPER_RHO_C_DIGITS = 0.5e-6
#: Two-sided probability that one comparison of a correct simulation mean says "no".
TAIL = 0.0027
#: Model A's simulations are compared with the theory only this far from rho_c: closer, a
#: finite city unjams at a random time (Fig. 2), which the N -> infinity line does not show.
SIM_WINDOW = 0.01

if TYPE_CHECKING:
    from .render import Report


def k_sigma(samples: int, comparisons: int = 1) -> float:
    """How many standard errors a mean of ``samples`` runs may stray: the Student-t quantile
    of two-sided probability ``TAIL / comparisons`` (``inf`` with fewer than two runs)."""
    if samples < 2:
        return math.inf
    from scipy import stats

    return float(stats.t.ppf(1.0 - TAIL / 2.0 / max(comparisons, 1), samples - 1))


@dataclass(frozen=True)
class Row:
    """One line of the report: a quantity, the paper's value, ours, and the verdict.

    ``agrees`` is True/False, or None where there is nothing to compare (not computed, or no
    number to compare with). ``check`` rows compare two numbers of ours (the paper shows the
    comparison but gives no number). ``tolerance`` says how the verdict was decided, with the
    numbers; ``tolerance_value`` is the largest difference that still agrees (where one
    number decides). ``paper_value``/``ours_value``/``ours_uncertainty`` hold the numbers
    behind the texts.
    """

    key: str
    figure: str
    quantity: str
    paper: str
    ours: str
    agrees: bool | None
    tolerance: str = ""
    note: str = ""
    check: bool = False
    paper_value: float | None = None
    ours_value: float | None = None
    ours_uncertainty: float | None = None
    tolerance_value: float | None = None

    @property
    def verdict(self) -> str:
        if self.agrees is None:
            return "not computed" if self.ours == "not computed" else "not compared"
        if self.check:
            return "consistent" if self.agrees else "inconsistent"
        return "yes" if self.agrees else "no"



def _compact(params: dict[str, Any]) -> str:
    """Settings in one line, long grids shortened to their ends and length."""
    parts = []
    for key, value in params.items():
        if isinstance(value, list) and len(value) > 4:
            value = f"{value[0]:g}..{value[-1]:g} ({len(value)} values)"
        parts.append(f"{key} = {value}")
    return ", ".join(parts)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def _finite(*values: Any) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if _finite(value) else "n/a"


def _e(value: float, digits: int = 1) -> str:
    return f"{value:.{digits}e}" if _finite(value) else "n/a"


# ----------------------------------------------------------------------------------------
# the rows
# ----------------------------------------------------------------------------------------
def _missing(key: str, figure: str, quantity: str, paper: str, check: bool = False,
             paper_value: float | None = None) -> Row:
    return Row(key=key, figure=figure, quantity=quantity, paper=paper, ours="not computed",
               agrees=None, check=check, paper_value=paper_value)


def _paper_digits_row(key: str, quantity: str, value: float, lo: float, hi: float,
                      note: str) -> Row:
    """A rho_c of ours (with its bisection bracket) against the paper's 0.079615."""
    half = (hi - lo) / 2
    tol = PAPER_RHO_C_DIGITS + half
    diff = value - PAPER_RHO_C
    return Row(key, "1", quantity, "0.079615", f"{value:.8f} ± {_e(half)}",
               agrees=abs(diff) <= tol,
               tolerance=f"|ours − paper| ≤ {tol:.2e}: 5e-7 (the paper's 6 decimals) + "
                         f"{_e(half)} (half our bisection bracket)",
               note=f"differs from the paper by {diff:+.2e}; {note}",
               paper_value=PAPER_RHO_C, ours_value=value, ours_uncertainty=half,
               tolerance_value=tol)


def _euler_rows(s: dict[str, Any]) -> list[Row]:
    """The Euler rows: the paper's step against the paper's number, and Euler's limit dt -> 0
    (measured from the run's own step sizes) against the converged integrator."""
    dts = s.get("euler_dt") or []
    if not dts:
        return [_missing("rho_c_euler", "1", "ρ_c, forward Euler dt = 0.01", "0.079615",
                         paper_value=PAPER_RHO_C),
                _missing("euler_limit", "1", "forward Euler as dt → 0 (two or more steps)",
                         "no number (step not given)", check=True)]
    order = np.argsort(dts)
    dt = np.asarray(dts, dtype=float)[order]
    r = np.asarray(s["rho_c_euler"], dtype=float)[order]
    h = (np.asarray(s["rho_c_euler_hi"]) - np.asarray(s["rho_c_euler_lo"]))[order] / 2
    first = int(np.flatnonzero(dt == dts[0])[0])
    rows = [_paper_digits_row("rho_c_euler", f"ρ_c, forward Euler dt = {dt[first]:g} "
                              "(the paper's scheme)", float(r[first]),
                              float(s["rho_c_euler_lo"][0]), float(s["rho_c_euler_hi"][0]),
                              "the paper integrated eq. (2) with forward Euler")]
    if dt.size < 2:
        rows.append(_missing("euler_limit", "1", "forward Euler as dt → 0 (two or more steps)",
                             "no number (step not given)", check=True))
        return rows
    rc, hc = s["rho_c"], (s["rho_c_hi"] - s["rho_c_lo"]) / 2

    def extrapolate(i: int, j: int) -> tuple[float, float, float]:
        """rho_c(0) from the steps i < j (first order), its bracket error, and the slope."""
        d1, d2 = dt[i], dt[j]
        ext = (d2 * r[i] - d1 * r[j]) / (d2 - d1)
        err = (d2 * h[i] + d1 * h[j]) / (d2 - d1)
        return float(ext), float(err), float((r[j] - r[i]) / (d2 - d1))

    ext, ext_err, slope = extrapolate(0, 1)
    slope_err = float((h[0] + h[1]) / (dt[1] - dt[0]))
    if dt.size >= 3:
        truncation = abs(ext - extrapolate(1, 2)[0])
        trunc_text = f"{_e(truncation)} (the next pair of steps' extrapolation differs by it)"
    else:
        truncation = 0.0
        trunc_text = "0 (second order not estimated: two steps only)"
    tol = ext_err + hc + truncation
    diff = ext - rc
    steps = ", ".join(f"{d:g}" for d in dt)
    lo_paper = (PAPER_RHO_C - PAPER_RHO_C_DIGITS - rc) / slope if slope > 0 else math.nan
    hi_paper = (PAPER_RHO_C + PAPER_RHO_C_DIGITS - rc) / slope if slope > 0 else math.nan
    paper_dt = (f"the paper's 0.079615 ± 5e-7 is Euler with a step between "
                f"{max(lo_paper, 0.0):.2g} and {hi_paper:.2g}" if _finite(lo_paper, hi_paper)
                else "the shift's sign does not place the paper's step")
    rows.append(Row(
        "euler_limit", "1", f"forward Euler as dt → 0 (steps {steps})",
        "no number (step not given)",
        f"shift {slope:+.2e} ± {_e(slope_err)} per unit dt; extrapolated to dt → 0: "
        f"{ext:.8f}, converged integrator {rc:.8f}",
        agrees=abs(diff) <= tol, check=True,
        tolerance=f"|extrapolated − converged| ≤ {tol:.1e}: brackets {_e(ext_err + hc)} + "
                  f"truncation {trunc_text}",
        note=f"differ by {diff:+.1e}; {paper_dt}",
        ours_value=slope, ours_uncertainty=slope_err, tolerance_value=tol))
    return rows


def _eigen_row(s: dict[str, Any]) -> Row:
    ev, alt = s["rho_c_eigen"], s["rho_c_eigen_truncated"]
    if not _finite(ev):
        return _missing("rho_c_eigen", "1", "ρ_c from the slowest eigenvalue (λ² → 0)",
                        "no number", check=True)
    rc, hc = s["rho_c"], (s["rho_c_hi"] - s["rho_c_lo"]) / 2
    trunc = abs(ev - alt) if _finite(alt) else 0.0
    tol = hc + trunc
    d = ev - rc
    return Row("rho_c_eigen", "1", "ρ_c from the slowest eigenvalue (λ² → 0)", "no number",
               f"{ev:.8f} ± {_e(trunc)}", agrees=abs(d) <= tol, check=True,
               tolerance=f"|eigenvalue − bisection| ≤ {tol:.1e}: half the bracket {_e(hc)} + "
                         f"the extrapolation's truncation {_e(trunc)} (fit without its "
                         "λ⁴ term)",
               note=f"independent of the bisection; differs from it by {d:+.1e}",
               ours_value=ev, ours_uncertainty=trunc, tolerance_value=tol)


def _x_inf_row(s: dict[str, Any]) -> Row:
    nb, na = s["points_below"], s["points_above"]
    jb, sa = s["jammed_below"], s["segregated_above"]
    ours = (f"jammed at {jb} of {nb} grid points below ρ_c (x_∞ = "
            f"{_g(s['x_inf_below_min'], 3)}-{_g(s['x_inf_below_max'], 3)}); segregated at "
            f"{sa} of {na} above (x_∞ = {_e(s['x_inf_above_first'])} at ρ = "
            f"{_g(s['rho_above_first'], 3)}, at most {_g(s['x_inf_above_max'], 2)})")
    return Row("x_inf", "1", "end state of eq. (2) from the well-mixed start",
               "well mixed below ρ_c, segregated above (§II and Fig. 1, in words)", ours,
               agrees=nb > 0 and na > 0 and jb == nb and sa == na,
               tolerance="exact: every point below ρ_c must end jammed (no acceptable "
                         "vacancy left, W_A = W_B = 0) and every point above at the "
                         "segregated equilibrium",
               note="x_∞ above ρ_c grows with ρ: patches with fewer than two agents")


def _sim_row(s: dict[str, Any]) -> Row:
    rho = np.asarray(s["rho_sim"], dtype=float)
    mean = np.asarray(s["x_sim_mean"], dtype=float)
    sem = np.asarray(s["x_sim_sem"], dtype=float)
    theory = np.asarray(s["x_sim_theory"], dtype=float)
    n, N = s["sim_samples"], s["sim_N"]
    far = np.abs(rho - s["rho_c"]) > SIM_WINDOW
    quantity = f"Model A, N = {N}, {n} runs a point, against eq. (2)"
    paper = "shown in Fig. 1 (N = 10^3, 100 runs); no number"
    if not far.any() or n < 2:
        return Row("sim_vs_theory", "1", quantity, paper, "too few points or runs to compare",
                   agrees=None, check=True)
    k = k_sigma(n, int(far.sum()))
    # the mean of n cities' x moves in steps of at most 1/(N n) (one patch, whose weight is
    # at most 1, in one city): no s.e. is smaller, even where every run gave the same x (deep
    # in the segregated phase x_inf ~ 3e-5 at N = 1000, and ten cities can all show x = 0)
    sem = np.maximum(sem, 1.0 / (N * n))
    z = (mean - theory) / sem
    excess = np.abs(mean - theory) - k * sem
    worst = int(np.flatnonzero(far)[np.argmax(excess[far])])
    bad = int(np.sum(excess[far] > 0))
    ok = bad == 0
    return Row("sim_vs_theory", "1", quantity, paper,
               f"{int(far.sum()) - bad} of {int(far.sum())} points within tolerance; largest "
               f"|mean − theory| / s.e. = {np.nanmax(np.abs(z[far])):.1f}; worst at ρ = "
               f"{rho[worst]:g}: {mean[worst]:.4g} ± {sem[worst]:.1e} vs {theory[worst]:.4g}",
               agrees=ok, check=True,
               tolerance=f"at each ρ with |ρ − ρ_c| > {SIM_WINDOW}: |mean − theory| ≤ "
                         f"{k:.2f} s.e. of the {n}-run mean (Student t, two-sided "
                         f"{TAIL:.2%} over {int(far.sum())} points; the s.e. at least "
                         f"1/(N n), the mean's resolution)",
               note=f"closer to ρ_c finite cities unjam at random times (Fig. 2); the runs' "
                    f"mean x falls through 1/4 at ρ ≈ {_g(s['sim_transition'], 3)}",
               ours_value=float(np.nanmax(np.abs(z[far]))), tolerance_value=k)


def _crossing_error(rho: np.ndarray, mean: np.ndarray, sem: np.ndarray, level: float, i: int
                    ) -> float:
    """Standard error of the linear interpolation of the crossing of ``level`` between grid
    points i and i+1, from the standard errors of the two means."""
    dm = mean[i] - mean[i + 1]
    dr = rho[i + 1] - rho[i]
    d_lo = dr * (level - mean[i + 1]) / dm**2
    d_hi = dr * (mean[i] - level) / dm**2
    return float(math.hypot(d_lo * sem[i], d_hi * sem[i + 1]))


def interpolation_bias(rho: np.ndarray, mean: np.ndarray, level: float, i: int) -> float:
    """How far the linear crossing of ``level`` between grid points i and i+1 can be from the
    crossing of a smooth curve through the data: the distance to the crossing of the cubic
    through the four nearest grid points (a quadratic where only three exist), within the
    same interval. The straight line is exact only for a straight curve; this estimates the
    bias its curvature leaves, which no number of runs removes."""
    lo, hi = max(0, i - 1), min(len(rho), i + 3)
    if hi - lo < 3:
        return math.nan
    x, y = rho[lo:hi], mean[lo:hi] - level
    linear = rho[i] + (mean[i] - level) * (rho[i + 1] - rho[i]) / (mean[i] - mean[i + 1])
    roots = np.roots(np.polyfit(x - rho[i], y, len(x) - 1)) + rho[i]
    inside = [r.real for r in roots if abs(r.imag) < 1e-12 and rho[i] <= r.real <= rho[i + 1]]
    if not inside:
        return math.nan
    return float(min(abs(r - linear) for r in inside))


def _lattice_row(s: dict[str, Any]) -> Row:
    rho = np.asarray(s["rho_lattice"], dtype=float)
    mean = np.asarray(s["x_lattice_mean"], dtype=float)
    sem = np.asarray(s["x_lattice_sem"], dtype=float)
    n, level, rc = s["lattice_samples"], s["transition_level"], s["rho_c"]
    quantity = f"lattice (twin rule, L = {s['lattice_L']}, {n} runs a point): where it jams"
    paper = "\"occurs at a different point\" (§II, in words)"
    k = k_sigma(n, len(rho))
    jammed = np.flatnonzero(mean - k * sem > level)
    segregated = np.flatnonzero(mean + k * sem < level)
    after = segregated[segregated > jammed.max()] if jammed.size else np.array([], int)
    if n < 2 or not jammed.size or not after.size:
        return Row("lattice_transition", "1", quantity, paper,
                   "no grid point jams and a later one segregates beyond the tolerance",
                   agrees=None, tolerance=f"means {k:.2f} s.e. from x = {level}")
    lo, hi = float(rho[jammed.max()]), float(rho[after.min()])
    cross = s["lattice_transition"]
    i = int(np.searchsorted(rho, cross) - 1) if _finite(cross) else -1
    runs = (_crossing_error(rho, mean, sem, level, i) if 0 <= i < len(rho) - 1
            else math.nan)
    bias = interpolation_bias(rho, mean, level, i) if 0 <= i < len(rho) - 1 else math.nan
    err = math.hypot(runs, bias) if _finite(bias) else runs
    differs = not lo <= rc <= hi
    return Row("lattice_transition", "1", quantity, paper,
               f"jams up to ρ = {lo:g}, segregates from ρ = {hi:g}: ρ_lattice in ({lo:g}, "
               f"{hi:g}); mean x falls through {level} at ρ = {_g(cross, 4)} ± {_g(err, 1)} "
               f"(runs {_g(runs, 1)}, interpolation {_g(bias, 1)})",
               agrees=differs,
               tolerance=f"each mean more than {k:.2f} s.e. (Student t, two-sided "
                         f"{TAIL:.2%} over {len(rho)} points) above or below x = {level}; "
                         "it differs if ρ_c lies outside that interval",
               note=f"ρ_c = {rc:.4f} of the theory lies {'outside' if differs else 'inside'} "
                    "it; the ± of the crossing adds the runs' standard error and the "
                    "linear interpolation's bias (its distance to the cubic through the four "
                    f"nearest grid points); a periodic L = {s['lattice_L']} city, criterion "
                    "x = 1/4, not the frozen-half criterion of docs/lattice-phases.md",
               ours_value=cross, ours_uncertainty=err)


def _rows_fig1(s: dict[str, Any] | None) -> list[Row]:
    f = "1"
    if s is None:
        return [_missing("rho_c_euler", f, "ρ_c, forward Euler dt = 0.01", "0.079615",
                         paper_value=PAPER_RHO_C),
                _missing("rho_c", f, "ρ_c, converged integrator", "0.079615",
                         paper_value=PAPER_RHO_C),
                _missing("euler_limit", f, "forward Euler as dt → 0 (two or more steps)",
                         "no number (step not given)", check=True),
                _missing("rho_c_eigen", f, "ρ_c from the slowest eigenvalue (λ² → 0)",
                         "no number", check=True),
                _missing("x_inf", f, "end state of eq. (2) from the well-mixed start",
                         "well mixed below ρ_c, segregated above (§II and Fig. 1, in words)"),
                _missing("sim_vs_theory", f, "Model A, N = 1000, against eq. (2)",
                         "shown in Fig. 1; no number", check=True),
                _missing("lattice_transition", f, "lattice (twin rule): where it jams",
                         "\"occurs at a different point\" (§II, in words)")]
    euler = _euler_rows(s)
    converged = _paper_digits_row("rho_c", "ρ_c, converged integrator", s["rho_c"],
                                  s["rho_c_lo"], s["rho_c_hi"],
                                  "the paper's value carries its Euler step's error")
    return [euler[0], converged, euler[1], _eigen_row(s), _x_inf_row(s), _sim_row(s),
            _lattice_row(s)]


def _rows_fig2(s: dict[str, Any] | None) -> list[Row]:
    quantity = "ρ = 0.08, N = 1000: runs that unjam"
    paper = ("outcome and moment of unjamming random; the theory lingers, then drops "
             "(§II and Fig. 2, in words)")
    if s is None:
        return [_missing("fig2_unjamming", "2", quantity, paper)]
    n, k = s["runs"], s["unjammed_runs"]
    times = (f" at t = {s['unjamming_time_min']:.0f}-{s['unjamming_time_max']:.0f}"
             if k else "")
    drops = _finite(s["mf_drop_time"])
    return [Row("fig2_unjamming", "2", f"ρ = {s['rho']}, N = {s['N']}: runs that unjam",
                paper,
                f"{k} of {n} runs by t = {s['t_max']:g}{times}; {n - k} stay jammed (x ≈ "
                f"{_g(s['x_jammed_runs_end'], 2)}); eq. (2) drops at t ≈ "
                f"{_g(s['mf_drop_time'])}" if drops else f"{k} of {n} runs by t = "
                f"{s['t_max']:g}{times}; eq. (2) does not drop by then",
                agrees=0 < k < n and drops,
                tolerance=f"some but not all of the {n} runs unjam (x < 1/4) between t = 0 "
                          f"and {s['t_max']:g} (0 or {n} would say no), and eq. (2) drops "
                          "in that span",
                note="the unjamming times are spread over the span, not clustered",
                ours_value=float(k))]


def _rows_fig3(s: dict[str, Any] | None) -> list[Row]:
    quantity = "exponent of R against ρ − ρ_c (δ → 0)"
    if s is None:
        return [_missing("R_exponent", "3", quantity, "-1/2", paper_value=-0.5)]
    e, u = s["exponent"], s["exponent_uncertainty"]
    return [Row("R_exponent", "3", quantity, "-1/2", f"{e:.5f} ± {u:.1e}",
                agrees=abs(e + 0.5) <= u,
                tolerance=f"|ours + 1/2| ≤ {u:.1e}: the extrapolation's truncation "
                          f"{_e(s['exponent_truncation_error'])} + ρ_c's bracket "
                          f"{_e(s['exponent_bracket_error'])}",
                note=f"local slopes d ln R/d ln δ at the {s['limit_points']} smallest of "
                     f"δ = {s['delta_min']:.0e}-{s['delta_max']:.0e}, extrapolated to δ → 0; "
                     f"a straight line through all {s['points']} points gives "
                     f"{s['exponent_fit']:.4f}, biased by the correction to the power law",
                paper_value=-0.5, ours_value=e, ours_uncertainty=u, tolerance_value=u)]


def _rows_fig4(s: dict[str, Any] | None) -> list[Row]:
    f = "4"
    lin_q = "growth rate of the alternating mode, linear theory"
    sim_q = "growth rate of the alternating mode in the simulation"
    zeta_q = "<|ζ|> in its exponential phase: simulation against the linear theory"
    if s is None:
        return [_missing("growth_rate_linear", f, lin_q, "ρ(1−ρ)/κ − ρ = 0.8", paper_value=0.8),
                _missing("growth_rate_sim", f, sim_q, "no number", check=True),
                _missing("zeta_rate_sim_vs_linear", f, zeta_q,
                         "shown in Fig. 4 (dashed follows solid); no number", check=True)]
    rate, err = s["rate_jacobian"], s["rate_jacobian_error"]
    rows = [Row("growth_rate_linear", f, lin_q,
                "ρ(1−ρ)/κ − ρ = 0.8 (eq. 6: D_ζ = −0.4, rate −2D_ζ at q = π)",
                f"{rate:.10f}", agrees=abs(rate - 0.8) <= err,
                tolerance=f"|ours − 0.8| ≤ {err:.0e}: rounding of the eigenvalue solver",
                note="largest eigenvalue of the Jacobian of eq. (5) at the homogeneous state "
                     f"(the formula of eq. 6 gives {s['rate_linear']:.10g})",
                paper_value=0.8, ours_value=rate, tolerance_value=err)]
    m, se, n = s["rate_mode_sim_mean"], s["rate_mode_sim_sem"], s["fitted_mode"]
    k = k_sigma(n)
    target = s["rate_jacobian"]
    rows.append(Row("growth_rate_sim", f, sim_q, "no number", f"{m:.3f} ± {_g(se, 1)}",
                    agrees=_finite(m, se) and abs(m - target) <= k * se if n >= 2 else None,
                    check=True,
                    tolerance=f"|mean − {target:.3g}| ≤ {k:.2f} s.e. of the mean of {n} runs "
                              f"(Student t, two-sided {TAIL:.2%})",
                    note=f"amplitude of (−1)^i ζ_i fitted in the linear regime, K = "
                         f"{s['K']:g}; compared with the linear theory's rate",
                    ours_value=m, ours_uncertainty=se,
                    tolerance_value=k * se if _finite(se) else None))
    d, dse, nd = s["rate_zeta_diff_mean"], s["rate_zeta_diff_sem"], s["fitted_zeta"]
    kd = k_sigma(nd)
    if nd < 2:
        rows.append(Row("zeta_rate_sim_vs_linear", f, zeta_q,
                        "shown in Fig. 4 (dashed follows solid); no number",
                        f"an exponential phase fitted in {nd} of {s['replicates']} runs: too "
                        "few to compare", agrees=None, check=True))
        return rows
    rows.append(Row("zeta_rate_sim_vs_linear", f, zeta_q,
                    "shown in Fig. 4 (dashed follows solid); no number",
                    f"rates {s['rate_zeta_sim_mean']:.3f} (simulation) and "
                    f"{s['rate_zeta_lin_mean']:.3f} (linear theory); difference run by run "
                    f"{d:+.3f} ± {_g(dse, 1)}",
                    agrees=_finite(d, dse) and abs(d) <= kd * dse,
                    check=True,
                    tolerance=f"|difference| ≤ {kd:.2f} s.e. of the mean of {nd} paired runs "
                              f"(Student t, two-sided {TAIL:.2%})",
                    note="the same fit on both curves, the linear one from the run's own "
                         "initial state; below 0.8 since every mode mixes in early",
                    ours_value=d, ours_uncertainty=dse,
                    tolerance_value=kd * dse if _finite(dse) else None))
    return rows


def _rows_phase(s: dict[str, Any] | None) -> list[Row]:
    quantity = "a jamming transition for K ≥ 3, T < K/2"
    paper = "\"K ≥ 3 and T < K/2 are sufficient\" (§II, in words)"
    if s is None:
        return [_missing("phase_claim", "ρ_c(K,T)", quantity, paper)]
    n, m = s["points_below_half"], s["transitions_below_half"]
    edge, edge_none = s["points_at_half"], s["no_transition_at_half"]
    return [Row("phase_claim", "ρ_c(K,T)", quantity, paper,
                f"a transition at {m} of {n} points with {s['K_min']} ≤ K ≤ {s['K_max']}, "
                f"T < K/2 (smallest ρ_c {s['rho_c_min']:.4f} at K = {s['K_at_min']}, "
                f"T = {s['T_at_min']}); none at {edge_none} of {edge} points T = K/2",
                agrees=n > 0 and m == n,
                tolerance=f"exact outcome per point (bisection to {s['tol']:g}); the scan "
                          f"starts at ρ = {s['scan_min']:g}, so a ρ_c below it would be "
                          "missed",
                note="T = K/2 is the claim's edge: there the flow segregates at every ρ "
                     "scanned", ours_value=float(m))]


_ROWS: dict[str, Callable[[dict[str, Any] | None], list[Row]]] = {
    "fig1": _rows_fig1, "fig2": _rows_fig2, "fig3": _rows_fig3, "fig4": _rows_fig4,
    "phase": _rows_phase}


def build_report(datasets: Mapping[str, xr.Dataset]) -> Report:
    """The table of the paper's numbers beside ours, from the figures' Datasets.

    ``datasets`` maps figure names (:data:`schelling.figures.ALL_FIGURES`) to what
    ``NAME.compute`` returned; a figure left out gives rows marked "not computed".
    """
    from .render import Report

    unknown = sorted(set(datasets) - set(ALL_FIGURES))
    if unknown:
        raise SchellingError(f"unknown figure(s) {', '.join(unknown)}; the figures are "
                             f"{', '.join(ALL_FIGURES)}")
    rows: list[Row] = []
    figures: dict[str, dict[str, Any]] = {}
    for name in ALL_FIGURES:
        ds = datasets.get(name)
        summary = get(name).summary(ds) if ds is not None else None
        if name in _ROWS:
            rows += _ROWS[name](summary)
        if ds is None:
            figures[name] = {"computed": False}
        else:
            prov = read_provenance(ds)
            figures[name] = {"computed": True, "preset": prov.get("preset"),
                             "seed": prov.get("seed"), "caption": prov.get("caption", ""),
                             "parameters": json.dumps(prov.get("parameters")),
                             "summary": _clean(summary)}
    return Report(rows=rows, figures=figures)


