"""The architecture's static rules (docs/architecture.md, "Import rules" and "Named parameters"),
read from the source files: no import cycle in ``src/cpgait`` counting the imports inside
functions, no stage importing what comes later in the flow and no backend the pipeline, mujoco and
matplotlib imported by their owners alone, no integer offset into MuJoCo's state and sensor arrays
outside the module that resolves the model's names, and no ``getattr`` / ``hasattr`` on a backend
(the backend contract, :mod:`cpgait.backends.contract`). Each checker is also run on a small
made-up package that breaks its rule, so a checker that stopped finding anything would fail here."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: mjData's arrays a cpgait module may index only through resolved addresses.
MUJOCO_ARRAYS = {"sensordata", "qpos", "qvel", "qacc", "ctrl", "act", "actuator_force", "qfrc_actuator"}
#: The modules that resolve the model's names into addresses (indices and slices).
NAME_RESOLUTION = {"cpgait/backends/mujoco/addresses.py"}


def _modules(root: Path) -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, is a package's ``__init__``) of every module under ``root``."""
    out = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the modules of the same tree it imports, anywhere in its file (functions too).
    ``from pkg import name`` counts as an import of ``pkg.name`` where that is a module, else of
    ``pkg``."""
    mods = _modules(root)
    graph = {}
    for name, (path, package) in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in mods)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if package else name.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    prefix = ".".join(base + ([node.module] if node.module else []))
                else:
                    prefix = node.module or ""
                for a in node.names:
                    target = f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in mods else prefix
                    if target in mods:
                        deps.add(target)
        deps.discard(name)
        graph[name] = deps
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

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
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


#: Packages that are stages of the flow, and what comes after them in it.
STAGES = ("cpgait.temporal", "cpgait.spatial", "cpgait.kinematics", "cpgait.stability", "cpgait.companding",
          "cpgait.gaits")
LATER = ("cpgait.pipeline", "cpgait.experiments", "cpgait.cli")
#: Third-party packages that one part of cpgait alone imports.
OWNERS = {"mujoco": ("cpgait.backends.mujoco",), "matplotlib": ("cpgait.plots", "cpgait.data.examples")}


def layering_breaches(root: Path) -> list[str]:
    """``module -> module`` of every import against the flow: a stage importing the pipeline, the
    experiments or the CLI, a backend importing the pipeline."""
    out = []
    for name, deps in sorted(import_graph(root).items()):
        for dep in sorted(deps):
            if (name.startswith(STAGES) and dep.startswith(LATER)) or \
                    (name.startswith("cpgait.backends") and dep.startswith("cpgait.pipeline")):
                out.append(f"{name} -> {dep}")
    return out


def foreign_imports(root: Path) -> list[str]:
    """``module imports package`` for every :data:`OWNERS` package imported outside its owners."""
    out = []
    for name, (path, _package) in sorted(_modules(root).items()):
        tops = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                tops.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops.add(node.module.split(".")[0])
        out += [f"{name} imports {pkg}" for pkg, owners in OWNERS.items() if pkg in tops and not name.startswith(owners)]
    return out


def _int_outside_lookups(node: ast.AST) -> bool:
    """An integer literal in an index expression, not inside a nested look-up (``adr[i, 0]``)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, int) and not isinstance(node.value, bool)
    if isinstance(node, (ast.Subscript, ast.Call, ast.Attribute)):
        return False
    return any(_int_outside_lookups(c) for c in ast.iter_child_nodes(node))


def integer_offsets(root: Path, allowed: set[str]) -> list[str]:
    """``file:line: expression`` of every index into a :data:`MUJOCO_ARRAYS` array with an integer
    literal in it (``qpos[f + 3]``, ``sensordata[a + 1]``), outside the ``allowed`` files."""
    hits = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel in allowed:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Subscript):
                continue
            v = node.value
            name = v.attr if isinstance(v, ast.Attribute) else getattr(v, "id", None)
            if name in MUJOCO_ARRAYS and _int_outside_lookups(node.slice):
                hits.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    return hits


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)


