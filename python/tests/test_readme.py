"""The README's Python code runs as written.

Every block fenced as ```python in README.md is run, each in a fresh namespace; a block
fenced as ```python fragment is an excerpt and is skipped. (The TOML and Rust blocks are
checked by crates/ga/tests/readme.rs.)
"""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def python_blocks():
    text = README.read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    blocks = python_blocks()
    assert len(blocks) >= 3, "README has no Python quick start"
    monkeypatch.chdir(tmp_path)  # the files the examples write land here
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
    for name in ("motion.csv", "profiles.png", "motion.html"):
        assert (tmp_path / name).stat().st_size > 0, name
