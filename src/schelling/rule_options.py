"""The move rule's flat options, declared once: the keys of :func:`schelling.rules.from_options`.

``T`` (both types) or ``T_A`` / ``T_B`` (one per type), ``share`` / ``share_B`` (an unlike-share
tolerance instead), ``strict``, ``temperature`` and ``compare`` (logit moves), ``push`` (only
unhappy agents leave), and ``phi``, the fraction of the agents that are A (a parameter of the
city that every rule-taking model shares). The command line's rule options, the sweep files'
keys and the explorer's rule controls are generated from :data:`RULE_OPTIONS`; the rules
themselves (:mod:`schelling.rules`) take their defaults from here.

This module is core (it imports no model and nothing heavy), so that a command line can be
built from it without loading numpy.
"""

from __future__ import annotations

from .params import Parameter, Parameters

#: The threshold of the paper (K = 9, T = 3), used when no threshold is given.
DEFAULT_T = 3
#: Equal groups: the paper's city.
DEFAULT_PHI = 0.5
#: How logit moves compare utilities.
COMPARES: tuple[str, ...] = ("tolerance", "origin")

#: The flat options that :func:`schelling.rules.from_options` takes (phi aside).
OPTION_KEYS: tuple[str, ...] = ("T", "T_A", "T_B", "share", "share_B", "strict", "temperature",
                                "compare", "push")

RULE_OPTIONS = Parameters(
    Parameter("T", int, None, minimum=0, equation="eq. (2), Theta(T - b')",
              help=f"tolerance threshold of both types: a move is accepted iff the destination "
                   f"holds fewer than T unlike agents (default {DEFAULT_T})"),
    Parameter("T_A", int, None, minimum=0, flag="--T-A",
              help="the A agents' threshold (asymmetric tolerances; default --T)"),
    Parameter("T_B", int, None, minimum=0, flag="--T-B",
              help="the B agents' threshold (default --T-A)"),
    Parameter("share", float, None, minimum=0.0, maximum=1.0,
              help="tolerated unlike share among the destination's agents, instead of a count "
                   "threshold (a destination with nobody around is acceptable)"),
    Parameter("share_B", float, None, minimum=0.0, maximum=1.0, flag="--share-B",
              help="the B agents' tolerated share (default --share)"),
    Parameter("strict", bool, None,
              help="--strict: unlike < T (the default for counts); --no-strict: unlike <= T "
                   "(the default for shares)"),
    Parameter("temperature", float, None, minimum=0.0,
              help="logit moves: accepted with probability 1/(1+exp(-(T - 1/2 - unlike)"
                   "/temperature)); 0 is the threshold rule"),
    Parameter("compare", str, None, choices=COMPARES,
              help="logit moves: against the tolerance (default) or against the origin "
                   "(expit((unlike - unlike')/temperature))"),
    Parameter("push", bool, False,
              help="only agents unhappy where they stand (by the same test) leave"),
    Parameter("phi", float, DEFAULT_PHI, minimum=0.0, maximum=1.0, open_minimum=True,
              open_maximum=True, label="phi (share of A agents)",
              help="fraction of the agents that are A"),
)
