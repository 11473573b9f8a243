"""Structure of the project tree, read with ``ast`` (nothing is imported).

Used by ``tests/test_structure.py``.  For the packages ``models``, ``floquet`` and
``validation`` (tests and ``examples`` folders left out) it finds:

- import circles: strongly connected components of the module import graph, counting every
  import of a project module, at module level or inside a function (a package and its own
  submodules alone are not a circle: its ``__init__`` re-exports them);
- deferred project imports: imports of project modules inside functions;
- private cross-module imports: ``_name`` imported from another project module (a private
  *module* with public names, SciPy's ``_ivp`` style, is fine);
- functions longer than :data:`LONG_FUNCTION` lines (``def`` line to last line);
- modules longer than :data:`LONG_MODULE` lines;
- entries directly in ``validation/`` (files and folders; ``__init__.py``, ``py.typed`` and
  ``__pycache__`` left out).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

PACKAGES = ("models", "floquet", "validation")
LONG_FUNCTION = 120
LONG_MODULE = 800


@dataclass
class TreeReport:
    """What :func:`analyse` found; lists of readable strings."""

    cycles: list[list[str]] = field(default_factory=list)
    deferred: list[str] = field(default_factory=list)
    private: list[str] = field(default_factory=list)
    long_functions: dict[str, int] = field(default_factory=dict)
    long_modules: dict[str, int] = field(default_factory=dict)
    validation_entries: list[str] = field(default_factory=list)


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _sccs(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of size > 1 (iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on, stack, out = set(), [], []
    counter = 0
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            nxt = next(it, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on.add(nxt)
                    work.append((nxt, iter(sorted(graph[nxt]))))
                elif nxt in on:
                    low[v] = min(low[v], index[nxt])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def analyse(root: Path) -> TreeReport:
    """Read the tree at ``root`` and report its structure (see the module docstring)."""
    root = Path(root).resolve()
    files = [p for pkg in PACKAGES for p in sorted((root / pkg).rglob("*.py"))
             if "examples" not in p.relative_to(root).parts]
    mods = {_module_name(root, p): p for p in files}
    graph: dict[str, set[str]] = {m: set() for m in mods}
    rep = TreeReport()

    def target(name: str) -> str | None:
        while name:
            if name in mods:
                return name
            name = name.rpartition(".")[0]
        return None

    for mod, path in mods.items():
        src = path.read_text(encoding="utf-8")
        rel = str(path.relative_to(root))
        n_lines = len(src.splitlines())
        if n_lines > LONG_MODULE:
            rep.long_modules[rel] = n_lines
        tree = ast.parse(src)
        is_pkg = path.name == "__init__.py"
        ranges = []
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                end = node.end_lineno or node.lineno
                ranges.append((node.lineno, end))
                if end - node.lineno + 1 > LONG_FUNCTION:
                    rep.long_functions[f"{rel}::{node.name}"] = end - node.lineno + 1
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                pairs = [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(mod, is_pkg, node)
                pairs = []
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    pairs.append((sub if sub in mods else base, a.name))
            else:
                continue
            inside = any(a < node.lineno <= b for a, b in ranges)
            for name, imported in pairs:
                tgt = target(name)
                if tgt is None or tgt == mod:
                    continue
                graph[mod].add(tgt)
                if inside:  # one per imported name, as the import reads
                    rep.deferred.append(f"{rel}:{node.lineno} {tgt}")
                if (imported and imported.startswith("_") and not imported.startswith("__")
                        and name == tgt):
                    rep.private.append(f"{rel}:{node.lineno} {imported} from {tgt}")

    def only_a_package(comp):
        # a package's __init__ re-exporting its own submodules is not a circle of ideas
        pkgs = [c for c in comp if mods[c].name == "__init__.py"]
        return len(pkgs) == 1 and all(c == pkgs[0] or c.startswith(pkgs[0] + ".")
                                      for c in comp)

    rep.cycles = [c for c in _sccs(graph) if not only_a_package(c)]
    skip = {"__init__.py", "py.typed", "__pycache__"}
    rep.validation_entries = sorted(p.name for p in (root / "validation").iterdir()
                                    if p.name not in skip)
    return rep
