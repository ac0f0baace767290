"""Planners behind one interface, chosen by name through one registry.

A planner module registers itself with ``@register("name")``; every module in
this package is imported on first use, so adding a planner touches one file.
"""

from __future__ import annotations

import importlib
import pkgutil

from usv_guidance.errors import PlannerError
from usv_guidance.grid import OccupancyGrid
from usv_guidance.planners.base import Planner, PlannerConfig

_REGISTRY: dict[str, type[Planner]] = {}
_loaded = False


def register(name: str):
    def deco(cls: type[Planner]) -> type[Planner]:
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def _load_all() -> None:
    global _loaded
    if not _loaded:
        for info in pkgutil.iter_modules(__path__):
            importlib.import_module(f"{__name__}.{info.name}")
        _loaded = True


def planner_names() -> list[str]:
    _load_all()
    return sorted(_REGISTRY)


def make_planner(name: str, grid: OccupancyGrid, config: PlannerConfig | None = None) -> Planner:
    _load_all()
    try:
        cls = _REGISTRY[name]
    except KeyError:
        raise PlannerError(f"unknown planner {name!r}; known: {', '.join(planner_names())}") from None
    return cls(grid, config)


__all__ = ["Planner", "PlannerConfig", "make_planner", "planner_names", "register"]
