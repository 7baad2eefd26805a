"""Rewrites one measured section of benches/README.md.

Each bench script owns the text between `<!-- BEGIN name -->` and `<!-- END name -->` in
benches/README.md and replaces it, after a run, with what it measured: the exact command, the
machine facts it can read (logical CPUs, CPU model, load average, commit) and its Markdown
table. Nothing else in the file is touched. The file is written atomically (a temporary file
in the same directory, then a rename), so an interrupted run leaves the old file whole.
A missing section is appended at the end of the file.

Standard library only: benches/compare/run.py imports it inside its own virtual environment.
"""

from __future__ import annotations

import os
import pathlib
import platform
import shlex
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "benches" / "README.md"


def command_line(script: str | os.PathLike, argv: list[str] | None = None) -> str:
    """The command as a reader would type it from the repository root."""
    rel = pathlib.Path(script).resolve().relative_to(ROOT)
    args = sys.argv[1:] if argv is None else argv
    return " ".join(["python3", str(rel)] + [shlex.quote(a) for a in args])


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def commit() -> str:
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine_facts() -> str:
    """One line of facts read from the machine, no prose."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    try:
        load = " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        load = "unknown"
    return (f"{os.cpu_count()} logical CPUs ({usable} usable), {cpu_model()}, "
            f"{platform.system()} {platform.release()}; load average {load} when written; "
            f"commit {commit()}")


def write_section(name: str, command: str, body: str, readme: pathlib.Path = README) -> None:
    """Replaces section `name` of `readme` with the command, the machine facts and `body`."""
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    block = (f"{begin}\n<!-- written by the command below; do not edit by hand -->\n\n"
             f"Command: `{command}`\n\nMachine: {machine_facts()}.\n\n{body.strip()}\n{end}")
    text = readme.read_text(encoding="utf-8") if readme.exists() else ""
    i, j = text.find(begin), text.find(end)
    if i >= 0 and j > i:
        text = text[:i] + block + text[j + len(end):]
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + block + "\n"
    fd, tmp = tempfile.mkstemp(dir=readme.parent, prefix=".README.", suffix=".md.tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, (readme.stat().st_mode & 0o777) if readme.exists() else 0o644)
        os.replace(tmp, readme)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    print(f"wrote section {name} of {readme}", file=sys.stderr)
