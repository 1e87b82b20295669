"""Errors raised by the pure-Python layer.

The compiled core defines the hierarchy rooted at :class:`ThermocontactError`;
this module adds :class:`SceneError` for problems found in a scene file (or a
scene dict) before anything reaches the core, :class:`OutputError` for an
output folder that cannot be written (found before anything is solved), its
subclass :class:`OutputBusyError` for a folder another run is writing into,
and :class:`ResultsError` for saved results that cannot be read or combined.
"""

from __future__ import annotations

from ._core import ThermocontactError

__all__ = ["OutputBusyError", "OutputError", "ResultsError", "SceneError", "ThermocontactError"]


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


class OutputError(ThermocontactError, OSError):
    """An output folder cannot be created or written.

    Raised by :func:`thermocontact.run_scene` before anything is solved. The
    message reads ``<folder>: cannot write the output folder: <why>``; the
    parts are kept as ``folder`` and ``reason``. Also an :class:`OSError`, so
    code that handles file-system errors catches it too.
    """

    def __init__(self, folder: str, reason: str) -> None:
        self.folder = str(folder)
        self.reason = reason
        super().__init__(f"{self.folder}: cannot write the output folder: {reason}")

    def __str__(self) -> str:  # OSError would format (errno, strerror) pairs
        return self.args[0]

    def __reduce__(self):
        return (type(self), (self.folder, self.reason))


class OutputBusyError(OutputError):
    """Another run holds the lock of the output folder (``DIR/.thermocontact.lock``).

    The message reads ``<folder>: cannot write the output folder: another
    thermocontact run (pid <pid>) is writing into it; ...``; ``pid`` (and
    ``host``) are that run's when its lock file says so, else None."""

    def __init__(self, folder: str, reason: str, pid: int | None = None,
                 host: str | None = None) -> None:
        super().__init__(folder, reason)
        self.pid = pid
        self.host = host

    def __reduce__(self):
        return (type(self), (self.folder, self.reason, self.pid, self.host))


class ResultsError(ThermocontactError, ValueError):
    """Saved results (``results.npz``/``results.json``, ``summary.json``,
    ``sweep.json``) cannot be read, or case folders that cannot be combined.

    The message reads ``<path>: <what is wrong>``: the file that is truncated,
    corrupt or not a regular file, or the folder whose cases come from different
    scenes; the parts are kept as ``path`` and ``reason``."""

    def __init__(self, path: str, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")

    def __reduce__(self):
        return (type(self), (self.path, self.reason))
