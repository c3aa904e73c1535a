"""The move-rule options every command that simulates or integrates shares.

``--T`` (both types) or ``--T-A`` / ``--T-B`` (one per type), ``--share`` / ``--share-B`` (an
unlike-share tolerance instead), ``--strict`` / ``--no-strict``, ``--temperature`` and
``--compare`` (logit moves), ``--push`` (only unhappy agents leave) and ``--phi`` (the fraction
of agents that are A). They are generated from their declarations
(:data:`schelling.rule_options.RULE_OPTIONS`), map one to one onto
:func:`schelling.rules.from_options` and the keys of sweep files; options that contradict each
other give a one-line error.
"""

from __future__ import annotations

import argparse
from typing import Any

from .. import rule_options as _options


def add_rule_arguments(p: argparse.ArgumentParser, *, count_threshold: bool = True,
                       share: bool = True, phi: bool = True, own_T: bool = False) -> None:
    """Add the rule options (``count_threshold=False``: not ``--T``, ``--T-A``, ``--T-B``, e.g.
    for a command whose grid is T; ``own_T=True``: not ``--T``, which the command defines itself,
    as the lattice does for its presets; ``share=False``: not ``--share``; ``phi=False``: not
    ``--phi``)."""
    left_out = set()
    if not count_threshold:
        left_out |= {"T", "T_A", "T_B"}
    if own_T:
        left_out.add("T")
    if not share:
        left_out |= {"share", "share_B"}
    if not phi:
        left_out.add("phi")
    declared = _options.RULE_OPTIONS
    g = p.add_argument_group("move rule (schelling.rules)")
    declared.add_arguments(g, *(n for n in declared.names if n not in left_out))


def rule_options(args: argparse.Namespace) -> dict[str, Any]:
    """The rule options given on the command line (those left at their default omitted)."""
    out = {}
    for key in _options.OPTION_KEYS:
        value = getattr(args, key, None)
        if value is not None and value is not False:
            out[key] = value
    return out


def rule_from_args(args: argparse.Namespace, **fixed: Any) -> Any:
    """The rule the options describe (``fixed``: options the command sets itself, e.g. T)."""
    from .. import rules

    return rules.from_options(**{**rule_options(args), **fixed})


def phi_from_args(args: argparse.Namespace) -> float:
    """``--phi`` (checked by its declaration when parsed), or the default."""
    return _options.RULE_OPTIONS["phi"].check(getattr(args, "phi", _options.DEFAULT_PHI))


def is_paper_model(args: argparse.Namespace) -> bool:
    """Only ``--T`` (or nothing) given: the paper's threshold rule with equal groups."""
    return set(rule_options(args)) <= {"T"} and phi_from_args(args) == _options.DEFAULT_PHI
