"""Dependencies run one way: `wind_factory` (physics, JSBSim boundary, factory, sensors,
classical estimators, flights) never imports the learning side (`cnn`, `shift`,
`evaluation`). Checked two independent ways: statically, every import statement (and every
``importlib.import_module`` / ``__import__`` call with a literal name) in every module under
wind_factory/, relative imports resolved; and at run time, importing every module of
wind_factory in a fresh interpreter loads none of the learning packages. The static check is
shown to catch each form of import it looks for."""

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "wind_factory"
LEARNING = ("cnn", "shift", "evaluation")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imported(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in `source`, the source of `module`."""
    base = module.split(".") if is_package else module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                name = ".".join(anchor + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            found.append((node.lineno, name))
            if node.level and not node.module:  # from . import x: x may be a module
                found += [(node.lineno, f"{name}.{a.name}") for a in node.names]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if called in ("import_module", "__import__"):
                found.append((node.lineno, node.args[0].value))
    return found


def _violations(source: str, module: str, is_package: bool = False) -> list[str]:
    return [f"{module}:{line} imports {name}" for line, name in _imported(source, module, is_package)
            if name.split(".")[0] in LEARNING]


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_wind_factory_never_imports_the_learning_side():
    files = _modules()
    assert len(files) >= 10 and PACKAGE / "dataset.py" in files  # the walk sees the package
    bad = []
    for p in files:
        bad += _violations(p.read_text(), _module_name(p), p.name == "__init__.py")
    assert bad == [], "wind_factory must not import the learning side:\n" + "\n".join(bad)


@pytest.mark.parametrize("line", [
    "import cnn",
    "import cnn.model as m",
    "from cnn.columns import INPUT_COLUMNS",
    "from shift import cli",
    "from shift.verdict import flags",
    "import evaluation.report",
    "def f():\n    from cnn.train import fit",
    "importlib.import_module('cnn.export')",
    "__import__('shift.cli')",
])
def test_the_check_catches_each_form_of_import(line):
    assert _violations(textwrap.dedent(line), "wind_factory.trim.inhouse"), line


def test_the_check_resolves_relative_imports_and_passes_clean_code():
    ok = "from . import dataset\nfrom ..cliargs import Parser\nimport numpy\nfrom .build import x\n"
    assert _violations(ok, "wind_factory.factory.cli") == []
    assert ("wind_factory.cliargs" in [n for _, n in _imported(ok, "wind_factory.factory.cli", False)])
    # an __init__ resolves `.` to the package itself
    assert [n for _, n in _imported("from .spec import TrimSpec", "wind_factory.trim", True)] == \
        ["wind_factory.trim.spec"]


def test_importing_every_module_loads_no_learning_package():
    names = [_module_name(p) for p in _modules()]
    code = ("import importlib, sys\n"
            f"for n in {names!r}:\n    importlib.import_module(n)\n"
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in {LEARNING!r}))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout


# --------------------------------------------------------------------------- no import cycles

PACKAGES = ("wind_factory", "cnn", "evaluation", "shift")


def _type_checking_lines(tree: ast.AST) -> set[int]:
    """Lines inside ``if TYPE_CHECKING:`` blocks (imports there are for annotations only)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                for n in ast.walk(sub):
                    if hasattr(n, "lineno"):
                        lines.add(n.lineno)
    return lines


def import_graph(sources: dict[str, tuple[str, bool]]) -> dict[str, set[str]]:
    """module -> the project modules it imports, module-level or deferred inside a function
    (``if TYPE_CHECKING:`` blocks aside). `sources`: module -> (source, is_package).
    ``from . import x`` with x a module is an edge to x only (the package itself is already
    being imported: it is the importer's parent)."""
    graph: dict[str, set[str]] = {m: set() for m in sources}
    for mod, (src, is_pkg) in sources.items():
        skip = _type_checking_lines(ast.parse(src))
        found = _imported(src, mod, is_pkg)
        by_line: dict[int, list[str]] = {}
        for line, name in found:
            by_line.setdefault(line, []).append(name)
        for line, names in by_line.items():
            if line in skip:
                continue
            subs = [n for n in names if any(n.startswith(o + ".") for o in names if o != n)]
            for name in names:
                pkg_of_submodules = [s for s in subs if s.startswith(name + ".")]
                if pkg_of_submodules and all(s in sources for s in pkg_of_submodules):
                    continue  # from . import module_a, module_b
                target = name
                while target and target not in sources:  # import a.b.c: the deepest project module
                    target = target.rpartition(".")[0]
                if target and target != mod:
                    graph[mod].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), and self-loops."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _project_sources() -> dict[str, tuple[str, bool]]:
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            if "__pycache__" not in p.parts:
                out[_module_name(p)] = (p.read_text(), p.name == "__init__.py")
    return out


