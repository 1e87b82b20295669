"""File helpers of the output contract: atomic writes, the folder lock, the
manifest of what the tool wrote, folder and file names.

* :func:`atomic_file` writes one file through a temporary name beside it;
  :class:`atomic_dir` builds a folder under a temporary name and swaps it in.
  The folder it writes records the names it holds in :data:`MANIFEST`
  (``.thermocontact-files``); when it replaces an older folder, only what the
  older one's manifest lists is replaced: anything else (a ``NOTES.txt``, the
  scene file being run from there) is moved into the new folder, so nothing the
  tool did not write is ever deleted.
* :class:`output_lock` holds an advisory lock (``fcntl.flock``) on
  ``DIR/.thermocontact.lock`` while a run writes into ``DIR``: a second run into
  the same folder raises :class:`~thermocontact.errors.OutputBusyError` at once.
  Taking it removes the temporary folders and files of dead processes
  (:func:`clean_stale`).
* :func:`case_dirname` (``mu_<label>``), :func:`profile_filename`
  (``profile_<body>_<boundary>.<ext>``) and :func:`safe_name` name what
  :mod:`thermocontact.output` writes; names are injective (two bodies or
  boundaries never share a file).
* :func:`read_sweep` reads a sweep folder's ``sweep.json``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

from .errors import OutputBusyError, OutputError, ResultsError
from .inputfiles import NotRegularFileError, read_text

__all__ = ["atomic_file", "atomic_dir", "safe_name", "case_dirname", "profile_filename",
           "profile_filenames", "SWEEP_FORMAT", "read_sweep", "output_lock", "LOCK_NAME",
           "MANIFEST", "read_manifest", "record_files", "clean_stale", "pid_alive",
           "check_case_target", "settle_leftover"]

#: the characters a name keeps as they are; every other one is percent-encoded
_SAFE = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.+-")
#: the ``format`` of sweep.json
SWEEP_FORMAT = "thermocontact-sweep"
#: the lock file of an output folder
LOCK_NAME = ".thermocontact.lock"
#: the manifest of a folder written by :class:`atomic_dir`: the names it wrote
MANIFEST = ".thermocontact-files"
_MANIFEST_FORMAT = "thermocontact-files"
#: what the tool writes, for folders without a manifest (written before manifests existed)
_TOOL_NAMES = re.compile(
    r"(contact\.csv|summary\.json|results\.(npz|json)|fields\.pvd|fields_\d+_.+\.vtu"
    r"|contact_\d+\.vtu|profile_.+\.(csv|png)|point\.json|mu_.+|sweep_.+\.png"
    r"|(temperature|deformed|pressure_history|status_history|pressure|shear|stick_slip"
    r"|history)\.png|\.thermocontact-files)")
#: temporary names: ``.<name>.tmp-<pid>[.<ext>]`` (atomic_file, atomic_dir) and
#: ``.<name>.old-<pid>`` (an older folder moved aside while the new one is renamed in)
_TEMP = re.compile(r"\.(?P<name>.+)\.(?P<kind>tmp|old)-(?P<pid>\d+)(?P<ext>\.[A-Za-z0-9]+)?")


# --------------------------------------------------------------------------
# atomic writes
# --------------------------------------------------------------------------
def atomic_file(path: Path, write, suffix: str = "") -> Path:
    """Write ``path`` through ``write(tmp)`` into a temporary name beside it, then
    rename: a reader never sees half a file, a failure leaves nothing behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


class atomic_dir:
    """Context manager yielding a temporary sibling of ``final`` that replaces it on success.

    On success the temporary folder gets its :data:`MANIFEST` (every name in it)
    and is renamed to ``final``; an older ``final`` is moved aside first, what
    its manifest does not list (the user's files) is moved into the new folder
    (renamed ``<name>.orig`` if the new folder has that name too, with a
    warning), and the rest is removed. On failure the temporary folder is
    removed and ``final`` is left as it was."""

    def __init__(self, final: Path) -> None:
        self.final = Path(final)
        self.tmp = self.final.with_name(f".{self.final.name}.tmp-{os.getpid()}")

    def __enter__(self) -> Path:
        self.final.parent.mkdir(parents=True, exist_ok=True)
        check_case_target(self.final)
        # leftovers of an earlier process that had this pid
        for p in (self.tmp, self.final.with_name(f".{self.final.name}.old-{os.getpid()}")):
            if os.path.lexists(p):
                _settle(p, self.final)
        self.tmp.mkdir()
        return self.tmp

    def __exit__(self, et, ev, tb) -> bool:
        if et is not None:
            _remove(self.tmp)
            return False
        try:
            _write_manifest(self.tmp, os.listdir(self.tmp))
            _swap(self.tmp, self.final)
        except BaseException:
            _remove(self.tmp)
            raise
        return False


