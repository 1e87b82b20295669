"""Helpers shared by the benchmark scripts: machine header, build guard, result files,
and the generated parts of the docs they document (:func:`update_doc`)."""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Collection, Mapping

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def mem_total_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) / 1024**2
    except OSError:
        pass
    return None


def mem_available_bytes() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def git_state() -> str:
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return f"{head}{' + uncommitted changes' if dirty else ''}" if head else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine() -> dict:
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    import thermocontact

    mt = mem_total_gb()
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": affinity,
        "memory_gb": round(mt, 1) if mt else None,
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "thermocontact": thermocontact.__version__,
        "git": git_state(),
        "core": core_fingerprint(),
    }


def header_lines(title: str, info: dict) -> list[str]:
    return [
        f"# {title}",
        "",
        f"- machine: {info['cpu']}, {info['cores']} cores ({info['cores_usable']} usable), "
        f"{info['memory_gb']} GB RAM",
        f"- date: {info['date']}",
        f"- python {info['python']} on {info['platform']}; thermocontact {info['thermocontact']} "
        f"(git {info['git']})",
        f"- extension: {info['core']}",
    ]


BUILD_TOOLS = ("cargo", "rustc", "maturin")


def build_processes() -> list[str]:
    """PIDs of running cargo/rustc/maturin processes.

    ``pgrep -f "cargo|rustc|maturin"`` also matches unrelated processes whose
    command line merely mentions such a path (e.g. a PATH containing
    ~/.cargo/bin), so a match counts only if the program itself (argv[0], or
    argv[1] for an interpreter running a script) is one of those tools."""
    r = subprocess.run(["pgrep", "-f", "|".join(BUILD_TOOLS)], capture_output=True, text=True)
    out = []
    for p in r.stdout.split():
        if not p.strip() or int(p) == os.getpid():
            continue
        try:
            argv = Path(f"/proc/{p}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        progs = [os.path.basename(a.decode(errors="replace")) for a in argv[:2] if a]
        if any(prog.startswith(BUILD_TOOLS) or prog in ("cargo-clippy", "clippy-driver")
               for prog in progs):
            out.append(p)
    return out


def wait_for_builds(poll: float = 5.0, log=print) -> float:
    """Block while cargo/rustc/maturin processes run (they distort timings); seconds waited."""
    t0 = time.perf_counter()
    said = False
    while True:
        pids = build_processes()
        if not pids:
            break
        if not said:
            log(f"  (waiting for build processes {', '.join(pids)} to finish before timing)")
            said = True
        time.sleep(poll)
    return time.perf_counter() - t0


def _cpu_busy_s() -> float | None:
    """Busy CPU seconds of the whole machine so far, all cores (from /proc/stat)."""
    try:
        f = Path("/proc/stat").read_text().splitlines()[0].split()
        v = [int(x) for x in f[1:]]
        # user nice system idle iowait irq softirq steal ...
        busy = v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)
        return busy / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


#: a stage counts as disturbed when other processes used more than this share of
#: the machine's CPU capacity while it ran (or a build process was seen)
FOREIGN_CPU_LIMIT = 0.15


