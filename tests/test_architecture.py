"""The seams of the layout, checked from the source: who may import whom."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ["behaviours", "planners", "mission", "eval", "sim", "colregs.py", "encounters.py", "fields.py", "geometry.py",
        "grid.py", "guidance.py", "kinematics.py", "messages.py", "scenario.py", "timing.py", "tracking.py", "cost.py",
        "geo.py", "ais.py", "radar.py", "fusion.py", "traffic.py", "view/scene.py"]


def imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def files(*parts: str) -> list[Path]:
    out = []
    for p in parts:
        path = ROOT / p
        out.extend(sorted(path.rglob("*.py")) if path.is_dir() else [path])
    return out


def test_the_core_never_touches_the_wire():
    """Geometry, grid, fields, planner, COLREGS, tracking, sensor fusion, missions and the
    view's messages: no pymavlink, no sockets, no daemon, no SITL, no Foxglove server."""
    for path in files(*(f"usv_guidance/{c}" for c in CORE)):
        bad = {m for m in imports(path) if m.split(".")[0] in ("pymavlink", "socket", "sitl_bridge", "select",
                                                                "foxglove", "websockets")
               or m.startswith(("usv_guidance.daemon", "usv_guidance.link", "usv_guidance.view.foxglove_sink"))}
        assert not bad, (path, bad)


def test_the_sitl_uses_the_public_link_module_not_the_daemon():
    for path in files("sitl_bridge"):
        bad = {m for m in imports(path) if m.startswith("usv_guidance.daemon")}
        assert not bad, (path, bad)


def test_the_product_never_imports_the_sitl():
    for path in files("usv_guidance"):
        assert not {m for m in imports(path) if m.split(".")[0] == "sitl_bridge"}, path


def module_graph() -> dict[str, set[str]]:
    """Every package module's imports of other package modules, at module level and inside
    functions alike; ``from package import submodule`` is an import of the submodule."""
    mods = {}
    for root in ("usv_guidance", "sitl_bridge"):
        for path in files(root):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            mods[name.removesuffix(".__init__")] = path
    graph = {}
    for name, path in mods.items():
        out = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                out.update(a.name for a in node.names if a.name in mods)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    out.add(sub if sub in mods else node.module)
        graph[name] = {m for m in out if m in mods and m != name}
    return graph


def test_no_import_circle():
    """Every import points to a lower layer: no module reaches, directly or round a circle,
    back to itself (a kernel is a leaf; the grid does not import a planner)."""
    graph = module_graph()
    state: dict[str, int] = {}
    circles = []

    def visit(m, path):
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                circles.append(path[path.index(n):] + [n])
            elif n not in state:
                visit(n, path + [n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert circles == []


def test_the_kernels_are_leaves():
    """The compiled kernels take arrays and numbers: they import nothing of the domain."""
    graph = module_graph()
    for name, deps in graph.items():
        if name.startswith("usv_guidance.kernels"):
            assert {d for d in deps if not d.startswith("usv_guidance.kernels")} == set(), name


def test_no_source_file_is_over_600_lines():
    long = {str(p.relative_to(ROOT)): n for p in files("usv_guidance", "sitl_bridge")
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600}
    assert long == {}


def test_no_function_takes_more_than_12_parameters():
    """Beyond a dozen, arguments travel in named groups (a tuple the docstring names, a dataclass)."""
    wide = []
    for path in files("usv_guidance", "sitl_bridge"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = node.args
                names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
                n = len(names) + bool(a.vararg) + bool(a.kwarg) - (names[:1] in (["self"], ["cls"]))
                if n > 12:
                    wide.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n})")
    assert wide == []
