"""The error tree of the PDDL layer.

    PDDLError
    ├── PDDLSyntaxError    text that is not PDDL: line, column and the text near it
    └── PDDLSemanticError  well-formed but wrong: undeclared predicate, arity, unknown type ...

``PDDLWarning`` is issued (``warnings.warn``) for input that is accepted after a repair,
such as an inferred requirement or a constant declared only in problems.
"""

from __future__ import annotations


class PDDLError(Exception):
    """Anything wrong with PDDL input."""


class PDDLSyntaxError(PDDLError):
    def __init__(
        self, message: str, line: int, column: int, context: str, source: str = ""
    ) -> None:
        self.message = message
        self.line = line
        self.column = column
        self.context = context
        self.source = source
        where = f"{source}:" if source else "line "
        super().__init__(f"{where}{line}:{column}: {message}\n{context}")


class PDDLSemanticError(PDDLError):
    def __init__(self, message: str, source: str = "") -> None:
        self.message = message
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)


class PDDLWarning(UserWarning):
    """Input accepted after a repair the user should know about."""