@pytest.fixture(scope="module")
def project():
    """The four packages' sources and their import graph, built once (~1 s of CPU) for the
    tests that read them; nothing mutates either."""
    sources = _project_sources()
    return sources, import_graph(sources)


def test_no_import_cycle_anywhere(project):
    sources, graph = project
    assert "wind_factory.runner.seam" in sources and "cnn.train" in sources  # the walk sees them
    assert sum(len(v) for v in graph.values()) > 100  # the graph is not empty by a bug
    found = cycles(graph)
    assert found == [], "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_the_cycle_check_finds_cycles_deferred_or_not():
    """Shown to fail when it should: a module-level cycle, one closed by an import inside a
    function, and a package whose __init__ imports a module that imports the package; not a
    TYPE_CHECKING import, nor ``from . import sibling``."""
    base = {"p": ("from .a import x\n", True), "p.a": ("x = 1\n", False)}
    assert cycles(import_graph(base)) == []
    assert cycles(import_graph({**base, "p.a": ("from . import b\nx = 1\n", False),
                                "p.b": ("from .a import x\n", False)})) == [["p.a", "p.b"]]
    deferred = {**base, "p.a": ("def f():\n    from .b import y\nx = 1\n", False),
                "p.b": ("from .a import x\ny = 2\n", False)}
    assert cycles(import_graph(deferred)) == [["p.a", "p.b"]]
    assert cycles(import_graph({**base, "p.a": ("from ..p import z\nx = 1\n", False)})) == [["p", "p.a"]]
    tc = {**base,
          "p.a": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import y\n", False),
          "p.b": ("from .a import x\n", False)}
    assert cycles(import_graph(tc)) == []
    sib = {**base, "p.a": ("from . import b\nx = 1\n", False), "p.b": ("y = 2\n", False)}
    assert cycles(import_graph(sib)) == []


# --------------------------------------------------------------------------- the layers

#: what each low layer may import of the project (each package's docstring says the same):
#: the physics, the JSBSim boundary, the runners, the sensors and the classical estimators
#: never reach up into trims, factory, flights or the learning side
LOW_LAYERS = {
    "wind_factory.errors": set(),
    "wind_factory.xmlfiles": {"wind_factory.jsbsim"},   # its error type only (jsbsim.errors)
    "wind_factory.jsbsim": {"wind_factory.errors", "wind_factory.xmlfiles"},
    "wind_factory.model": {"wind_factory.errors", "wind_factory.xmlfiles", "wind_factory.jsbsim"},
    "wind_factory.runner": {"wind_factory.errors", "wind_factory.versions"},
    "wind_factory.randomise": {"wind_factory.errors", "wind_factory.fileio", "wind_factory.jsbsim",
                               "wind_factory.model", "wind_factory.xmlfiles"},
    "wind_factory.sensors": {"wind_factory.errors", "wind_factory.fileio", "wind_factory.dataset",
                             "wind_factory.model", "wind_factory.randomise"},
    "wind_factory.estimation": {"wind_factory.errors", "wind_factory.fileio", "wind_factory.dataset",
                                "wind_factory.model", "wind_factory.sensors", "wind_factory.randomise"},
}


def _unit(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "wind_factory" and len(parts) > 1 else parts[0]


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for mod, targets in sorted(graph.items()):
        u = _unit(mod)
        if u not in LOW_LAYERS:
            continue
        bad += [f"{mod} imports {t}" for t in sorted(targets)
                if _unit(t) != u and (_unit(t) not in LOW_LAYERS[u] or _unit(t) == "wind_factory.jsbsim"
                                      and u == "wind_factory.xmlfiles" and t != "wind_factory.jsbsim.errors")]
    return bad


def test_low_layers_import_only_what_they_may(project):
    bad = layer_violations(project[1])
    assert bad == [], "\n".join(bad)
    for unit in LOW_LAYERS:  # each package's docstring says what it may import
        path = ROOT / (unit.replace(".", "/") + "/__init__.py")
        if path.exists():
            assert "May import" in (ast.get_docstring(ast.parse(path.read_text())) or ""), unit


def test_the_layer_check_catches_an_upward_import():
    graph = {"wind_factory.model.frames": {"wind_factory.trim.spec"},
             "wind_factory.runner.pool": {"wind_factory.factory.config"},
             "wind_factory.model.dynamics": {"wind_factory.jsbsim.units"}}
    assert layer_violations(graph) == ["wind_factory.model.frames imports wind_factory.trim.spec",
                                       "wind_factory.runner.pool imports wind_factory.factory.config"]