def test_no_import_cycle_in_src_counting_imports_inside_functions():
    cycles = import_cycles(import_graph(SRC))
    assert cycles == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle_through_a_function_level_import(tmp_path):
    _write(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from . import b\n",
                      "pkg/b.py": "def f():\n    from .a import x\n", "pkg/sub/__init__.py": "",
                      "pkg/sub/c.py": "from .. import a\nfrom ..sub import d\n", "pkg/sub/d.py": "import pkg.a\n"})
    graph = import_graph(tmp_path)
    assert graph["pkg.sub.c"] == {"pkg.a", "pkg.sub.d"} and graph["pkg.sub.d"] == {"pkg.a"}
    assert import_cycles(graph) == [["pkg.a", "pkg.b"]]


def test_no_stage_imports_what_comes_later_and_no_backend_the_pipeline():
    assert layering_breaches(SRC) == []


def test_mujoco_and_matplotlib_are_imported_by_their_owners_alone():
    assert foreign_imports(SRC) == []


def test_the_layering_and_owner_checks_find_breaches(tmp_path):
    _write(tmp_path, {"cpgait/__init__.py": "", "cpgait/pipeline/__init__.py": "", "cpgait/pipeline/walk.py": "",
                      "cpgait/temporal/__init__.py": "", "cpgait/temporal/src.py": "def f():\n    from ..pipeline import walk\n",
                      "cpgait/backends/__init__.py": "", "cpgait/backends/x.py": "from ..pipeline.walk import W\n",
                      "cpgait/envs.py": "import mujoco.viewer\n", "cpgait/plots.py": "import matplotlib.pyplot\n"})
    assert layering_breaches(tmp_path) == ["cpgait.backends.x -> cpgait.pipeline.walk",
                                           "cpgait.temporal.src -> cpgait.pipeline.walk"]
    assert foreign_imports(tmp_path) == ["cpgait.envs imports mujoco"]


def test_no_integer_offset_into_mujoco_arrays_outside_the_name_resolution():
    hits = integer_offsets(SRC, NAME_RESOLUTION)
    assert hits == [], "offsets instead of resolved names:\n" + "\n".join(hits)


def test_the_offset_check_finds_offsets_and_passes_resolved_addresses(tmp_path):
    _write(tmp_path, {"m.py": "d.qpos[f + 3:f + 7] = q\nx = sensordata[a + 1]\nd.ctrl[2] = 0\n"
                              "y = sensordata[adr[i, 1]]\nd.qpos[free.quat] = q\nz = mp.qvel[mp.qvel_adr[i, k]]\n",
                      "ok.py": "d.qpos[f + 3] = 0\n"})
    hits = integer_offsets(tmp_path, {"ok.py"})
    assert [h.split(": ", 1)[1] for h in hits] == ["d.qpos[f + 3:f + 7]", "sensordata[a + 1]", "d.ctrl[2]"]


def duck_typed_backends(root: Path) -> list[str]:
    """``file:line: call`` of every ``getattr`` / ``hasattr`` on a backend (a name or attribute
    ``backend``, ``_backend`` or ``be``): what a backend offers is the contract's
    (:mod:`cpgait.backends.contract`), not which attributes it happens to have."""
    hits = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in ("getattr", "hasattr") and node.args):
                continue
            obj = node.args[0]
            name = obj.attr if isinstance(obj, ast.Attribute) else getattr(obj, "id", "")
            if name in ("backend", "_backend", "be"):
                hits.append(f"{path.relative_to(root).as_posix()}:{node.lineno}: {ast.unparse(node)}")
    return hits


def test_no_backend_is_duck_typed():
    hits = duck_typed_backends(SRC)
    assert hits == [], "backends asked for attributes outside the contract:\n" + "\n".join(hits)


def test_the_duck_typing_check_finds_getattr_and_hasattr_on_a_backend(tmp_path):
    _write(tmp_path, {"m.py": "a = getattr(backend, 'x', None)\nb = hasattr(self._backend, 'y')\n"
                              "c = getattr(cfg, 'z')\nd = backend.watchdog_s\n"})
    assert [h.split(": ", 1)[1] for h in duck_typed_backends(tmp_path)] == [
        "getattr(backend, 'x', None)", "hasattr(self._backend, 'y')"]
