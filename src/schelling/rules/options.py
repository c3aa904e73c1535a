"""Rules from their descriptions (:func:`from_dict`, what a result records) and from the flat
options of the command line and of sweep files (:func:`from_options`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import SchellingError
from ..rule_options import OPTION_KEYS  # noqa: F401 (the flat options, declared once)
from ._common import DEFAULT_T
from .objects import (
    _CRITERIA,
    Always,
    Criterion,
    FractionThreshold,
    Logit,
    Push,
    Rule,
    Tabulated,
    Threshold,
    fraction_threshold,
    logit,
    threshold,
)


# ----------------------------------------------------------------------------------------
# descriptions
# ----------------------------------------------------------------------------------------
def _criterion_from_dict(d: Mapping[str, Any]) -> Criterion:
    if not isinstance(d, Mapping) or d.get("criterion") not in _CRITERIA:
        raise SchellingError(f"not a description of a contentment test: {d!r}")
    kwargs = {k: v for k, v in d.items() if k != "criterion"}
    try:
        return _CRITERIA[d["criterion"]](**kwargs)
    except TypeError as err:
        raise SchellingError(f"bad description of a contentment test {dict(d)!r}: {err}"
                             ) from None


_RULES: dict[str, type[Rule]] = {
    cls.name: cls for cls in (Threshold, FractionThreshold, Logit, Push, Always, Tabulated)
}


def from_dict(d: Mapping[str, Any]) -> Rule:
    """Rebuild a rule from :meth:`Rule.describe`."""
    if not isinstance(d, Mapping) or d.get("rule") not in _RULES:
        known = ", ".join(_RULES)
        raise SchellingError(f"not a description of a rule (its 'rule' must be one of {known}): "
                             f"{d!r}")
    kwargs = {k: v for k, v in d.items() if k != "rule"}
    if d["rule"] == "push":
        if set(kwargs) != {"destination", "happy"}:
            raise SchellingError(f"a push rule is described by destination and happy; got "
                                 f"{sorted(kwargs)}")
        return Push(from_dict(kwargs["destination"]), _criterion_from_dict(kwargs["happy"]))
    try:
        return _RULES[d["rule"]](**kwargs)
    except TypeError as err:
        raise SchellingError(f"bad description of a rule {dict(d)!r}: {err}") from None




def from_options(*, T: int | None = None, T_A: int | None = None, T_B: int | None = None,
                 share: float | None = None, share_B: float | None = None,
                 strict: bool | None = None, temperature: float | None = None,
                 compare: str | None = None, push: bool = False) -> Rule:
    """The rule that the flat options of the command line and sweep files describe.

    - the count threshold: ``T`` (both types; default 3) or ``T_A`` / ``T_B`` (each defaults to
      the other, then to ``T``); ``strict`` (default True) chooses ``<`` or ``<=``;
    - ``share`` (and ``share_B``): a fraction threshold instead (default not strict);
    - ``temperature``: logit moves around the count threshold (``compare``: "tolerance",
      the default, or "origin");
    - ``push``: only unhappy agents leave.

    Options that contradict each other are refused with a message saying which.
    """
    counts_given = [name for name, v in (("T", T), ("T_A", T_A), ("T_B", T_B)) if v is not None]
    if T is not None and (T_A is not None or T_B is not None):
        raise SchellingError("give T (both types) or T_A / T_B (one per type), not both")
    if share_B is not None and share is None:
        raise SchellingError("share_B needs share (the A agents' tolerated unlike share)")
    if compare is not None and temperature is None:
        raise SchellingError("compare chooses how logit moves compare utilities: it needs a "
                             "temperature")
    if share is not None:
        if counts_given:
            raise SchellingError(f"give a count threshold ({', '.join(counts_given)}) or an "
                                 f"unlike share (share), not both")
        if temperature is not None:
            raise SchellingError("logit moves (temperature) use a count threshold T, not share")
        rule: Rule = fraction_threshold(share, share_B,
                                        strict=False if strict is None else strict)
    else:
        if T_A is None and T_B is None:
            T_A = T_B = DEFAULT_T if T is None else T
        elif T_A is None:
            T_A = T_B
        elif T_B is None:
            T_B = T_A
        strict = True if strict is None else strict
        if temperature is not None:
            rule = logit(temperature, T_A, T_B, strict=strict,
                         compare="tolerance" if compare is None else compare)  # type: ignore[arg-type]
        else:
            rule = threshold(T_A, T_B, strict=strict)
    if push:
        rule = Push(rule, rule.contentment())
    return rule


