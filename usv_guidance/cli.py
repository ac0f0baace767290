"""Command-line interface: ``usv-guidance SUBCOMMAND ...``.

User mistakes (bad files, bad arguments) end in one line on stderr and exit 2;
``main`` never lets a traceback reach the user for them.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path

from usv_guidance import __version__
from usv_guidance.errors import UsvGuidanceError

log = logging.getLogger("usv_guidance")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line and exit 2, as argparse does, with our prefix
        self.exit(2, f"usv-guidance: error: {message}\n")


def create_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="usv-guidance", description="LSDA-APF guidance for unmanned surface vessels.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: every decision)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser(
        "simulate",
        help="run a scenario file in the in-process simulator",
        description="Run a scenario (TOML) in the deterministic in-process simulator and report who arrived, "
        "who met whom and what the rules made each vessel do. Exit 0 when the simulation ran, whatever its "
        "outcome; 2 on a bad file.",
    )
    sim.add_argument("scenario", type=Path, help="scenario file (.toml), e.g. mission_files/scenarios/head_on.toml")
    sim.add_argument("--planner", choices=["lsda-apf", "apf"], help="replace the guidance of every non-straight vessel")
    sim.add_argument("--json", type=Path, metavar="OUT.json", help="write the full result (tracks included) as JSON")
    sim.add_argument("--plot", type=Path, metavar="OUT.png", help="write a trajectory plot")
    sim.add_argument("--astar", action="store_true",
                     help="compare each guided vessel's track with the A* path on the same grid (Table 3)")
    sim.set_defaults(handler=cmd_simulate)
    return parser


def cmd_simulate(args: argparse.Namespace) -> int:
    from usv_guidance.scenario import load_scenario
    from usv_guidance.sim.world import simulate

    scn = load_scenario(args.scenario)
    result = simulate(scn, planner=args.planner)
    data = result.to_json()
    astar_paths = {}
    if args.astar:
        from usv_guidance.sim.reference import astar_reference

        grid = scn.grid.build()
        for v, spec in zip(data["vessels"], scn.vessels):
            if v["guidance"] != "straight" and spec.goal_m is not None:
                ref = astar_reference(grid, spec.start_m, spec.goal_m)
                v["astar"] = ref
                if ref:
                    astar_paths[f"A* for {spec.name}"] = ref["path_m"]
    sep = data["min_separation_m"]
    print(f"scenario {scn.name}: {len(scn.vessels)} vessels, {data['t_end_s']:.0f} s simulated, "
          f"{data['collisions']} collisions, min separation "
          f"{'n/a' if sep is None else f'{sep:.2f} m'} (safe distance {scn.safe_distance_m:g} m)")
    for v in data["vessels"]:
        status = "arrived" if v["reached_goal"] else (
            "COLLIDED" if v["collided"] else "GROUNDED" if v["grounded"] else f"not arrived ({v['final_reason']})")
        print(f"  {v['name']:<10} {v['guidance']:<9} {status:<12} t={v['time_s']:.0f} s  "
              f"path {v['path_length_m']:.2f} m  inflections {v['inflection_points']}  cost {v['cost']['total']:.1f}")
        if v.get("astar"):
            a = v["astar"]
            print(f"      A* on the same grid: path {a['path_length_m']:.2f} m  inflections {a['inflection_points']}")
        if v["discrimination_steps"]:
            print(f"      escaped a local minimum ({v['discrimination_steps']} steps with v_status true)")
        for e in v["encounters"]:
            if e["event"] == "start":
                print(f"      t={e['t_s']:>5.0f} s  {e['type']} with {e['other']}: {e['action']}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(data, indent=1, allow_nan=False))
        print(f"wrote {args.json}")
    if args.plot:
        from usv_guidance.sim.plot import plot_result

        print(f"wrote {plot_result(result, args.plot, extra_paths=astar_paths)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = create_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.handler(args)
    except UsvGuidanceError as exc:
        print(f"usv-guidance: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. an output folder we may not write
        print(f"usv-guidance: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
