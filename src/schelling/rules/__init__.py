"""Move rules as data: the probability that a move is accepted, and the tables each engine needs.

Every model of this package moves agents the same way: an agent of type ``c`` (A or B) leaves
the place where it stands (the *origin*) for a vacancy (the *destination*), and the move happens
with a probability that depends only on what surrounds the agent at both ends. A rule is that
probability, as a frozen, validated, hashable object; the models take a rule and never branch on
which one it is. The city's make-up (the fraction ``phi`` of agents that are A) belongs to the
model, not to the rule (docs/conventions.md, "Initial city").

Compositions
------------
What surrounds the agent is a *composition* ``(like, unlike)``: the numbers of agents of its own
type and of the other type among its ``m`` surrounding places, **the agent itself never counted**,
at the origin as they are before the move and at the destination as they would be after it:

- Model A (docs/conventions.md, "Model A"): the other ``m = K - 1`` residences of the patch. An
  A agent leaving a patch in state ``(a, b, v)`` has the origin composition ``(a - 1, b)``; moving
  into a patch in state ``(a', b', v')`` it has the destination composition ``(a', b')`` (a B
  agent: ``(b - 1, a)`` and ``(b', a')``). A move within one patch changes nothing; its
  destination composition is then the patch as it stands, the mover among the like.
- The lattice (docs/conventions.md, "Lattice rules"): the ``m = n`` neighbour sites (8 for the
  Moore neighbourhood of radius 1). The origin composition is the neighbourhood of the agent's
  site; the destination composition is the neighbourhood of the vacancy *after* the move: when the
  mover stands next to the vacancy its old site is then vacant, so it is not among its own like
  neighbours there (the ``gauvin`` preset's convention; ``twin`` does not look at like
  neighbours, so for it the two readings agree).

Vacancies play no part in any rule here (the number of vacant places is ``m - like - unlike``),
so compositions are pairs; :meth:`Rule.acceptance` also accepts ``(like, unlike, vacant)``.

Rules
-----
- :func:`threshold` (today's rule, the default; :func:`twin` on the lattice): accepted iff the
  destination holds fewer than ``T`` unlike agents (``unlike' < T``; ``unlike' <= T`` with
  ``strict=False``; docs/conventions.md, "Threshold strictness"); ``T_A != T_B`` for asymmetric
  tolerances.
- :func:`fraction_threshold` (:func:`gauvin` on the lattice): accepted iff the unlike share among
  the destination's agents is at most ``share`` (``unlike' <= share (like' + unlike')``; ``<``
  with ``strict=True``); a destination with no agent around counts as acceptable.
- :func:`logit`: accepted with probability ``1 / (1 + exp(-(u(dest) - u(origin)) / temperature))``
  for the utility ``u = T - 1/2 - unlike`` (``T + 1/2 - unlike`` with ``strict=False``). With
  ``compare="tolerance"`` (the default) the origin's utility is the indifference level 0, so the
  probability is ``expit((T - 1/2 - unlike') / temperature)``: it factorises, and as the
  temperature goes to 0 it is exactly the threshold rule. With ``compare="origin"`` the agent
  compares the destination with where it stands: ``expit((unlike - unlike') / temperature)``
  (T cancels): it does not factorise, and at zero temperature it moves iff the destination has
  strictly fewer unlike agents, with probability 1/2 at ties, which is *not* the threshold rule.
- :func:`push`: an agent leaves only if it is unhappy where it stands; combined with any
  destination rule. :func:`classic` (the lattice's NetLogo/Mesa preset) is ``push(always(), ...)``
  with the like-share test.
- :func:`always` (every move accepted) and :func:`tabulated` (a destination probability per
  unlike count, given as numbers) complete the set.

A rule *factorises* when its probability is ``origin_factor(origin) * destination_factor(dest)``:
then Model A's mean field keeps its O(number of states) right-hand side, and the engines draw
origin and destination independently. It is *symmetric* when A and B agents follow the same
test (the A/B mirror of Model A's mean field needs that and ``phi = 1/2``).

Tables (what the engines read; built once per rule and size, cached, read-only)
-------------------------------------------------------------------------------
- :meth:`Rule.neighbourhood_tables` (the lattice, ``n`` neighbours) returns a
  :class:`SurroundingsTables` with ``origin[c, like, unlike]`` and
  ``destination[c, like', unlike']`` (float64, shape ``(2, n+1, n+1)``, ``c`` 0 for A and 1 for
  B, filled for every pair of counts up to ``n``, possible or not) and, for every rule,
  ``pair[c, k, k']`` (shape ``(2, n_comp, n_comp)``) over the composition numbers
  ``k = index[like, unlike]`` (``-1`` where ``like + unlike > n``). For a factorising rule
  ``pair`` is the outer product of the two factors; for the others it is the only table.
- :meth:`Rule.patch_tables` (Model A, ``K`` residences per patch) returns a :class:`PatchTables`
  over the patch states ``(a, b, v)`` in the order of ``schelling.WellMixed(K, ...).states``:
  ``origin[c, s]`` (0 where the patch holds no agent of type c), ``destination[c, s]`` (0 where
  it holds no vacancy) and ``pair[c, s, s']``.

Every table says whether all its probabilities are 0 or 1 (``binary``: an engine then needs no
extra random number), whether some move is refused (``can_refuse``: only then can a city be
absorbed, "jammed", with no move possible) and ``symmetric``, ``factorises``.

The city's make-up
------------------
:func:`check_phi` validates the fraction ``phi`` of agents that are A (a parameter of every
model's city, strictly between 0 and 1, default 1/2) and :func:`agent_numbers` gives the numbers
of A and B agents of a random city, the same way for every model.

Descriptions
------------
:meth:`Rule.describe` gives a JSON-able dict and :func:`from_dict` rebuilds the rule from it (this
is what results record in their provenance); :func:`from_options` builds a rule from the flat
options of the command line and of sweep files (``T``, ``T_A``, ``T_B``, ``share``,
``temperature``, ``push``...).
"""

from __future__ import annotations

from ._common import (
    COMPARES,
    DEFAULT_PHI,
    DEFAULT_T,
    TYPE_NAMES,
    A,
    B,
    Compare,
    agent_numbers,
    check_phi,
)
from .objects import (
    Always,
    Criterion,
    FractionThreshold,
    LikeCount,
    LikeShare,
    Logit,
    Push,
    Rule,
    Tabulated,
    Threshold,
    UnlikeCount,
    UnlikeShare,
    always,
    classic,
    fraction_threshold,
    gauvin,
    logit,
    push,
    tabulated,
    threshold,
    twin,
)
from .options import OPTION_KEYS, from_dict, from_options
from .tables import PatchTables, SurroundingsTables

__all__ = [
    "COMPARES",
    "DEFAULT_PHI",
    "DEFAULT_T",
    "OPTION_KEYS",
    "TYPE_NAMES",
    "A",
    "Always",
    "B",
    "Compare",
    "Criterion",
    "FractionThreshold",
    "LikeCount",
    "LikeShare",
    "Logit",
    "PatchTables",
    "Push",
    "Rule",
    "SurroundingsTables",
    "Tabulated",
    "Threshold",
    "UnlikeCount",
    "UnlikeShare",
    "agent_numbers",
    "always",
    "check_phi",
    "classic",
    "fraction_threshold",
    "from_dict",
    "from_options",
    "gauvin",
    "logit",
    "push",
    "tabulated",
    "threshold",
    "twin",
]

