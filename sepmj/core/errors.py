"""Errors that reach the user as one clear paragraph, never as a traceback."""

from __future__ import annotations


class SepmjError(Exception):
    """An error the command line reports as a message with exit code 2."""


class ScenarioError(SepmjError):
    """A scenario file or override is malformed or non-physical.

    Attributes:
        file: the scenario file (or "--set" for a command-line override).
        key: dotted key path, e.g. "booster.mass_kg", or "" for the whole file.
        reason: what is wrong, in plain words.
    """

    def __init__(self, file: str, key: str, reason: str) -> None:
        self.file = file
        self.key = key
        self.reason = reason
        where = f"{file}: key '{key}'" if key else f"{file}"
        super().__init__(f"invalid scenario {where}: {reason}")
