"""Command line: ``walkopt simulate | push-tolerance | compare | viability | map | sweep | studies |
codegen | export-qps | bench | demo | view``. Errors are one line, exit status 2."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walkopt.analysis.controller_kinds import CONTROLLERS
from walkopt.analysis.points import BOUNDS
from walkopt.cli.arguments import (
    DIRECTIONS,
    direction,
    finite_float,
    float_list,
    int_in,
    int_list,
    name_list,
    output_dir,
    output_file,
)
from walkopt.cli.output import progress
from walkopt.cli.view import add_view_parser
from walkopt.config import Params, load_params
from walkopt.exceptions import ConfigError, WalkoptError
from walkopt.gait.feasibility import MAX_HORIZON, check_walkable
from walkopt.simulation.fast_loop import LOOPS
from walkopt.simulation.run_files import write_json
from walkopt.simulation.scenarios import (
    SCENARIOS,
    load_scenario_params,
    with_timing,
)

# push-tolerance's three controllers: (JSON key prefix, footsteps.mode, gait.step_timing).
CONTROLLERS_WITH_TIMING = (
    ("fixed", "fixed", "fixed"),
    ("adaptive", "adaptive", "fixed"),
    ("adaptive_timing", "adaptive", "adaptive"),
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage block
        self.exit(2, f"walkopt: error: {message}\n")


def _params(args: argparse.Namespace) -> Params:
    scenario = getattr(args, "scenario", None)
    if scenario is not None:
        return load_scenario_params(scenario, args.config, args.set)
    return check_walkable(load_params(args.config, args.set))


def _json(args: argparse.Namespace, data: dict) -> None:
    """Write ``data`` to ``--json`` when it was given (the path was checked when parsed)."""
    if args.json:
        print(f"wrote {write_json(data, args.json)}")


BENCH_SECTIONS = ("qp", "nonlinear", "c", "loops", "map")


def _loops_line(loops: dict[str, str]) -> str:
    """Which closed loop ran each controller, in one line."""
    return (
        "closed loop: "
        + ", ".join(f"{k} {v}" for k, v in loops.items())
        + (" (fast: the C loop with the generated C MPC; python: the reference loop)")
    )


def cmd_simulate(args: argparse.Namespace) -> int:
    from walkopt.analysis.scenario_run import run_scenario, write_run

    # --footsteps and --backend count as settings of their own, checked with the user's --set
    # (e.g. nonlinear.c_mode = rti needs both), ahead of them.
    first = [f"footsteps.mode={args.footsteps}"] if args.footsteps is not None else []
    first += [f"solver.backend={args.backend}"] if args.backend is not None else []
    args.set = [*first, *args.set]
    params = _params(args)
    if args.push_dv is not None and args.push_mass_ratio is not None:
        raise ConfigError("--push-dv/--push-mass-ratio", "both", "only one of them")
    if args.scenario == "walk" and (args.push_dv is not None or args.push_mass_ratio is not None):
        raise ConfigError(
            "--scenario", "walk", "lateral-push | diagonal-push with --push-dv/--push-mass-ratio"
        )
    if args.backend is not None:
        params = params.with_overrides({"solver.backend": args.backend})
    if args.push_dv is not None:
        params = params.with_overrides({"push.dv": args.push_dv, "push.mass_ratio": 0.0})
    if args.push_mass_ratio is not None:
        params = params.with_overrides({"push.mass_ratio": args.push_mass_ratio})
    result = run_scenario(params, args.scenario, args.footsteps)
    s = result.summary
    solves = (
        f"median solve {s['solve_time_median_s'] * 1e6:.0f} us over {s['ticks']} ticks"
        if s["ticks"]
        else f"no tick solved ({s['fall_detail']})"
    )
    print(
        f"{args.scenario} ({result.params.footsteps.mode}): "
        + (f"fell ({s['fall_reason']}) at {s['fall_time_s']:.2f} s" if s["fell"] else "walked")
        + f", max footstep deviation {s['max_footstep_deviation_m'] * 1000:.1f} mm, {solves}"
    )
    if args.out:
        for p in write_run(result, args.out):
            print(f"wrote {p}")
    _json(args, s)
    return 0


def cmd_push_tolerance(args: argparse.Namespace) -> int:
    from walkopt.analysis.push_tolerance import push_tolerance

    params = _params(args)
    direction = DIRECTIONS[args.direction]
    out: dict = {"direction": args.direction, "direction_deg": direction}
    # The baselines keep the nominal timing whatever gait.step_timing says.
    for key, mode, timing in CONTROLLERS_WITH_TIMING:
        progress(f"push tolerance, {key.replace('_', ' ')}:")
        run = with_timing(params, mode, timing)
        tol = push_tolerance(run, direction, args.time, progress=progress, loop=args.loop)
        out[f"{key}_loop"] = tol.loop
        out[f"{key}_backend"] = run.solver.backend
        out[f"{key}_max_dv_mps"] = tol.max_dv_mps
        out[f"{key}_mass_ratio"] = tol.mass_ratio
        out[f"{key}_fall_reason_above"] = tol.first_fall_reason
    fixed = out["fixed_max_dv_mps"]
    out["ratio"] = out["adaptive_max_dv_mps"] / fixed if fixed else None
    out["ratio_adaptive_timing"] = out["adaptive_timing_max_dv_mps"] / fixed if fixed else None
    out["push_time_s"] = params.push.time if args.time is None else args.time
    out["parameters"] = params.to_dict()
    print(
        f"{args.direction}: fixed {out['fixed_max_dv_mps']:.3f} m/s "
        f"(r = {out['fixed_mass_ratio']:.3f}), adaptive {out['adaptive_max_dv_mps']:.3f} m/s "
        f"(r = {out['adaptive_mass_ratio']:.3f}), ratio "
        + (f"{out['ratio']:.2f}" if out["ratio"] else "-")
        + f", adaptive with step timing {out['adaptive_timing_max_dv_mps']:.3f} m/s, ratio "
        + (f"{out['ratio_adaptive_timing']:.2f}" if out["ratio_adaptive_timing"] else "-")
    )
    print(_loops_line({k: out[f"{k}_loop"] for k, _, _ in CONTROLLERS_WITH_TIMING}))
    print("MPC backend: " + ", ".join(f"{k} {out[f'{k}_backend']}" for k, _, _ in CONTROLLERS_WITH_TIMING))  # fmt: skip
    _json(args, out)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from walkopt.analysis.demo import run_demo

    params = _params(args)
    out = args.out
    written = run_demo(params, out, progress)
    print(f"\nsummary ({out / 'summary.md'}):\n")
    print((out / "summary.md").read_text())
    for name, paths in written.items():
        for p in paths:
            print(f"{name:28s} {p}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from walkopt.analysis.bench.c_mpc import c_table, plot_horizons, run_c_bench
    from walkopt.analysis.bench.c_nonlinear import c_nonlinear_table, run_c_nonlinear_bench
    from walkopt.analysis.bench.closed_loop import (
        bisection_table,
        loop_table,
        map_bench_table,
        run_bisection_bench,
        run_loop_bench,
        run_map_bench,
    )
    from walkopt.analysis.bench.nonlinear import nonlinear_table, run_nonlinear_bench
    from walkopt.analysis.bench.peers import run_python_peers
    from walkopt.analysis.bench.qp_backends import bench_table, run_bench
    from walkopt.analysis.bench.recording import record_ticks

    sections, result = set(args.sections), {}
    if sections & {"qp", "c"}:
        progress("timing every QP backend on the closed-loop QPs of the three scenarios:")
        recording = record_ticks(_params(args))  # the QP sequence every peer and backend shares
    if "qp" in sections:
        result = run_bench(_params(args), args.repeats, progress, recording)
        print(bench_table(result))
    if "nonlinear" in sections:
        progress("nonlinear MPC, closed loop on the turning scenarios:")
        result["nonlinear"] = run_nonlinear_bench(progress)
        print(nonlinear_table(result["nonlinear"]))
        progress("generated nonlinear C MPC (converged and RTI), closed loop on the turning "
                 "scenarios:")  # fmt: skip
        result["c_nonlinear"] = run_c_nonlinear_bench(
            args.c_repeats, args.cflags, args.rounds, args.core, progress
        )
        print(c_nonlinear_table(result["c_nonlinear"], result["nonlinear"]))
    if "c" in sections:
        horizons = tuple(args.horizons)
        progress("generated C MPC against DAQP's C API (interleaved rounds, one core), quadprog:")
        result["peers"] = run_python_peers(recording)
        result["c"] = run_c_bench(_params(args), horizons, args.c_repeats, args.cflags,
                                  args.rounds, args.core, baselines=args.c_baseline,
                                  progress=progress, recording=recording)  # fmt: skip
        print(c_table(result["c"], result["peers"]))
        if args.plot:
            print(f"wrote {plot_horizons(result['c'], args.plot)}")
    if "loops" in sections:
        progress(f"closed-loop ticks per second on core {args.core}, the paper's scenarios:")
        result["loops"] = run_loop_bench(_params(args), args.repeats, args.core, progress=progress)
        print(loop_table(result["loops"]))
        progress("bisections of the adaptive scheme over the map's grid, runs made three ways:")
        result["bisections"] = run_bisection_bench(_params(args), core=args.core, progress=progress)
        print(bisection_table(result["bisections"]))
    if "map" in sections:
        progress(f"walkopt map, default grid, {','.join(args.map_controllers)} and their bounds, "
                 f"{args.map_workers} workers:")  # fmt: skip
        result["map"] = run_map_bench(_params(args), args.map_controllers, args.map_workers,
                                      progress=progress, loop=args.map_loop)  # fmt: skip
        print(map_bench_table(result["map"]))
    _json(args, result)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from walkopt.analysis.compare import compare, compare_table

    params = _params(args)
    out = args.out
    result = compare(params, args.scenario, out, tolerance=not args.no_tolerance, progress=progress)
    print(compare_table(result))
    if "push_tolerance_ratio_nonlinear_to_linear" in result:
        print(
            f"push tolerance ratio nonlinear/linear: {result['push_tolerance_ratio_nonlinear_to_linear']:.2f}"
        )
    if "figure" in result:
        print(f"wrote {result['figure']}")
    _json(args, result)
    return 0


def cmd_viability(args: argparse.Namespace) -> int:
    from walkopt.analysis.push_tolerance import push_tolerance
    from walkopt.analysis.viability import viability_bound

    params = _params(args)
    direction = args.direction
    t = params.push.time if args.time is None else args.time
    out: dict = {"direction_deg": direction, "push_time_s": t}
    for mode, free in (("fixed", False), ("adaptive", True)):
        bound = viability_bound(params, direction, t, footsteps_free=free)
        out[f"bound_{mode}_mps"] = bound.max_dv_mps
        line = (
            f"{mode:8s} bound {bound.max_dv_mps:.4f} m/s ({bound.status}, {bound.samples} samples)"
        )
        if not args.no_tolerance:
            tol = push_tolerance(with_timing(params, mode, "fixed"), direction, t, loop=args.loop)
            out[f"{mode}_loop"] = tol.loop
            out[f"{mode}_max_dv_mps"] = tol.max_dv_mps
            out[f"{mode}_percent_of_bound"] = 100 * tol.max_dv_mps / bound.max_dv_mps
            line += (
                f", tolerance {tol.max_dv_mps:.4f} m/s = {out[f'{mode}_percent_of_bound']:.1f} %"
                f" ({tol.loop} loop)"
            )
        print(line)
    if params.gait.step_timing == "adaptive":  # the LP over the next touchdown time too
        bound = viability_bound(params, direction, t, step_timing=True)
        out["bound_adaptive_timing_mps"] = bound.max_dv_mps
        out["bound_adaptive_timing_touchdown_s"] = bound.touchdown_s
        line = (
            f"adaptive + step timing bound {bound.max_dv_mps:.4f} m/s ({bound.status}, "
            f"touchdown {bound.touchdown_s:.2f} s)"
        )
        if not args.no_tolerance:
            timed = with_timing(params, "adaptive", "adaptive")
            tol = push_tolerance(timed, direction, t, loop=args.loop)
            out["adaptive_timing_loop"] = tol.loop
            out["adaptive_timing_max_dv_mps"] = tol.max_dv_mps
            out["adaptive_timing_percent_of_bound"] = 100 * tol.max_dv_mps / bound.max_dv_mps
            percent = out["adaptive_timing_percent_of_bound"]
            line += f", tolerance {tol.max_dv_mps:.4f} m/s = {percent:.1f} % ({tol.loop} loop)"
        print(line)
    _json(args, out)
    return 0


def cmd_map(args: argparse.Namespace) -> int:
    from walkopt.analysis.push_map import run_map

    params = _params(args)
    controllers, times, out = args.controllers, args.times, args.out
    result = run_map(params, controllers, args.directions, times, bounds=not args.no_bound,
                     out=out, workers=args.workers, scheduler=args.scheduler, progress=progress,
                     loop=args.loop)  # fmt: skip
    print((out / "map.md").read_text())
    for f in result.get("figures", []):
        print(f"wrote {f}")
    print(f"wrote {out / 'map.csv'}")
    _json(args, result)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from walkopt.analysis.parameter_sweep import run_sweep

    params = _params(args)
    controllers, out = args.controllers, args.out
    result = run_sweep(params, args.grid, controllers, args.direction, args.time,
                       out, args.workers, args.scheduler, progress, args.loop)  # fmt: skip
    print(result["table"])
    loops: dict[str, set] = {}
    for r in result["rows"]:
        loops.setdefault(r["kind"], set()).add(str(r.get("loop")))
    print(_loops_line({k: "/".join(sorted(v)) for k, v in loops.items()}))
    for f in result["files"]:
        print(f"wrote {f}")
    return 0


def cmd_studies(args: argparse.Namespace) -> int:
    from walkopt.analysis.paper_studies import QUICK, STUDIES, run_studies

    names = QUICK if args.quick else tuple(STUDIES)
    if args.only:
        names = tuple(n.strip() for n in args.only.split(","))
    for p in run_studies(load_params(), Path(args.out), names, args.workers, progress):
        print(f"wrote {p}")
    return 0


def cmd_export_qps(args: argparse.Namespace) -> int:
    from walkopt.analysis.qp_export import export_qps

    info = export_qps(_params(args), args.scenario, args.out)
    print(
        f"wrote {info['path']}: {info['ticks']} QPs, {info['variables']} variables, {info['rows']} rows"
    )
    return 0


def cmd_codegen(args: argparse.Namespace) -> int:
    from walkopt.codegen.generator import generate
    from walkopt.codegen.nonlinear import generate_nonlinear

    params = _params(args)
    if args.mode == "nonlinear":
        if params.footsteps.mode not in ("adaptive", "nonlinear"):
            raise ConfigError(
                "footsteps.mode",
                params.footsteps.mode,
                "adaptive | nonlinear with --mode nonlinear",
            )
        out = generate_nonlinear(args.out, params.with_overrides({"footsteps.mode": "nonlinear"}))
        print(
            f"wrote {out}: `make -C {out} run` builds and runs the nonlinear C closed loop "
            "(θ free; C99 + libm)"
        )
        return 0
    if params.footsteps.mode != "adaptive":
        raise ConfigError(
            "footsteps.mode", params.footsteps.mode, "adaptive with --mode linear (the default)"
        )
    out = generate(args.out, params)
    print(f"wrote {out}: `make -C {out} run` builds and runs the C closed loop (C99 + libm)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="walkopt", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def loop_option(p: argparse.ArgumentParser) -> None:
        p.add_argument("--loop", choices=LOOPS, default="auto",
                       help="closed loop of the runs: fast (C: the generated C MPC, when the "
                            "controller and a C compiler allow it; what auto picks) or python "
                            "(the reference)")  # fmt: skip

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--config", help="TOML file of parameters (partial is fine)")
        p.add_argument(
            "--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override"
        )

    p = sub.add_parser("simulate", help="run one scenario in closed loop")
    p.add_argument("--scenario", default="walk", help=" | ".join(SCENARIOS))
    p.add_argument("--footsteps", choices=["adaptive", "fixed", "nonlinear"], default=None)
    p.add_argument(
        "--backend", choices=["casadi", "c"], default=None, help="c: the generated C MPC"
    )
    p.add_argument("--push-dv", type=finite_float, default=None, help="push magnitude [m/s]")
    p.add_argument(
        "--push-mass-ratio", type=finite_float, default=None, help="ball mass / robot mass"
    )
    p.add_argument("--out", type=output_dir, help="folder for plots and CSV files")
    p.add_argument("--json", type=output_file(), help="write the summary here")
    common(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("push-tolerance", help="bisect the largest recoverable push, both schemes")
    p.add_argument("--direction", choices=list(DIRECTIONS), default="lateral")
    p.add_argument(
        "--time", type=finite_float, default=None, help="push time [s] (default push.time)"
    )
    p.add_argument("--json", type=output_file(), help="write the result here")
    common(p)
    loop_option(p)
    p.set_defaults(func=cmd_push_tolerance)

    p = sub.add_parser("compare", help="linear (θ planned) vs nonlinear (θ free) on one scenario")
    p.add_argument("--scenario", default="turn", help=" | ".join(SCENARIOS))
    p.add_argument("--out", type=output_dir, help="folder for the side-by-side figure")
    p.add_argument("--json", type=output_file(), help="write the comparison here")
    p.add_argument("--no-tolerance", action="store_true", help="skip the push-tolerance bisection")
    common(p)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("viability", help="the best push any controller could absorb, vs ours")
    p.add_argument("--direction", type=direction, default=90.0, help="lateral | diagonal | degrees")
    p.add_argument(
        "--time", type=finite_float, default=None, help="push time [s] (default push.time)"
    )
    p.add_argument("--no-tolerance", action="store_true", help="only the bounds")
    p.add_argument("--json", type=output_file(), help="write the result here")
    common(p)
    loop_option(p)
    p.set_defaults(func=cmd_viability)

    def parallel(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--workers", type=int_in(1, 1024), default=None, help="local processes (default: cores)"
        )
        p.add_argument(
            "--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786"
        )

    p = sub.add_parser("map", help="push tolerance over directions x push times, vs the bound")
    p.add_argument(
        "--controllers",
        type=name_list((*CONTROLLERS, *BOUNDS)),
        default=["fixed", "adaptive"],
        help=",".join(CONTROLLERS),
    )
    p.add_argument("--directions", type=int_in(1, 360), default=16)
    p.add_argument(
        "--times",
        type=float_list,
        default=None,
        help="push times [s], comma-separated (default: every sample of step 2)",
    )
    p.add_argument("--no-bound", action="store_true", help="skip the viability bounds")
    p.add_argument(
        "--out",
        type=output_dir,
        default=Path("out/map"),
        help="folder (also holds the resumable results)",
    )
    p.add_argument("--json", type=output_file(), help="write the map here")
    common(p)
    parallel(p)
    loop_option(p)
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("sweep", help="push tolerance over a grid of parameters")
    p.add_argument(
        "--grid", action="append", default=[], metavar="SECTION.KEY=V1,V2,...", required=True
    )
    p.add_argument(
        "--controllers",
        type=name_list(CONTROLLERS),
        default=["fixed", "adaptive"],
        help=",".join(CONTROLLERS),
    )
    p.add_argument("--direction", type=direction, default=90.0, help="lateral | diagonal | degrees")
    p.add_argument("--time", type=finite_float, default=1.95, help="push time [s]")
    p.add_argument("--out", type=output_dir, default=Path("out/sweep"))
    common(p)
    parallel(p)
    loop_option(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("studies", help="the push-tolerance studies of docs/reproduction.md")
    p.add_argument("--out", required=True, help="folder (also holds the resumable results)")
    p.add_argument("--quick", action="store_true", help="study 1 (defaults) only")
    p.add_argument("--only", default=None, help="comma-separated studies, e.g. step_timing")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    p.set_defaults(func=cmd_studies)

    p = sub.add_parser("codegen", help="generate the standalone C MPC (make / CMake, C99 + libm)")
    p.add_argument("--out", type=output_dir, required=True, help="folder to write")
    p.add_argument(
        "--mode",
        choices=["linear", "nonlinear"],
        default="linear",
        help="linear (footsteps adaptive) | nonlinear (orientations θ free too, SQP in C)",
    )
    common(p)
    p.set_defaults(func=cmd_codegen)

    p = sub.add_parser("export-qps", help="every tick's QP, solution and active set, as .npz")
    p.add_argument("--scenario", default="lateral-push", help=" | ".join(SCENARIOS))
    p.add_argument("--out", type=output_file(".npz"), required=True, help="FILE.npz")
    common(p)
    p.set_defaults(func=cmd_export_qps)

    p = sub.add_parser("bench", help="time every QP backend on the same closed-loop QPs")
    p.add_argument("--repeats", type=int_in(1, 1000), default=3)
    p.add_argument(
        "--horizons",
        type=int_list(1, MAX_HORIZON),
        default=[15, 30, 60, 100],
        help="N of the C MPC timing (100 builds ~5 min)",
    )
    p.add_argument(
        "--c-repeats", type=int_in(1, 100000), default=20, help="replays of the tick sequence in C"
    )
    p.add_argument("--cflags", default="-std=c99 -O2", help="compiler flags of the timed C code")
    p.add_argument(
        "--rounds", type=int_in(1, 100), default=5, help="interleaved rounds of the C programs"
    )
    p.add_argument("--core", type=int_in(0, 1023), default=1, help="the core the C programs run on")
    p.add_argument(
        "--c-baseline",
        type=Path,
        action="append",
        default=[],
        help="a generated C MPC folder of another version, timed in the same rounds (repeatable)",
    )
    p.add_argument(
        "--plot", type=output_file(".png"), default=None, help="PNG of the C time against N"
    )
    p.add_argument(
        "--sections",
        type=name_list(BENCH_SECTIONS),
        default=["qp", "nonlinear", "c", "loops"],
        help=f"what to time, of {','.join(BENCH_SECTIONS)} (map: the default map grid, minutes)",
    )
    p.add_argument("--map-workers", type=int_in(1, 1024), default=2)
    p.add_argument(
        "--map-controllers",
        type=name_list(CONTROLLERS),
        default=["fixed", "adaptive", "relaxed"],
        help=",".join(CONTROLLERS),
    )
    p.add_argument("--map-loop", choices=LOOPS, default="auto", help="the map's closed loop")
    p.add_argument("--json", type=output_file(), help="write the result here")
    common(p)
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("demo", help="the paper's three scenarios, both schemes, with figures")
    p.add_argument("--out", type=output_dir, default=Path("out/demo"))
    common(p)
    p.set_defaults(func=cmd_demo)

    add_view_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``walkopt`` console script."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # --help, or a value refused by its type (one line already printed)
        return e.code if isinstance(e.code, int) else 2
    try:
        return args.func(args)
    except WalkoptError as e:
        message = str(e)
    except OSError as e:  # a file or a connection that went away after the arguments were checked
        message = f"{e.filename or ''}: {e.strerror or e}".lstrip(": ")
    except KeyboardInterrupt:
        message = "interrupted"
    print(f"walkopt: error: {' '.join(message.split())}", file=sys.stderr)
    return 2
