"""Dotted key paths into a parsed scene (or sweep) dict.

A key path names one value, as error messages and :meth:`Scene.with_values`
do: table keys joined by dots, array entries indexed from 0 in brackets, keys
that are not bare TOML keys quoted (``bodies.plate.displacement[1].boundary``,
``axes."contact.friction.mu"``).
"""

from __future__ import annotations

import copy
import re
from typing import Any

from .errors import SceneError

__all__ = ["BARE_KEY", "TOKEN", "quote_key", "join_key", "split_path", "get_path", "set_path"]

#: a key that TOML (and a key path) writes without quotes
BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
#: one step of a key path: ``.key``, ``."quoted key"`` or ``[index]``
TOKEN = re.compile(r'\.?([A-Za-z0-9_-]+|"(?:[^"\\]|\\.)*")|\[(\d+)\]')


def quote_key(key: str) -> str:
    """``key`` as written in a key path: bare, or in double quotes."""
    return key if BARE_KEY.match(key) else '"' + key.replace('"', '\\"') + '"'


def join_key(path: str, key: str) -> str:
    """The path of ``key`` inside the table at ``path`` (``""`` is the root)."""
    k = quote_key(key)
    return f"{path}.{k}" if path else k


def split_path(path: str) -> list[str | int] | None:
    """The steps of a key path (table keys as str, array indices as int), or None
    when it is not a key path."""
    keys: list[str | int] = []
    pos = 0
    while pos < len(path):
        m = TOKEN.match(path, pos)
        if not m or (pos == 0 and path.startswith(".")):
            return None
        keys.append(int(m.group(2)) if m.group(2) is not None else m.group(1).strip('"'))
        pos = m.end()
    return keys or None


def get_path(d: Any, path: str) -> Any:
    """A copy of the value at ``path`` in ``d``, or None if absent."""
    cur = d
    for k in split_path(path) or ():
        if isinstance(k, int):
            if not isinstance(cur, list) or k >= len(cur):
                return None
        elif not isinstance(cur, dict) or k not in cur:
            return None
        cur = cur[k]
    return copy.deepcopy(cur)


def set_path(d: dict, path: str, value: Any, source: str) -> None:
    """Set the value at ``path`` in ``d``, creating missing tables (and the arrays an
    index step needs); raises SceneError(source, path, ...) when the path is not a key
    path, indexes past an array's end or steps into a value that is not a table."""
    keys = split_path(path)
    if not keys or not isinstance(keys[0], str):
        raise SceneError(source, path, "invalid key path")
    cur: Any = d
    for k, nxt in zip(keys[:-1], keys[1:]):
        if isinstance(k, int):
            if not isinstance(cur, list) or k >= len(cur):
                raise SceneError(source, path, f"no array entry [{k}]")
            cur = cur[k]
        else:
            if not isinstance(cur, dict):
                raise SceneError(source, path, f"'{k}' is not inside a table")
            cur = cur.setdefault(k, [] if isinstance(nxt, int) else {})
    last = keys[-1]
    if isinstance(last, int):
        if not isinstance(cur, list) or last >= len(cur):
            raise SceneError(source, path, f"no array entry [{last}]")
        cur[last] = value
    else:
        if not isinstance(cur, dict):
            raise SceneError(source, path, f"'{last}' is not inside a table")
        cur[last] = value
