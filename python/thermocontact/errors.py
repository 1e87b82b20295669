"""Errors raised by the pure-Python layer.

The compiled core defines the hierarchy rooted at :class:`ThermocontactError`;
this module adds :class:`SceneError` for problems found in a scene file (or a
scene dict) before anything reaches the core.
"""

from __future__ import annotations

from ._core import ThermocontactError

__all__ = ["SceneError", "ThermocontactError"]


class SceneError(ThermocontactError, ValueError):
    """A scene is malformed.

    The message always reads ``<file>: <key.path>: <what is wrong>`` so that a
    user can find the offending key; the three parts are also kept as the
    attributes ``file``, ``key`` and ``reason``. Array-of-table entries are
    indexed from 0, e.g. ``bodies.plate.displacement[1].boundary``.
    """

    def __init__(self, file: str, key: str, reason: str) -> None:
        self.file = str(file)
        self.key = key
        self.reason = reason
        super().__init__(f"{self.file}: {key}: {reason}")

    def __reduce__(self):
        # Exception pickling replays ``args`` (the formatted message) into
        # __init__, which takes three arguments: rebuild from the parts.
        return (type(self), (self.file, self.key, self.reason))
