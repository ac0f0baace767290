"""The seams of the layout, checked from the source: who may import whom."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ["behaviours", "planners", "mission", "eval", "sim", "colregs.py", "encounters.py", "fields.py", "geometry.py",
        "grid.py", "guidance.py", "kinematics.py", "messages.py", "scenario.py", "timing.py", "tracking.py", "cost.py",
        "geo.py", "ais.py"]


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
    """Geometry, grid, fields, planner, COLREGS, tracking and missions: no pymavlink, no
    sockets, no daemon, no SITL."""
    for path in files(*(f"usv_guidance/{c}" for c in CORE)):
        bad = {m for m in imports(path) if m.split(".")[0] in ("pymavlink", "socket", "sitl_bridge", "select")
               or m.startswith(("usv_guidance.daemon", "usv_guidance.link"))}
        assert not bad, (path, bad)


def test_the_sitl_uses_the_public_link_module_not_the_daemon():
    for path in files("sitl_bridge"):
        bad = {m for m in imports(path) if m.startswith("usv_guidance.daemon")}
        assert not bad, (path, bad)


def test_the_product_never_imports_the_sitl():
    for path in files("usv_guidance"):
        assert not {m for m in imports(path) if m.split(".")[0] == "sitl_bridge"}, path