def check_case_target(final: Path) -> None:
    """Raises :class:`OutputError` if ``final`` exists and is not a real folder (a
    file or a symbolic link the tool would have to delete to write the folder)."""
    final = Path(final)
    if final.is_symlink():
        raise OutputError(final, "it is a symbolic link, not a folder thermocontact wrote; "
                                 "move it away (nothing was replaced)")
    if final.exists() and not final.is_dir():
        raise OutputError(final, "it exists and is not a folder; move it away (nothing was "
                                 "replaced)")


def _swap(tmp: Path, final: Path) -> None:
    """Rename tmp to final; an existing final is moved aside first (rename cannot
    replace a non-empty directory), its foreign entries are moved into tmp, and
    all of it is put back if the second rename fails."""
    old = final.with_name(f".{final.name}.old-{os.getpid()}")
    _remove(old)
    moved = False
    moves: list[tuple[Path, Path]] = []
    try:
        if os.path.lexists(final):
            check_case_target(final)
            os.replace(final, old)
            moved = True
            moves = _carry(old, tmp, final)
        os.replace(tmp, final)
    except BaseException:
        for src, dst in reversed(moves):
            try:
                os.rename(dst, src)
            except OSError:
                pass
        if moved and not os.path.lexists(final):
            os.replace(old, final)
        raise
    if moved:
        _remove(old)


def _carry(old: Path, new: Path, shown: Path) -> list[tuple[Path, Path]]:
    """Move every entry of ``old`` that the tool did not write into ``new``
    (recursing into folders both have and the tool wrote); returns the moves
    (from, to). ``shown`` is where ``new`` will be, for the warnings."""
    tool = read_manifest(old)
    moves: list[tuple[Path, Path]] = []
    for name in sorted(os.listdir(old)):
        src, dst = old / name, new / name
        if _written_by_tool(name, tool):
            if _real_dir(src) and _real_dir(dst):
                moves += _carry(src, dst, shown / name)
            continue
        dst = _free_name(new, name)
        os.rename(src, dst)
        moves.append((src, dst))
        if dst.name != name:
            warnings.warn(f"{shown / name} was not written by thermocontact and the new run "
                          f"writes that name: kept as {shown / dst.name}", stacklevel=2)
    return moves


def _written_by_tool(name: str, manifest: set[str] | None) -> bool:
    if name in (MANIFEST, LOCK_NAME) or _temp_of_tool(name):
        return True
    if manifest is not None:
        return name in manifest
    return _TOOL_NAMES.fullmatch(name) is not None


def _temp_of_tool(name: str):
    """The match of a temporary name of the tool (``.pressure.png.tmp-12.png``,
    ``.mu_0.1.old-12``), None for any other name."""
    m = _TEMP.fullmatch(name)
    return m if m is not None and _TOOL_NAMES.fullmatch(m["name"]) else None


def _free_name(folder: Path, name: str) -> Path:
    p = folder / name
    i = 1
    while os.path.lexists(p):
        p = folder / f"{name}.orig{'' if i == 1 else i}"
        i += 1
    return p


def _real_dir(p: Path) -> bool:
    return p.is_dir() and not p.is_symlink()


