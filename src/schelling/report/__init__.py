"""Reproduce the paper: its four figures, two beyond it, and a table of its numbers beside ours.

:func:`reproduce` computes each figure of :mod:`schelling.figures` (or reuses the data already
saved for the same settings and seed), saves ``NAME.nc`` as soon as it is computed, draws
``NAME.png`` and ``NAME.pdf``, and writes ``report.md``, ``report.json`` and ``report.html``
(self-contained: the figures are embedded). :func:`build_report` makes the table from the
figures' Datasets alone.

Every row states its verdict and the tolerance it was decided with, derived from the
quantity's own uncertainty:

- a number the paper prints is held to the digits it printed (0.079615: half a unit of the
  6th decimal, 5e-7) plus our own uncertainty;
- a deterministic number of ours carries its bisection bracket, or the error of the
  extrapolation or integration that made it;
- a simulation mean carries k standard errors, k the Student-t quantile of a two-sided
  probability :data:`TAIL` for its number of runs (divided among the points when several
  are compared at once), so that a correct model is called "no" by one row with probability
  about 0.3%.

Rows of two kinds: ``paper`` rows compare with a number or a sentence of the paper (verdict
"yes"/"no"); ``check`` rows compare two numbers of ours that the paper shows side by side
without giving a number (verdict "consistent"/"inconsistent"). A row whose data were not
computed says so.

The paper's numbers and claims (Rogers & McKane, PRE 85, 041136, 2012):

- rho_c ~ 0.079615 for K = 9, T = 3 (section II; forward Euler, step not given);
- below rho_c the flow from the well-mixed start ends in a well-mixed equilibrium, above it
  segregates (section II, Fig. 1); the lattice's transition "occurs at a different point";
- K >= 3 and T < K/2 suffice for the transition (section II);
- at rho = 0.08 the outcome of a run and the moment it unjams appear random, and the theory
  lingers, then drops (Fig. 2);
- R ~ (rho - rho_c)^(-1/2) (Fig. 3);
- zeta grows like exp((rho(1-rho)/kappa - rho) t): 0.8 for Fig. 4's parameters (eq. 6 and
  the solution below it).
"""

from __future__ import annotations

from .render import Report
from .reproduce import FigureOutput, Reproduction, build_figure, reproduce
from .rows import PAPER_RHO_C, PAPER_RHO_C_DIGITS, SIM_WINDOW, TAIL, Row, build_report, k_sigma

__all__ = ["PAPER_RHO_C", "PAPER_RHO_C_DIGITS", "SIM_WINDOW", "TAIL", "FigureOutput", "Report",
           "Reproduction", "Row", "build_figure", "build_report", "k_sigma", "reproduce"]
