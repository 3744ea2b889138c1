"""The study kinds by their ``--study`` name: the one place the machinery finds them
(docs/development.md#adding-a-study-kind)."""

from __future__ import annotations

from ..errors import InputError
from .kinds import flap, interactions, morris, sensitivity, thrust, wingtip

KINDS = {kind.name: kind for kind in (sensitivity.PAPER, sensitivity.QUICK, flap.KIND, thrust.KIND, wingtip.KIND,
                                      interactions.KIND, morris.KIND)}


def kind_named(name: str):
    """The study kind registered as ``name``."""
    try:
        return KINDS[name]
    except KeyError:
        raise InputError(f"unknown study {name!r}; use {', '.join(repr(k) for k in KINDS)}") from None


def kind_of(study):
    """The study kind that makes, evaluates and tabulates ``study``."""
    return kind_named(study.kind)