def _remove(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink()
    elif p.exists():
        shutil.rmtree(p)


# --------------------------------------------------------------------------
# the manifest
# --------------------------------------------------------------------------
def read_manifest(folder: Path) -> set[str] | None:
    """The names the tool wrote in ``folder`` (its :data:`MANIFEST`), or None
    when it has none (or an unreadable one)."""
    p = Path(folder) / MANIFEST
    try:
        doc = json.loads(read_text(p, 64 * 2**20))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != _MANIFEST_FORMAT:
        return None
    files = doc.get("files")
    return {str(f) for f in files} if isinstance(files, list) else None


def _write_manifest(folder: Path, names: Iterable[str]) -> None:
    names = sorted({n for n in names if n not in (MANIFEST, LOCK_NAME)})
    doc = {"format": _MANIFEST_FORMAT, "version": 1, "files": names}
    (Path(folder) / MANIFEST).write_text(json.dumps(doc, indent=1) + "\n")


def record_files(folder: Path, names: Iterable[str]) -> None:
    """Add ``names`` to the manifest of ``folder`` (a case folder written by
    :class:`atomic_dir`; ``thermocontact plot`` records the figures it adds)."""
    folder = Path(folder)
    have = read_manifest(folder)
    if have is None:
        return  # a folder of an older version: its tool files are known by name
    new = have | {n for n in names if n not in (MANIFEST, LOCK_NAME)}
    if new != have:
        text = json.dumps({"format": _MANIFEST_FORMAT, "version": 1, "files": sorted(new)},
                          indent=1) + "\n"
        atomic_file(folder / MANIFEST, lambda tmp: tmp.write_text(text))


# --------------------------------------------------------------------------
# stale temporary folders and files
# --------------------------------------------------------------------------
def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (True when unsure)."""
    if os.name != "posix":
        return True
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OverflowError, ValueError):
        return False  # beyond any pid
    except OSError:
        return True  # e.g. EPERM: it exists, owned by someone else
    return True


def clean_stale(folder: Path) -> list[str]:
    """Settle the temporary entries of processes that are no longer alive in
    ``folder`` and in its ``mu_*`` folders (never those of a live process, nor
    names the tool does not make); returns their names.

    A ``.<case>.old-<pid>`` folder (an older case folder moved aside by a run
    killed before the new one was renamed in) becomes ``<case>`` again if that is
    missing; what the tool did not write in a ``.old-`` or complete ``.tmp-``
    folder (one with a manifest) is moved into ``<case>``; the rest is removed."""
    folder = Path(folder)
    done: list[str] = []
    try:
        names = os.listdir(folder)
    except OSError:
        return done
    stale = []
    for name in names:
        m = _temp_of_tool(name)
        if m is not None and int(m["pid"]) != os.getpid() and not pid_alive(int(m["pid"])):
            stale.append((m["kind"] != "old", name))
    for _, name in sorted(stale):  # .old- folders first: they may restore a case folder
        m = _TEMP.fullmatch(name)
        _settle(folder / name, folder / m["name"])
        done.append(name)
    for name in names:
        if name.startswith("mu_") and _real_dir(folder / name):
            done += [f"{name}/{n}" for n in clean_stale_files(folder / name)]
    return done


def clean_stale_files(folder: Path) -> list[str]:
    """Remove the temporary files (``.<name>.tmp-<pid>.<ext>``) of dead processes."""
    done = []
    for name in os.listdir(folder):
        m = _temp_of_tool(name)
        p = folder / name
        if (m is not None and m["kind"] == "tmp" and not _real_dir(p)
                and int(m["pid"]) != os.getpid() and not pid_alive(int(m["pid"]))):
            p.unlink()
            done.append(name)
    return done


def settle_leftover(p: Path, target: Path) -> None:
    """Settle the leftover temporary entry ``p`` (``.<name>.tmp-<pid>`` or
    ``.<name>.old-<pid>``) of ``target`` as :func:`clean_stale` does, whatever
    its pid: for a caller that knows the process that made it is gone."""
    _settle(Path(p), Path(target))


def _settle(p: Path, target: Path) -> None:
    """A leftover temporary entry ``p`` of ``target`` (see :func:`clean_stale`)."""
    if not _real_dir(p):
        p.unlink()
        return
    old = _TEMP.fullmatch(p.name)["kind"] == "old"
    if not os.path.lexists(target):
        if old or read_manifest(p) is not None and any(
                not _written_by_tool(n, read_manifest(p)) for n in os.listdir(p)):
            os.rename(p, target)  # the only copy of a case folder, or of the user's files
            return
    elif _real_dir(target) and (old or read_manifest(p) is not None):
        _carry(p, target, target)
    # a .tmp- folder without a manifest was still being written: only the tool's files
    _remove(p)


# --------------------------------------------------------------------------
# the lock of an output folder
# --------------------------------------------------------------------------
@dataclass(eq=False)
class _Held:
    fd: int
    path: str
    remove: bool
    count: int = 1
    made: list[Path] = field(default_factory=list)


_HELD: dict[tuple[str, int], _Held] = {}
_HELD_GUARD = threading.Lock()


class output_lock:
    """Context manager: an exclusive advisory lock on ``folder`` for this run.

    ``fcntl.flock`` on ``folder/.thermocontact.lock``, created for the run (with
    ``folder`` itself if missing) and removed at the end, with any folder it
    created that is still empty. A lock file left behind by a process that is
    gone (it holds no lock) is taken over; a file of that name that thermocontact
    did not write is locked but neither written nor removed. Re-entrant within
    one thread (``run_scene`` holds it while ``write_case`` takes it again); a
    second process or thread raises :class:`~thermocontact.errors.OutputBusyError`
    naming the folder and the other run's pid. Taking it first runs
    :func:`clean_stale` on the folder. The OS releases the lock of a killed
    process. (Where ``fcntl`` does not exist the lock is a no-op.)"""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.key: tuple[str, int] | None = None

    def __enter__(self) -> Path:
        made = _makedirs(self.folder)
        try:
            key = (os.path.realpath(self.folder), threading.get_ident())
            with _HELD_GUARD:
                held = _HELD.get(key)
                if held is not None:
                    held.count += 1
            if held is None:
                held = _acquire(self.folder, key[0])
                held.made = made
                with _HELD_GUARD:
                    _HELD[key] = held
                self.key = key
                try:
                    clean_stale(self.folder)
                except OSError as e:
                    warnings.warn(f"{self.folder}: could not remove the temporary files of "
                                  f"earlier runs: {e}", stacklevel=2)
            else:
                self.key = key
        except BaseException:
            if self.key is not None:
                self.__exit__(None, None, None)
            else:
                _rmdirs(made)
            raise
        return self.folder

    def __exit__(self, et, ev, tb) -> bool:
        key, self.key = self.key, None
        if key is None:
            return False
        with _HELD_GUARD:
            held = _HELD[key]
            held.count -= 1
            if held.count:
                return False
            del _HELD[key]
        _release(held)
        return False


def _acquire(folder: Path, real: str) -> _Held:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return _Held(-1, "", False)
    path = os.path.join(real, LOCK_NAME)
    flags = os.O_RDWR | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    for _ in range(1000):
        created = False
        try:
            fd = os.open(path, flags | os.O_CREAT | os.O_EXCL, 0o644)
            created = True
        except FileExistsError:
            try:
                fd = os.open(path, flags)
            except FileNotFoundError:
                continue  # removed in between: try again
            except OSError as e:
                raise OutputError(folder, f"cannot open its lock file {LOCK_NAME}: "
                                          f"{e.strerror or e}") from None
        except FileNotFoundError:  # the folder was removed meanwhile (a run that ended)
            os.makedirs(real, exist_ok=True)
            continue
        except OSError as e:
            raise OutputError(folder, f"cannot create its lock file {LOCK_NAME}: "
                                      f"{e.strerror or e}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            rec = _read_record(fd)
            os.close(fd)
            raise _busy(folder, rec) from None
        except OSError as e:
            os.close(fd)
            raise OutputError(folder, f"cannot lock {LOCK_NAME}: {e.strerror or e}") from None
        # the file locked must still be the one at the path (a run that ended
        # may have removed it between our open and our lock)
        try:
            st = os.stat(path, follow_symlinks=False)
        except FileNotFoundError:
            os.close(fd)
            continue
        fst = os.fstat(fd)
        if (st.st_dev, st.st_ino) != (fst.st_dev, fst.st_ino):
            os.close(fd)
            continue
        ours = created or _read_record(fd) is not None or fst.st_size == 0
        if ours:
            rec = json.dumps({"pid": os.getpid(), "host": socket.gethostname()}) + "\n"
            os.ftruncate(fd, 0)
            os.pwrite(fd, rec.encode(), 0)
        return _Held(fd, path, ours)
    raise OutputError(folder, f"cannot lock {LOCK_NAME}: it keeps being replaced")


def _busy(folder: Path, rec: dict | None) -> OutputBusyError:
    pid = host = None
    if rec is not None:
        pid, host = rec.get("pid"), rec.get("host")
    who = "another thermocontact run"
    if isinstance(pid, int):
        on = f" on {host}" if isinstance(host, str) and host != socket.gethostname() else ""
        who += f" (pid {pid}{on})"
    return OutputBusyError(folder, f"{who} is writing into it (it holds {LOCK_NAME}); wait for "
                                   "it to finish or write elsewhere", pid if isinstance(pid, int)
                           else None, host if isinstance(host, str) else None)


def _read_record(fd: int) -> dict | None:
    """The pid record of a lock file, None if it holds none (or not ours)."""
    try:
        doc = json.loads(os.pread(fd, 4096, 0).decode("utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and isinstance(doc.get("pid"), int) else None


def _release(held: _Held) -> None:
    try:
        if held.fd >= 0 and held.remove:
            try:
                st, fst = os.stat(held.path, follow_symlinks=False), os.fstat(held.fd)
                if (st.st_dev, st.st_ino) == (fst.st_dev, fst.st_ino):
                    os.unlink(held.path)  # while still holding the lock
            except OSError:
                pass
    finally:
        if held.fd >= 0:
            os.close(held.fd)
        _rmdirs(held.made)


def _makedirs(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those created, outermost first."""
    missing = []
    p = Path(folder)
    while not os.path.lexists(p) and p.parent != p:
        missing.append(p)
        p = p.parent
    made = []
    try:
        for q in reversed(missing):
            try:
                os.mkdir(q)
                made.append(q)
            except FileExistsError:
                pass
        if not Path(folder).is_dir():
            raise OutputError(folder, "it is not a folder")
    except OSError as e:
        _rmdirs(made)
        if isinstance(e, OutputError):
            raise
        raise OutputError(folder, e.strerror or str(e)) from None
    return made


def _rmdirs(made: Sequence[Path]) -> None:
    for q in reversed(made):
        try:
            os.rmdir(q)
        except OSError:
            break


# --------------------------------------------------------------------------
# names
# --------------------------------------------------------------------------
def safe_name(s: str) -> str:
    """``s`` as a file name: letters, digits and ``_.+-`` kept, every other
    character percent-encoded as its UTF-8 bytes (``a b`` -> ``a%20b``, ``a/b`` ->
    ``a%2Fb``, ``%`` -> ``%25``). Injective: two names never give one file name,
    and a name of safe characters only is kept as it is."""
    if all(c in _SAFE for c in s):
        return s
    return "".join(c if c in _SAFE else "".join(f"%{b:02X}" for b in c.encode("utf-8", "surrogatepass"))
                   for c in s)


def case_dirname(label: str) -> str:
    """Folder name of a friction case: ``mu_<label>``."""
    return f"mu_{safe_name(label)}"


def profile_filename(body: str, boundary: str, ext: str = "csv") -> str:
    """``profile_<body>_<boundary>.<ext>`` (names through :func:`safe_name`). Two
    profiles can still share it when the body's name has ``_`` in it (``a_b`` +
    ``c`` and ``a`` + ``b_c``): :func:`profile_filenames` names a set of profiles
    without collisions."""
    return f"profile_{safe_name(body)}_{safe_name(boundary)}.{ext}"


def profile_filenames(profiles: Sequence[tuple[str, str]], ext: str = "csv") -> dict[tuple[str, str], str]:
    """The file of each (body, boundary) profile: :func:`profile_filename`, except
    that profiles which would share a name have the ``_`` of their body's name
    encoded too (``profile_a%5Fb_c``), so every profile has its own file."""
    plain = {p: profile_filename(*p, ext) for p in profiles}
    count: dict[str, int] = {}
    for n in plain.values():
        count[n] = count.get(n, 0) + 1
    return {p: (n if count[n] == 1 else
                f"profile_{safe_name(p[0]).replace('_', '%5F')}_{safe_name(p[1])}.{ext}")
            for p, n in plain.items()}


# --------------------------------------------------------------------------
# sweep.json
# --------------------------------------------------------------------------
def read_sweep(folder: str | Path) -> dict[str, Any]:
    """The content of ``folder/sweep.json`` (:class:`ResultsError` naming it if unusable)."""
    p = Path(folder) / "sweep.json"
    try:
        doc = json.loads(read_text(p))
    except FileNotFoundError:
        raise ResultsError(p, "cannot read the sweep: no such file") from None
    except NotRegularFileError as e:
        raise ResultsError(p, f"cannot read the sweep: {e.reason}") from None
    except (OSError, ValueError, RecursionError) as e:
        raise ResultsError(p, f"cannot read the sweep: {' '.join(str(e).split())}") from None
    if not isinstance(doc, dict) or doc.get("format") != SWEEP_FORMAT:
        raise ResultsError(p, "not a thermocontact sweep file")
    for key, typ in (("rows", list), ("columns", list), ("sweep", dict)):
        if not isinstance(doc.get(key), typ):
            raise ResultsError(p, f"truncated or corrupt sweep file: '{key}' is missing")
    return doc
