"""The layer order of docs/architecture.md, checked on the import graph of blockrc/.

Every module of ``blockrc`` belongs to a *component* (its first package below
``blockrc``, or the module itself for a top-level file) and every component to a
layer. A module may import its own component and the components of lower layers,
never a component of its own layer or of a higher one. Every import counts: at
the top of a module or inside a function, relative or absolute, and the
``"blockrc.x.y"`` / ``"blockrc.x.y:name"`` strings handed to ``importlib`` (the
deprecated aliases of names that moved up a layer, which are listed below).
"""

from __future__ import annotations

import ast
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator, Mapping, Sequence

import pytest

BLOCKRC = Path(__file__).resolve().parents[1] / "blockrc"

#: Lowest first; the components of one layer do not import each other.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "deprecation"),
    ("framework",),
    ("blocks",),
    ("simulation",),
    ("__init__", "splines", "symbolic", "robots", "model_file", "drawing"),
    ("systems", "analysis", "fmi", "sweep"),
    ("paper",),
    ("cli",),
    ("__main__",),
)

#: Upward edges that exist only as deprecated aliases of moved names (removed with
#: the aliases): (importing module, imported module).
DEPRECATED_ALIASES = frozenset({
    ("blockrc.robots", "blockrc.paper.case"),
    ("blockrc.sweep", "blockrc.paper.sweep_target"),
    ("blockrc.sweep", "blockrc.paper.sweep"),
    ("blockrc.sweep", "blockrc.paper.dask_runner"),
    ("blockrc.fmi", "blockrc.paper.arm_fmu"),
    ("blockrc.fmi.importing", "blockrc.paper.arm_fmu"),
})

_MODULE_STRING = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)+(:\w+)?")


@dataclass(frozen=True)
class Edge:
    """``source`` imports ``target`` at ``file:line``."""

    source: str
    target: str
    file: Path
    line: int


def module_name(path: Path, root: Path, package: str) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([package, *parts])


