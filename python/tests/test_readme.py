"""The README's Python quick start runs as written."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def quick_start_blocks():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Python quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_readme_python_quick_start_runs():
    blocks = quick_start_blocks()
    assert blocks, "README has no Python quick start"
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
