"""Errors as the API states them: 422 bodies in FastAPI's own shape, naming the field."""

from __future__ import annotations

from typing import Any

from fastapi import HTTPException

from app.pddl.errors import PDDLError, PDDLSyntaxError


def invalid(loc: list[str | int], msg: str, kind: str, **extra: Any) -> HTTPException:
    """A 422 naming the field (``loc`` as pydantic's errors give it: ``["body", ...]`` or
    ``["query", name]``) and the reason."""
    detail = {"loc": loc, "msg": msg, "type": kind, **extra}
    return HTTPException(status_code=422, detail=[detail])


def pddl_invalid(exc: PDDLError, env_loc: list[str | int]) -> HTTPException:
    source = getattr(exc, "source", "")
    loc = ["body", *env_loc, "options", *([source] if source else [])]
    if isinstance(exc, PDDLSyntaxError):
        return invalid(
            loc,
            f"line {exc.line}, column {exc.column}: {exc.message}",
            "pddl_syntax",
            line=exc.line,
            column=exc.column,
            context=exc.context,
        )
    return invalid(loc, getattr(exc, "message", str(exc)), "pddl_semantics")


def not_found(what: str) -> HTTPException:
    return HTTPException(status_code=404, detail=f"{what} not found")


def conflict(message: str) -> HTTPException:
    return HTTPException(status_code=409, detail=message)