def run_child(cmd: list[str], timeout: float, poll: float = 0.5,
              check_every: float = 2.0) -> dict:
    """Run cmd; watch for build processes and for other CPU load while it runs.

    Returns {stdout, stderr, returncode, timed_out, disturbed, foreign_cpu_share, wall_s};
    ``disturbed`` lists build PIDs seen during the run; ``foreign_cpu_share`` is the
    CPU time of all other processes during the run over (wall time x cores)."""
    import resource
    import tempfile

    ncpu = os.cpu_count() or 1
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        self0 = resource.getrusage(resource.RUSAGE_SELF)
        busy0 = _cpu_busy_s()
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, text=True)
        seen: set[str] = set()
        last_check = t0
        timed_out = False
        while p.poll() is None:
            time.sleep(poll)
            now = time.perf_counter()
            if now - t0 > timeout:
                p.kill()
                p.wait()
                timed_out = True
                break
            if now - last_check >= check_every:
                seen.update(build_processes())
                last_check = now
        wall = time.perf_counter() - t0
        busy1 = _cpu_busy_s()
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        self1 = resource.getrusage(resource.RUSAGE_SELF)
        own = ((ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
               + (self1.ru_utime + self1.ru_stime) - (self0.ru_utime + self0.ru_stime))
        foreign = None
        if busy0 is not None and busy1 is not None and wall > 0:
            foreign = max(0.0, (busy1 - busy0) - own) / (wall * ncpu)
        fo.seek(0)
        fe.seek(0)
        return {"stdout": fo.read(), "stderr": fe.read(), "returncode": p.returncode,
                "timed_out": timed_out, "disturbed": sorted(seen), "foreign_cpu_share": foreign,
                "child_cpu_s": own, "wall_s": wall}


ATTEMPTS = 5


def core_fingerprint() -> str:
    """sha256 prefix and mtime of the compiled extension (to detect a rebuild mid-run)."""
    import hashlib
    import importlib.util

    spec = importlib.util.find_spec("thermocontact._core")
    if not spec or not spec.origin:
        return "unknown"
    p = Path(spec.origin)
    h = hashlib.sha256(p.read_bytes()).hexdigest()[:12]
    mt = _dt.datetime.fromtimestamp(p.stat().st_mtime).astimezone().isoformat(timespec="seconds")
    return f"{p.name} sha256 {h}, built {mt}"


def run_guarded(cmd: list[str], timeout: float, attempts: int | None = None, log=print) -> dict:
    """run_child, waiting for build processes first and re-running a run that one disturbed."""
    attempts = attempts or ATTEMPTS
    for k in range(attempts):
        waited = wait_for_builds(log=log)
        r = run_child(cmd, timeout)
        r["waited_for_builds_s"] = waited
        r["attempt"] = k + 1
        share = r["foreign_cpu_share"]
        # very short runs: /proc/stat ticks are too coarse to judge the share
        if share is not None and share > FOREIGN_CPU_LIMIT and r["wall_s"] >= 1.0:
            r["disturbed"] = r["disturbed"] + [f"other processes used {share:.0%} of the CPUs"]
        if not r["disturbed"]:
            return r
        log(f"  (disturbed: {', '.join(r['disturbed'][-6:])}: re-running it)")
        if k + 1 < attempts:
            time.sleep(10.0)  # let a burst of other work pass
    return r


def write_results(stem: str, markdown: str, data: dict) -> tuple[Path, Path]:
    RESULTS.mkdir(parents=True, exist_ok=True)
    md, js = RESULTS / f"{stem}.md", RESULTS / f"{stem}.json"
    md.write_text(markdown if markdown.endswith("\n") else markdown + "\n")
    js.write_text(json.dumps(data, indent=2, default=_jsonable) + "\n")
    return md, js


def _jsonable(o):
    import numpy as np

    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def peak_rss_mb() -> float:
    """Peak resident set size of this process, MB (ru_maxrss is KiB on Linux)."""
    import resource

    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 1024.0**2


def fmt(v, digits: int = 3) -> str:
    """Compact number for tables; None -> '-'."""
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return f"{v:,}"
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1e-3:
        return f"{v:.{digits}g}" if a < 1 else f"{v:.2f}"
    return f"{v:.2e}"


# ------------------------------------------------------------------ generated parts of docs
#: a generated part of a markdown file: what stands between the two markers
GENERATED = re.compile(r"<!-- BEGIN generated:(?P<name>[A-Za-z0-9_.-]+) -->(?P<body>.*?)"
                       r"<!-- END generated:(?P=name) -->", re.S)


def fill_generated(text: str, values: Mapping[str, Any], missing: str | None = None,
                   keep: Collection[str] = ()) -> str:
    """``text`` with every generated part replaced by ``values[name]`` (as ``str``).

    A part whose BEGIN marker ends its line is a block: the value goes between the
    markers on lines of its own, set off by blank lines (a table stays a table);
    any other part is inline. Every value must have a part, and every part a value
    unless ``missing`` is given (what a reduced run prints for the parts it lacks).
    Parts named in ``keep`` and given no value stay as they are: another script
    writes them (e.g. ``calculix`` in benchmarks.md, by benchmarks/calculix.py)."""
    used: set[str] = set()

    def put(m: re.Match) -> str:
        name = m.group("name")
        if name not in values and name in keep:
            return m.group(0)
        if name not in values and missing is not None:
            value = missing
        else:
            value = str(values[name]).strip("\n")
        used.add(name)
        begin, end = f"<!-- BEGIN generated:{name} -->", f"<!-- END generated:{name} -->"
        if m.group("body").startswith("\n"):
            return f"{begin}\n\n{value}\n\n{end}"
        return f"{begin}{value}{end}"

    out = GENERATED.sub(put, text)
    unused = sorted(set(values) - used)
    if unused:
        raise KeyError(f"no generated part for {', '.join(unused)}")
    return out


def update_doc(doc: Path, values: Mapping[str, Any], template: Path | None = None,
               missing: str | None = None, keep: Collection[str] = ()) -> Path:
    """Rewrite only the generated parts of ``doc`` (read from ``template`` when given,
    e.g. the repository's copy for a run that writes elsewhere); the prose stays.
    ``keep``: parts another script owns (:func:`fill_generated`)."""
    text = (template or doc).read_text()
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(fill_generated(text, values, missing, keep))
    return doc


def update_doc_part(doc: Path, name: str, text: str) -> Path:
    """Rewrite the one generated part ``name`` of ``doc``; the other parts are other
    scripts' and stay as they are."""
    others = [n for n in generated_names(doc.read_text()) if n != name]
    return update_doc(doc, {name: text}, keep=others)


def generated_names(text: str) -> list[str]:
    """Names of the generated parts of ``text``, in order, each once."""
    return list(dict.fromkeys(m.group("name") for m in GENERATED.finditer(text)))
