"""The PDDL and plain-text views of the loop's data that the prompts show."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from app.induction.evidence import Transition
from app.pddl.model import Atom, Domain, TypedName
from app.pddl.writer import write_domain

MAX_EXECUTIONS = 60  # the prompt shows the latest ones; older evidence is in the belief


def atoms(items: Iterable[Atom]) -> str:
    return "\n".join(sorted(map(str, items))) or "(none)"


def inline(items: Iterable[Atom]) -> str:
    return " ".join(sorted(map(str, items))) or "(none)"


def objects(items: Sequence[TypedName]) -> str:
    return " ".join(f"{o.name} - {o.type}" for o in items) or "(none)"


def skeleton(domain: Domain) -> str:
    return write_domain(domain)


def execution(t: Transition) -> str:
    if not t.succeeded:
        return f"{t.action}: failed (nothing changed)"
    added = t.after.true_atoms - t.before.true_atoms
    deleted = t.before.true_atoms - t.after.true_atoms
    return (
        f"{t.action}: succeeded; before: {inline(t.before.true_atoms)}; "
        f"added: {inline(added)}; deleted: {inline(deleted)}"
    )


def executions(transitions: Sequence[Transition]) -> list[str]:
    return [execution(t) for t in transitions[-MAX_EXECUTIONS:]]
