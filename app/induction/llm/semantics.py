"""Action semantics by the LLM, and the hybrid filter.

``llm``: the model proposes every action from the observed executions; the proposal goes
to the paper's belief update as it is. ``hybrid``: the same proposal passes through the
symbolic learner's evidence first: a precondition literal seen false before a success of
the action, or an effect no observed success shows, is dropped; how many were dropped is
recorded with the proposal.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from app.induction.evidence import Transition
from app.induction.lifting import binding, ground_atom
from app.induction.llm import render
from app.induction.llm.fit import fit_action
from app.induction.modules import PredictedError
from app.induction.symbolic.semantics import SemanticsProposal, propose_semantics
from app.llm.calls import LLMCaller
from app.llm.errors import LLMError
from app.llm.extract import UnusableAnswer, ask_and_parse, fenced
from app.llm.prompts import render as prompt
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    Formula,
    Not,
    is_variable,
)
from app.pddl.parser import parse_action

_ACTION_START = re.compile(r"\(\s*:action\b", re.IGNORECASE)


@dataclass(frozen=True)
class LLMSemanticsProposal(SemanticsProposal):
    note: str = ""  # why nothing was proposed, when so
    dropped: int = 0  # hybrid: proposed literals the evidence contradicted


def split_actions(text: str) -> list[str]:
    """The ``(:action ...)`` forms of a block, by balanced parentheses."""
    out = []
    for match in _ACTION_START.finditer(text):
        depth = 0
        for end in range(match.start(), len(text)):
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            if depth == 0:
                out.append(text[match.start() : end + 1])
                break
    return out


class LLMSemantics:
    def __init__(self, caller: LLMCaller, *, hybrid: bool = False) -> None:
        self.caller = caller
        self.hybrid = hybrid

    def propose(
        self,
        skeleton: Domain,
        transitions: Sequence[Transition],
        objects: Mapping[str, tuple[str, ...]],
        error: PredictedError | None,
    ) -> SemanticsProposal:
        message = prompt(
            "action_semantics",
            skeleton=render.skeleton(skeleton),
            requirements=" ".join(skeleton.requirements),
            executions=render.executions(transitions),
            error=_error_text(error),
        )

        def parse(reply: str) -> dict[str, Action]:
            forms = split_actions(fenced(reply))
            if not forms:
                raise UnusableAnswer("no (:action ...) in the answer")
            actions = {}
            for form in forms:
                action = fit_action(parse_action(form), skeleton)
                actions[action.name] = action
            return actions

        try:
            actions = ask_and_parse(self.caller, message, parse)
        except LLMError as exc:
            return LLMSemanticsProposal({}, {}, note=f"no usable proposal: {exc}")
        if not self.hybrid:
            return LLMSemanticsProposal(actions)
        evidence = propose_semantics(skeleton, transitions, objects)
        kept, dropped = {}, 0
        for name, action in actions.items():
            action, count = filter_by_evidence(action, transitions)
            kept[name] = action
            dropped += count
        return LLMSemanticsProposal(kept, evidence.hypotheses, dropped=dropped)


def _error_text(error: PredictedError | None) -> str:
    if error is None or error.kind == "none" or error.action is None:
        return ""
    listed = ", ".join(error.unsatisfied) or "unknown"
    return f"{error.action} failed ({error.kind}); possibly false: {listed}. {error.explanation}"


def filter_by_evidence(action: Action, transitions: Sequence[Transition]) -> tuple[Action, int]:
    """The action without the top-level precondition literals some success contradicts and
    the top-level effects no success shows; and how many were dropped. (Literals inside
    or/when/forall are left alone: a single observation rarely decides them.)"""
    successes = [t for t in transitions if t.action.name == action.name and t.succeeded]
    if not successes:
        return action, 0
    dropped = 0
    parts = (
        action.precondition.parts
        if isinstance(action.precondition, And)
        else (action.precondition,)
    )
    kept_pre: list[Formula] = []
    for part in parts:
        if _literal_contradicted(action, part, successes):
            dropped += 1
        else:
            kept_pre.append(part)
    effects = action.effect.parts if isinstance(action.effect, AndEffect) else (action.effect,)
    kept_eff: list[Effect] = []
    for effect in effects:
        if isinstance(effect, Add | Delete) and not _effect_seen(action, effect, successes):
            dropped += 1
        else:
            kept_eff.append(effect)
    return replace(
        action, precondition=And(tuple(kept_pre)), effect=AndEffect(tuple(kept_eff))
    ), dropped


def _literal_contradicted(action: Action, part: Formula, successes: Sequence[Transition]) -> bool:
    positive = part.arg if isinstance(part, Not) else part
    if not isinstance(positive, Atom):
        return False
    for t in successes:
        atom = _ground(action, positive, t)
        if atom is None or atom in t.before.hidden:
            continue
        holds = atom in t.before.true_atoms
        if holds == isinstance(part, Not):
            return True
    return False


def _effect_seen(action: Action, part: Add | Delete, successes: Sequence[Transition]) -> bool:
    for t in successes:
        atom = _ground(action, part.atom, t)
        if atom is None:
            return True  # cannot tell: keep it
        if isinstance(part, Add) and atom in t.after.true_atoms | t.after.hidden:
            return True
        if isinstance(part, Delete) and atom not in t.after.true_atoms:
            return True
    return False


def _ground(action: Action, atom: Atom, t: Transition) -> Atom | None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            grounded = ground_atom(atom, binding(action, t.action))
        except (KeyError, ValueError):
            return None
    return None if any(is_variable(a) for a in grounded.args) else grounded
