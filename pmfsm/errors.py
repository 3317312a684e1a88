"""Errors meant for the person at the keyboard, not for a traceback.

Raise `UserError` (or a subclass) for bad input: a missing file, a bad flag value, a
corrupt checkpoint. `pmfsm.cli.main` prints its message and exits with its `exit_code`
(1 by default; 2 for usage errors) without a traceback. Internal bugs stay exceptions.
"""
from __future__ import annotations


class UserError(Exception):
    exit_code = 1

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint

    def render(self) -> str:
        text = f"error: {self.message}"
        if self.hint:
            text += f"\n  hint: {self.hint}"
        return text


class UsageError(UserError):
    """A bad command line: unknown flag value, missing file. Exit code 2."""

    exit_code = 2


class Interrupted(UserError):
    """SIGINT/SIGTERM stopped the command; exit code 128 + the signal number (130, 143)."""

    def __init__(self, signum: int, when: str = ""):
        import signal

        name = signal.Signals(signum).name
        super().__init__(f"interrupted by {name}" + (f" ({when})" if when else ""))
        self.exit_code = 128 + int(signum)
