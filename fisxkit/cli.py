"""Command line: ``fisxkit run | validate | plugins | kernel | bench``.

Exit codes: 0 success, 2 bad input (scene, plugin, arguments), 1 simulation failure.
"""
from __future__ import annotations

import argparse
import sys

from .errors import FisxError, SceneError


def _cmd_run(args):
    from .progress import Progress
    from .runner import Runner
    from .simulation import load_scene

    sim = load_scene(args.scene)
    frames = args.frames if args.frames is not None else sim.config.time["frames"]
    runner = Runner(sim, args.out)
    runner.prepare(resume=args.resume)
    if sim.state.frame >= frames:
        print(f"{args.scene}: already at frame {sim.state.frame} of {frames}; nothing to do")
        return 0
    runner.progress = Progress(frames, sim.state.frame)
    print(runner.run(frames))
    return 0


def _cmd_validate(args):
    from .scene.schema import load
    config = load(args.scene)
    n_nodes = len(config.nodes)
    print(f"{args.scene}: valid ({n_nodes} node{'s' * (n_nodes != 1)}, dynamics: "
          f"{', '.join(config.dynamics) or 'none'}, controllers: "
          f"{', '.join(n for n, _ in config.controllers) or 'none'})")
    return 0


def _cmd_plugins(args):
    from .registry import registry
    from .spec import REQUIRED
    for spec in registry().all():
        print(f"{spec.name}  [{spec.kind}{', ' + spec.form if spec.kind == 'dynamic' else ''}]  "
              f"from {spec.dist}")
        if spec.doc:
            print(f"    {spec.doc}")
        for p in spec.params:
            print("    " + _describe_param(p, REQUIRED))
        component = getattr(spec, "component", ())
        if component:
            own = {p.name for p in spec.params}
            print(f"    on a node, under '{spec.table}:'" + (" (a parameter also named above defaults to the "
                                                             "dynamic's value)" if own & {p.name for p in component} else "") + ":")
            for p in component:
                print("      " + _describe_param(p, REQUIRED))
        if spec.reads or spec.writes:
            print(f"    reads {', '.join(spec.reads) or '-'}; writes {', '.join(spec.writes) or '-'}")
    return 0


def _describe_param(p, required) -> str:
    default = "required" if p.default is required else f"default {p.default!r}"
    unit = f" [{p.unit}]" if p.unit else ""
    return f"{p.name}: {p.type}{unit}, {default}" + (f" - {p.doc}" if p.doc else "")


def _cmd_kernel(args):
    from .simulation import load_scene
    sim = load_scene(args.scene)
    print(f"# {sim.backend.kernels.SOURCE_PATH}")
    print(sim.kernel_source())
    return 0


def _cmd_bench(args):
    from .bench import main as bench_main
    return bench_main(args)


def parser():
    p = argparse.ArgumentParser(prog="fisxkit", description="Lagrangian particle physics with shadow particles.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene, writing frames, diagnostics and checkpoints")
    r.add_argument("scene")
    r.add_argument("--out", help="output folder (default out/<scene name>)")
    r.add_argument("--frames", type=int, help="run to this frame count instead of the scene's")
    r.add_argument("--resume", action="store_true", help="continue from the output folder's checkpoint")
    r.set_defaults(fn=_cmd_run)
    v = sub.add_parser("validate", help="check a scene and report every problem; runs nothing")
    v.add_argument("scene")
    v.set_defaults(fn=_cmd_validate)
    pl = sub.add_parser("plugins", help="list every installed plugin with its parameters")
    pl.set_defaults(fn=_cmd_plugins)
    k = sub.add_parser("kernel", help="print the fused kernel source generated for a scene")
    k.add_argument("scene")
    k.set_defaults(fn=_cmd_kernel)
    b = sub.add_parser("bench", help="throughput of the fluid-box workloads in particle-steps per second")
    b.add_argument("--n", type=int, nargs="+", default=[50], help="particles per box edge (N = n^3)")
    b.add_argument("--steps", type=int, default=200)
    b.add_argument("--threads", type=int, default=0, help="0: all cores")
    b.add_argument("--repeat", type=int, default=2, help="timed passes; the best is reported")
    b.add_argument("--workload", nargs="+", default=["fluid-box"], choices=["fluid-box", "fluid", "fluid-thermal"],
                   help="fluid-box: the yardstick; fluid: repulsion + attraction + viscosity (two phases); "
                        "fluid-thermal: fluid plus thermal")
    b.set_defaults(fn=_cmd_bench)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.fn(args)
    except SceneError as exc:
        n = len(exc.problems)
        print(f"error: {n} problem{'s' * (n != 1)} in the scene:", file=sys.stderr)
        for problem in exc.problems:
            print(f"  {problem}", file=sys.stderr)
        return 2
    except FisxError as exc:
        kind = "simulation failed" if exc.exit_code == 1 else "error"
        print(f"{kind}: {exc}", file=sys.stderr)
        return exc.exit_code
    except (OSError, ValueError) as exc:  # e.g. a missing checkpoint, an output folder that cannot be written
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
