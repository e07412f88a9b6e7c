"""Errors a user can cause. The CLI prints each as one line and exits with code 2."""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the user's input (file, flag, endpoint): never a traceback, exit code 2.

    The message must name the place (``file:line``, key path, flag or system id) and the problem.
    """


class MissionError(UserError):
    """A mission file is malformed; ``where`` is ``path:line`` or ``path: key.path``."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(f"{where}: {problem}")
        self.where = where
        self.problem = problem


class MapError(UserError):
    """A map file is malformed; the message names ``path:line``."""
