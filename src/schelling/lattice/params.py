"""The lattice model's parameters, declared once (docs/conventions.md, "Lattice rules").

:class:`~schelling.lattice.Lattice` checks its arguments against :data:`PARAMS`; ``schelling
simulate lattice`` / ``animate lattice``, the sweep kinds ``lattice.*`` and the explorer's
lattice controls are generated from it. The rule options other than the presets' ``T`` are
those of :mod:`schelling.rule_options`. This module imports nothing heavy.
"""

from __future__ import annotations

from ..params import REQUIRED, RHO, RUN, Number, Parameter, Parameters

#: The presets of the lattice's rule.
RULES: tuple[str, ...] = ("twin", "gauvin", "classic")
BOUNDARIES: tuple[str, ...] = ("periodic", "free")
NEIGHBOURHOODS: tuple[str, ...] = ("moore", "von_neumann")
SCHEDULES: tuple[str, ...] = ("pairs", "sweep")
#: The gauvin preset's two readings of "a vacancy where it would be satisfied".
DESTINATIONS: tuple[str, ...] = ("site", "choose")

#: The default threshold of each preset that takes one.
DEFAULT_T: dict[str, float] = {"twin": 3, "gauvin": 0.5}
#: The classic rule's default wanted share (NetLogo's default %-similar-wanted = 30).
DEFAULT_WANTED_SHARE = 0.3

PARAMS = Parameters(
    Parameter("L", int, REQUIRED, minimum=1, label="L (side)",
              help="lattice side (L x L sites)"),
    RHO.replace(note="each type gets round((1-rho)/2 L^2) agents"),
    Parameter("rule", str, RULES[0], choices=RULES,
              help="preset: twin (default: Model A's twin, K=9 block), gauvin (Gauvin et al. "
                   "2009) or classic (NetLogo / Mesa)"),
    Parameter("T", Number, None, minimum=0,
              help=f"twin: integer threshold (default {DEFAULT_T['twin']}); gauvin: tolerated "
                   f"unlike share in [0, 1] (default {DEFAULT_T['gauvin']})"),
    Parameter("wanted_share", float, None, minimum=0.0, maximum=1.0, label="wanted like share",
              help=f"classic: wanted share of like neighbours (default "
                   f"{DEFAULT_WANTED_SHARE})"),
    Parameter("wanted_count", int, None, minimum=0,
              help="classic: wanted number of like neighbours instead of a share"),
    Parameter("boundary", str, BOUNDARIES[0], choices=BOUNDARIES, label="edges",
              help="periodic (default) or free edges"),
    Parameter("neighbourhood", str, NEIGHBOURHOODS[0], choices=NEIGHBOURHOODS,
              label="neighbourhood", help="moore (default) or von_neumann"),
    Parameter("radius", int, 1, minimum=1, label="radius",
              help="neighbours within this distance (1: the nearest ring)"),
    Parameter("schedule", str, None, choices=SCHEDULES,
              help="pairs: two random sites a step (default); sweep: every agent once a unit "
                   "of time (the classic preset's default)"),
    Parameter("destination", str, DESTINATIONS[0], choices=DESTINATIONS,
              help="gauvin: site (an agent and a site a step) or choose (an agent a step "
                   "picks among the vacancies that satisfy it; a unit: N_agents steps)"),
    Parameter("t_max", float, REQUIRED, minimum=0.0, open_minimum=True,
              unit="units of L*L attempts (classic: sweeps)", help="length of the run"),
    *RUN,
    Parameter("record_every", float, None, minimum=0.0, open_minimum=True,
              help="time between records (default t_max/100, or 1 for t_max < 100)"),
    Parameter("s_every", float, None, minimum=0.0, open_minimum=True,
              help="time between records of the segregation coefficient s (a multiple of "
                   "--record-every; default: every record, or every k-th on large cities)"),
)