def _parse_all(paths: Sequence[Path]) -> list[ast.Module]:
    """The syntax trees, parsed on a fresh thread: CPython 3.11's parser can fail with "AST constructor
    recursion depth mismatch" on a thread whose recursion counter an earlier extension call left off."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(lambda: [ast.parse(p.read_text(encoding="utf-8"), filename=str(p)) for p in paths]).result()


def import_edges(root: Path, package: str) -> Iterator[Edge]:
    """Every import of ``package`` (whose folder is ``root``) by one of its own modules."""
    paths = sorted(root.rglob("*.py"))
    for path, tree in zip(paths, _parse_all(paths)):
        source = module_name(path, root, package)
        is_package = path.name == "__init__.py"
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = source.split(".") if is_package else source.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    prefix = ".".join(base)
                    stem = f"{prefix}.{node.module}" if node.module else prefix
                else:
                    stem = node.module or ""
                # ``from pkg import sub`` imports the module pkg.sub when there is one
                targets = [stem] + [f"{stem}.{alias.name}" for alias in node.names
                                    if _is_module(root, package, f"{stem}.{alias.name}")]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                if _MODULE_STRING.fullmatch(node.value) and node.value.startswith(package + "."):
                    targets = [node.value.partition(":")[0]]
            for target in targets:
                if target == package or target.startswith(package + "."):
                    yield Edge(source, target, path, getattr(node, "lineno", 0))


def _is_module(root: Path, package: str, dotted: str) -> bool:
    if not dotted.startswith(package + "."):
        return False
    rel = Path(*dotted.split(".")[1:])
    return (root / rel).with_suffix(".py").is_file() or (root / rel / "__init__.py").is_file()


def component(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def layer_violations(
    edges: Iterable[Edge], layers: Sequence[Sequence[str]], allowed: Iterable[tuple[str, str]] = (),
) -> list[str]:
    """The edges that break the layer order, one line each (``file:line source imports target``)."""
    rank: Mapping[str, int] = {name: i for i, layer in enumerate(layers) for name in layer}
    allowed = set(allowed)
    problems = []
    for e in edges:
        src, dst = component(e.source), component(e.target)
        where = f"{e.file.as_posix()}:{e.line}"
        for name in (src, dst):
            if name not in rank:
                problems.append(f"{where} {e.source} -> {e.target}: component {name!r} has no layer "
                                "(add it to the layer order of docs/architecture.md and to LAYERS)")
        if src == dst or src not in rank or dst not in rank or (e.source, e.target) in allowed:
            continue
        if rank[dst] >= rank[src]:
            how = "the same layer as" if rank[dst] == rank[src] else "a higher layer than"
            problems.append(f"{where} {e.source} imports {e.target}: {dst!r} is in {how} {src!r}")
    return problems


def assert_layered(root: Path, package: str, layers: Sequence[Sequence[str]],
                   allowed: Iterable[tuple[str, str]] = ()) -> None:
    problems = layer_violations(import_edges(root, package), layers, allowed)
    assert not problems, "imports against the layer order:\n" + "\n".join(problems)


def test_blockrc_imports_follow_the_layer_order():
    assert_layered(BLOCKRC, "blockrc", LAYERS, DEPRECATED_ALIASES)


def test_every_listed_alias_edge_exists_and_points_up():
    """The allowance stays as small as the aliases: each listed edge is real."""
    edges = {(e.source, e.target) for e in import_edges(BLOCKRC, "blockrc")}
    assert DEPRECATED_ALIASES <= edges


def test_the_documented_order_is_the_checked_one():
    text = (BLOCKRC.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    for layer in LAYERS:
        for name in layer:
            if name not in ("__init__", "__main__"):
                assert f"`{name}`" in text, f"{name} is missing from the layer order in docs/architecture.md"


def _write(root: Path, files: Mapping[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_the_check_fails_on_an_upward_import(tmp_path):
    pkg = tmp_path / "pkg"
    _write(pkg, {
        "__init__.py": "",
        "low/__init__.py": "",
        "low/core.py": "import os\n\n\ndef helper():\n    from ..high import tool  # lazy, still an edge\n    return tool\n",
        "high/__init__.py": "from ..low import core\n",
        "high/tool.py": "",
    })
    layers = [("__init__", "low"), ("high",)]
    problems = layer_violations(import_edges(pkg, "pkg"), layers)
    assert len(problems) == 2  # the import of pkg.high and of its module pkg.high.tool, at one line
    assert all("pkg/low/core.py:5 pkg.low.core imports pkg.high" in p for p in problems)
    with pytest.raises(AssertionError, match=r"low/core\.py:5 pkg\.low\.core imports pkg\.high"):
        assert_layered(pkg, "pkg", layers)
    # allowed as a listed alias, the same tree passes
    assert_layered(pkg, "pkg", layers, allowed=[("pkg.low.core", "pkg.high"), ("pkg.low.core", "pkg.high.tool")])


def test_the_check_fails_on_a_sideways_import_an_alias_string_and_an_unplaced_package(tmp_path):
    pkg = tmp_path / "pkg"
    _write(pkg, {
        "__init__.py": "",
        "a.py": "import pkg.b\n",
        "b.py": "MOVED = {'old': 'pkg.c.mod:new'}\n",
        "c/__init__.py": "",
        "c/mod.py": "",
        "d.py": "from . import a\n",
    })
    problems = layer_violations(import_edges(pkg, "pkg"), [("__init__",), ("a", "b"), ("c",)])
    text = "\n".join(problems)
    assert "pkg/a.py:1 pkg.a imports pkg.b: 'b' is in the same layer as 'a'" in text
    assert "pkg/b.py:1 pkg.b imports pkg.c.mod: 'c' is in a higher layer than 'b'" in text
    assert "component 'd' has no layer" in text
