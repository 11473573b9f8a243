"""The tree's structure: no import circles, no private names across modules, few deferred
imports, short functions and modules, a small ``validation/`` top (read with ``ast``)."""

import shutil
from pathlib import Path

import pytest
from tree_structure import LONG_FUNCTION, analyse

ROOT = Path(__file__).resolve().parents[1]

#: Functions allowed over LONG_FUNCTION lines, each with its reason.
LONG_ALLOWED: dict[str, str] = {}
MAX_DEFERRED = 40
MAX_VALIDATION_ENTRIES = 14


@pytest.fixture(scope="module")
def report():
    return analyse(ROOT)


def test_no_import_circles(report):
    assert report.cycles == []


def test_no_private_names_across_modules(report):
    assert report.private == []


def test_few_deferred_project_imports(report):
    assert len(report.deferred) <= MAX_DEFERRED, report.deferred


def test_functions_short_or_allowed_with_a_reason(report):
    over = {k: n for k, n in report.long_functions.items() if k not in LONG_ALLOWED}
    assert over == {}, f"functions over {LONG_FUNCTION} lines: {over}"
    assert all(LONG_ALLOWED.values())


def test_modules_short(report):
    assert report.long_modules == {}


def test_validation_top_is_small(report):
    assert len(report.validation_entries) <= MAX_VALIDATION_ENTRIES, report.validation_entries


def _copy_tree(tmp_path):
    for pkg in ("models", "floquet", "validation"):
        shutil.copytree(ROOT / pkg, tmp_path / pkg,
                        ignore=shutil.ignore_patterns("__pycache__", "*.toml", "examples"))
    return tmp_path


def test_checker_finds_a_deliberate_circle_deferred_import_and_private_name(tmp_path):
    """Negative control: the same checks fail on a copy of the tree with a circle added
    (floquet importing validation inside a function, validation importing floquet), a
    private cross-module import and a long function."""
    tree = _copy_tree(tmp_path)
    (tree / "floquet" / "zz_circle.py").write_text(
        "def f():\n    from validation.zz_back import g\n    return g\n")
    (tree / "validation" / "zz_back.py").write_text(
        "from floquet.zz_circle import f\nfrom floquet.hill import _solve\n\n"
        "def g():\n" + "    x = 1\n" * (LONG_FUNCTION + 1) + "    return f, _solve, x\n")
    rep = analyse(tree)
    assert ["floquet.zz_circle", "validation.zz_back"] in rep.cycles
    assert any("zz_circle.py:2" in d for d in rep.deferred)
    assert any("_solve from floquet.hill" in p for p in rep.private)
    assert "validation/zz_back.py::g" in rep.long_functions
    base = analyse(ROOT)
    assert len(rep.deferred) == len(base.deferred) + 1
