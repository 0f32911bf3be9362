"""The public namespace ``import flightid as fid`` (docs/user-guide.md §6): its names resolve, it
imports nothing heavy, and every name has a numpydoc docstring whose examples run (doctest)."""

from __future__ import annotations

import ast
import doctest
import importlib.util
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import flightid as fid

INIT = Path(fid.__file__)
HEAVY_MODULES = ("numpy", "scipy", "numba", "h5py", "sqlalchemy", "fastapi")
def _names() -> list[object]:
    out: list[object] = []
    for name in fid.__all__:
        out.append(pytest.param(name, id=name))
    return out


def test_names_resolve_to_their_modules() -> None:
    assert 15 <= len(fid.__all__) <= 25
    assert fid.__all__ == list(fid._PUBLIC) and len(set(fid.__all__)) == len(fid.__all__)
    assert set(fid.__all__) <= set(dir(fid))
    for name in fid.__all__:
        obj = getattr(fid, name)
        assert obj is getattr(importlib.import_module(fid._PUBLIC[name]), name)
        assert obj.__name__ == name, name  # a public name is the object's own name, not an alias
    with pytest.raises(AttributeError, match="no attribute 'nonesuch'"):
        fid.nonesuch  # noqa: B018


def test_init_holds_only_the_table_and_its_typing_mirror() -> None:
    """No logic in ``__init__``: the TYPE_CHECKING imports name exactly the table's modules."""
    tree = ast.parse(INIT.read_text())
    typed: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom) and imp.module
                typed.update({a.name: imp.module for a in imp.names if a.asname == a.name})
    assert typed == fid._PUBLIC
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ["__getattr__", "__dir__"]


def test_import_flightid_loads_nothing_heavy() -> None:
    code = (f"import sys, flightid; heavy = {HEAVY_MODULES!r}; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(INIT.parents[1])}).stdout
    assert out.strip() == "[]"


SECTION = re.compile(r"^\s*(Parameters|Returns|Yields|Examples)\n\s*-{3,}\s*$", re.M)


@pytest.mark.parametrize("name", _names())
def test_numpydoc_sections(name: str) -> None:
    doc = inspect.getdoc(getattr(fid, name)) or ""
    sections = SECTION.findall(doc)
    assert "Parameters" in sections, f"{name}: no Parameters section"
    assert "Returns" in sections or "Yields" in sections, f"{name}: no Returns section"
    assert "Examples" in sections, f"{name}: no Examples section"
    assert "../shared" not in doc


@pytest.mark.parametrize("name", _names())
def test_examples_run(name: str) -> None:
    """Every example of the name's docstring (and of its methods') runs and prints what it
    says; examples build their own tiny data and write only into temporary folders."""
    obj = getattr(fid, name)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = doctest.DocTestFinder().find(obj, name, globs={})
    out: list[str] = []
    for t in tests:
        runner.run(t, out=out.append)
    results = runner.summarize(verbose=False)
    assert results.attempted > 0, f"{name}: no examples"
    assert results.failed == 0, "".join(out)


@pytest.mark.parametrize("module", ["flightid.aircraft", "flightid.interpolation", "flightid.jobs.params"])
def test_module_examples_run(module: str) -> None:
    """Examples of the shared helpers outside the namespace run too."""
    results = doctest.testmod(importlib.import_module(module),
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert results.attempted > 0 and results.failed == 0
