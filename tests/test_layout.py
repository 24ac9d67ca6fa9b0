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


def _imports(name: str, path: Path, tree) -> set:
    """srrr_pin modules that ``name`` imports anywhere (module level or inside functions)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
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
    assert {"candidates", "evaluator", "identification", "screening", "selection", "report"} <= modules


def test_one_frequency_conversion():
    """omega^2 -> Hz is written once (core.modal.frequencies_hz); elsewhere it is called."""
    offenders = []
    for name, (path, _tree) in _modules().items():
        for line, text in enumerate(path.read_text().splitlines(), 1):
            if "2 * np.pi" in text.replace("2.0", "2") and "sqrt" in text and name != "srrr_pin.core.modal":
                offenders.append((name, line, text.strip()))
    assert not offenders, offenders
