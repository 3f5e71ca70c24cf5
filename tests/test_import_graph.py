"""No import circle anywhere in the installed packages, imports inside functions included,
nothing but ``python -m amodal`` imports the command line, and no layer below ``amodal``
(manifests, datagen, converters, lacnet) imports ``amodal`` anywhere."""
import ast
import importlib.util
import sys
from pathlib import Path

PACKAGES = ("amodal", "converters", "datagen", "lacnet", "manifests")
# the layers below amodal: none of their modules may import it, not even inside a function
BELOW_AMODAL = ("manifests", "datagen", "converters", "lacnet")


def module_files(root: Path, packages: tuple[str, ...]) -> dict[str, Path]:
    """``{dotted module name: file}`` of every module of ``packages`` below ``root``."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """``{module: the modules of ours it imports anywhere in its file}``; ``from package import
    name`` counts as importing ``package.name`` when that is a module."""
    def ours(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for module, path in modules.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                targets.update(ours(alias.name) for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parent = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join(parent + ([base] if base else []))
                targets.update(ours(f"{base}.{alias.name}") or ours(base) for alias in node.names)
        graph[module] = {t for t in targets if t is not None and t != module}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on_stack.discard(component[-1])
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph)))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


def imports_from_above(graph: dict[str, set[str]], below: tuple[str, ...] = BELOW_AMODAL,
                       above: str = "amodal") -> dict[str, list[str]]:
    """``{module of the packages below: the modules of package above it imports}``, for each
    module that imports any."""
    def within(name: str, package: str) -> bool:
        return name == package or name.startswith(package + ".")

    found = {module: sorted(t for t in targets if within(t, above))
             for module, targets in graph.items() if any(within(module, p) for p in below)}
    return {module: hits for module, hits in found.items() if hits}


def installed_root() -> Path:
    return Path(importlib.util.find_spec("manifests").origin).parents[1]


def test_no_package_imports_in_a_circle():
    modules = module_files(installed_root(), PACKAGES)
    assert len(modules) > 100 and "amodal.demo.run" in modules
    assert cycles(import_graph(modules)) == []


def test_nothing_but_the_entry_point_imports_the_command_line():
    graph = import_graph(module_files(installed_root(), PACKAGES))
    assert sorted(m for m, targets in graph.items() if "amodal.cli" in targets) == ["amodal.__main__"]


def test_a_circle_through_an_import_inside_a_function_is_found(tmp_path):
    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "sub" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("from pkg.sub import b\n")
    (tmp_path / "pkg" / "sub" / "b.py").write_text("def late():\n    from ..c import f\n")
    (tmp_path / "pkg" / "c.py").write_text("def f():\n    import pkg.a\n")
    (tmp_path / "pkg" / "d.py").write_text("import pkg.a\n")
    graph = import_graph(module_files(tmp_path, ("pkg",)))
    assert graph["pkg.sub.b"] == {"pkg.c"}
    assert cycles(graph) == [["pkg.a", "pkg.c", "pkg.sub.b"]]


def test_no_layer_below_amodal_imports_amodal():
    graph = import_graph(module_files(installed_root(), PACKAGES))
    assert {"lacnet.train", "lacnet.training", "datagen.pipeline", "converters", "manifests"} <= set(graph)
    assert imports_from_above(graph) == {}


def test_an_amodal_import_below_it_is_found_inside_a_function_too(tmp_path):
    for package in ("amodal", "amodal/evaluation", "lacnet", "datagen"):
        (tmp_path / package).mkdir(parents=True)
        (tmp_path / package / "__init__.py").write_text("")
    (tmp_path / "amodal" / "evaluation" / "metrics.py").write_text("import lacnet.train\n")
    (tmp_path / "lacnet" / "train.py").write_text("import datagen\n\ndef validate():\n"
                                                  "    from amodal.evaluation.metrics import instance_miou\n")
    (tmp_path / "datagen" / "__init__.py").write_text("import amodal\n")
    graph = import_graph(module_files(tmp_path, ("amodal", "lacnet", "datagen")))
    assert imports_from_above(graph) == {"datagen": ["amodal"], "lacnet.train": ["amodal.evaluation.metrics"]}
    assert imports_from_above(graph, below=("lacnet",)) == {"lacnet.train": ["amodal.evaluation.metrics"]}


def test_benchmarks_import_no_test_module():
    tests = Path(__file__).resolve().parent
    test_modules = {p.stem for p in tests.glob("*.py")} | {"tests"}
    found = {}
    for path in sorted((tests.parent / "benchmarks").glob("*.py")):
        names = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names.add(node.module.split(".")[0])
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) and "tests" in node.value.split("'"):
                names.add("tests")
        found[path.name] = sorted(names & test_modules)
    assert len(found) > 5
    assert {name: hits for name, hits in found.items() if hits} == {}
