"""The package's architecture, checked from its code: no import circle, one eigen seam, calibration as a package."""

import ast
from pathlib import Path

import srrr_pin

PACKAGE = Path(srrr_pin.__file__).resolve().parent
EIGEN_SOLVERS = {"eig", "eigh", "eigvals", "eigvalsh", "eigs", "eigsh", "lobpcg"}


def _modules() -> dict:
    """Dotted module name -> parsed AST, for every module of srrr_pin."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = (path, ast.parse(path.read_text()))
    return out


def _from_target(name: str, path: Path, node: ast.ImportFrom) -> str:
    """The absolute module that ``from ... import`` names in module ``name`` (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    base = package.split(".")
    base = base[:len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(name: str, path: Path, tree) -> set:
    """srrr_pin modules that ``name`` imports anywhere (module level or inside functions)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _from_target(name, path, node)
            if target.startswith("srrr_pin"):
                out.add(target)
                out.update(f"{target}.{a.name}" for a in node.names)  # from package import module
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("srrr_pin"))
    return out


def test_no_import_circle_inside_the_package():
    modules = _modules()
    graph = {}
    for name, (path, tree) in modules.items():
        # a module depends on what it imports; importing a package's __init__ is not a dependency
        # of the package's own modules on each other
        graph[name] = {m for m in _imports(name, path, tree) if m in modules and m != name and m != "srrr_pin"
                       and not name.startswith(m + ".")}
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                raise AssertionError("import circle: " + " -> ".join(stack[stack.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name)
    assert len(graph) > 30  # the walk saw the package


def test_eigen_solvers_are_called_only_from_the_seam():
    calls = []
    for name, (_path, tree) in _modules().items():
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr in EIGEN_SOLVERS:
                calls.append((name, node.lineno, node.attr))
    assert calls and {c[0] for c in calls} == {"srrr_pin.core.modal"}, calls


def test_calibration_is_a_package_along_its_seams():
    modules = {p.stem for p in (PACKAGE / "calibration").glob("*.py")}
    assert {"candidates", "evaluator", "fit", "cross_validation", "screening", "search", "pipeline",
            "report"} <= modules
    assert "identification" not in modules  # one name, one meaning: srrr_pin.identification is modal identification


def test_one_frequency_conversion():
    """omega^2 -> Hz is written once (core.modal.frequencies_hz); elsewhere it is called."""
    offenders = []
    for name, (path, _tree) in _modules().items():
        for line, text in enumerate(path.read_text().splitlines(), 1):
            if "2 * np.pi" in text.replace("2.0", "2") and "sqrt" in text and name != "srrr_pin.core.modal":
                offenders.append((name, line, text.strip()))
    assert not offenders, offenders


#: The layers, lowest first (docs/layout.md): a module imports from its own layer and the layers before it only.
#: The core (the paper's method) imports nothing of the package but itself and the errors; the arm is handed
#: to it (``Model.arm``, :class:`srrr_pin.core.model.ArmLike`).  ``srrr_pin`` is the package's own
#: ``__init__``, the facade of the API, which nothing inside the package imports.
LAYERS = ["errors", "core", "correlation", "arm", "io", "identification", "references", "calibration", "studies",
          "plan", "optimize", "visualization", "cli", "srrr_pin"]


def _layer(module: str) -> str:
    """The layer of a dotted name inside srrr_pin: its subpackage or top module; ``srrr_pin`` for the facade."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "srrr_pin"


def _layer_imports(name: str, path: Path, tree) -> list:
    """(line, imported srrr_pin name, its layer) of every import in a module (module level or inside functions).

    ``from srrr_pin import errors`` imports the module ``srrr_pin.errors`` (layer errors), ``from srrr_pin import
    build_model`` the facade (layer srrr_pin).
    """
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _from_target(name, path, node)
            if target == "srrr_pin":  # names of the package: its modules or the facade's re-exports
                out.extend((node.lineno, f"srrr_pin.{a.name}", _layer(f"srrr_pin.{a.name}")) for a in node.names)
            elif target.startswith("srrr_pin."):
                out.append((node.lineno, target, _layer(target)))
        elif isinstance(node, ast.Import):
            out.extend((node.lineno, a.name, _layer(a.name)) for a in node.names
                       if a.name == "srrr_pin" or a.name.startswith("srrr_pin."))
    return out


def _upward_imports(modules: dict) -> list:
    """Every import of a layer above the importing module's: (module, line, imported, its layer)."""
    upward = []
    for name, (path, tree) in modules.items():
        own = LAYERS.index(_layer(name))
        upward.extend((name, line, target, layer) for line, target, layer in _layer_imports(name, path, tree)
                      if LAYERS.index(layer) > own)
    return upward


def test_every_layer_imports_only_the_layers_below_it():
    modules = _modules()
    unknown = sorted({_layer(name) for name in modules} - set(LAYERS))
    assert not unknown, f"layers missing from LAYERS (place them in the order): {unknown}"
    assert {_layer(name) for name in modules} == set(LAYERS)  # every layer still exists
    assert not _upward_imports(modules), "imports of a layer above: " + "; ".join(
        f"{name}:{line} imports {target} ({layer})" for name, line, target, layer in _upward_imports(modules))


def test_the_core_imports_only_itself_and_the_errors():
    modules = _modules()
    core = {name: entry for name, entry in modules.items() if _layer(name) == "core"}
    assert len(core) > 10
    imported = {target for name, (path, tree) in core.items() for _, target, _ in _layer_imports(name, path, tree)}
    assert imported and all(t == "srrr_pin.core" or t.startswith(("srrr_pin.core.", "srrr_pin.errors"))
                            for t in imported), sorted(imported)


def test_the_layer_walk_sees_an_import_from_above(tmp_path):
    """A core module that imports io (at module level or inside a function) is reported, with its line."""
    text = "from ..errors import ModelFileError\n\ndef f():\n    from ..io.tables import read_json\n"
    tree = ast.parse(text)
    path = tmp_path / "damping.py"
    assert _upward_imports({"srrr_pin.core.damping": (path, tree)}) == [
        ("srrr_pin.core.damping", 4, "srrr_pin.io.tables", "io")]
    assert _upward_imports({"srrr_pin.io.tables": (path, ast.parse("from .. import errors, build_model\n"))}) == [
        ("srrr_pin.io.tables", 1, "srrr_pin.build_model", "srrr_pin")]
