"""The type stubs (_native.pyi) describe the extension module as built: every public name,
and every method and property of its classes, in both directions."""

import ast
import pathlib

import pytest

import pumaga
from pumaga import _native

STUB = pathlib.Path(pumaga.__file__).with_name("_native.pyi")


def stub_tree():
    return ast.parse(STUB.read_text(encoding="utf-8"))


def public(names):
    return {n for n in names if not n.startswith("_") or n in ("__version__", "_test_panic")}


def test_stub_module_names_match():
    tree = stub_tree()
    declared = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
    runtime = public(n for n in dir(_native) if not n.startswith("__") or n == "__version__")
    assert runtime <= declared, runtime - declared
    exported = {n for n in declared if not n.startswith("_") or n == "__version__"}
    assert exported <= runtime, exported - runtime
    # Everything pumaga exports is the extension's, but for the pure-Python helpers.
    assert set(pumaga.__all__) <= runtime | {"plan_batch"}


@pytest.mark.parametrize("cls", ["Robot", "Scene", "PlanningProblem", "Scenario", "Result"])
def test_stub_class_members_match(cls):
    node = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == cls)
    declared = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
    runtime = {n for n in dir(getattr(_native, cls)) if not n.startswith("_")}
    declared_public = {n for n in declared if not n.startswith("_")}
    assert runtime == declared_public, (runtime ^ declared_public)


def test_stubs_agree_with_the_runtime_by_mypy_stubtest(tmp_path):
    """mypy's stubtest: every signature, default and name of _native.pyi against the
    compiled module (run from outside the source tree, on the installed package)."""
    pytest.importorskip("mypy", reason="mypy is not installed (pip install mypy)")
    import subprocess
    import sys

    (tmp_path / "none.ini").write_text("[mypy]\n")
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "pumaga._native", "--mypy-config-file",
         str(tmp_path / "none.ini"), "--concise"],
        cwd=str(tmp_path), capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
