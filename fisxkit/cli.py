"""Command line: ``fisxkit run | validate | scenes | plugins | schema | kernel | report | bench | render |
export``.

``fisxkit state info | fuse | optimise | set``: the simplex toolkit on saved states
(``fisxkit/toolkit.py``).

Exit codes: 0 success, 2 bad input (scene, plugin, arguments), 1 simulation failure.
"""
from __future__ import annotations

import argparse
import sys

from .errors import FisxError, SceneError, SimulationFailure


def _cmd_run(args):
    from .runner import default_out
    from .simulation import load_scene

    sim = load_scene(args.scene)
    sim.command = args.argv
    text = sim.run(until=args.frames, out=args.out or default_out(sim.config), resume=args.resume,
                   overwrite=args.overwrite, progress=True)
    if sim.comm.rank == 0:  # under MPI the first process speaks for all
        print(text)
    return 0


def _cmd_validate(args):
    from .contracts import check
    from .scene.schema import load
    config = load(args.scene)
    check(config)  # the declared plugins' code, as a run checks it before compiling
    n_nodes = len(config.nodes)
    print(f"{args.scene}: valid ({n_nodes} node{'s' * (n_nodes != 1)}, dynamics: "
          f"{', '.join(config.dynamics) or 'none'}, controllers: "
          f"{', '.join(n for n, _ in config.controllers) or 'none'})")
    return 0


def _cmd_scenes(args):
    from .bundled import description, folder, scenes
    found = scenes()
    width = max(map(len, found), default=0)
    print(f"{len(found)} bundled scenes in {folder()} (fisxkit run NAME):")
    for name, path in found.items():
        print(f"  {name:<{width}}  {description(path)}")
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


def _cmd_schema(args):
    from .scene.jsonschema import dumps, generate
    text = dumps(generate())
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


def _describe_param(p, required) -> str:
    default = "required" if p.default is required else f"default {p.default!r}"
    unit = f" [{p.unit}]" if p.unit else ""
    return f"{p.name}: {p.type}{unit}, {default}" + (f" - {p.doc}" if p.doc else "")


def _cmd_kernel(args):
    from .simulation import load_scene
    sim = load_scene(args.scene)
    print(f"# {sim.backend.kernel_path}")
    print(sim.kernel_source())
    return 0


def _cmd_report(args):
    if args.kind == "validation":
        from .validation import run
        out = args.out or "out/validation"
        results = run([args.scene] if args.scene else [], out, quick=args.quick)
        print(open(f"{out}/validation.md").read())
        return 0 if all(r.passed for r in results) else 1
    if args.kind == "stability":
        from .stability import markdown, suite
        rows = suite(quick=args.quick)
        text = markdown(rows)
        out = args.out or "out/stability.md"
        __import__("pathlib").Path(out).parent.mkdir(parents=True, exist_ok=True)
        open(out, "w").write(text)
        print(text)
        crashed = [r for r in rows if r["outcome"] == "crashed"]
        for r in crashed:
            print(f"CRASHED: {r['case']} ({r['integrator']}, {r['step']}, {r['setting']}): {r['message']}", file=sys.stderr)
        return 1 if crashed else 0
    if not args.scene:
        raise ValueError("report accuracy needs a SCENE")
    from .report import accuracy
    out = args.out or f"out/{__import__('pathlib').Path(args.scene).stem}-accuracy"
    rows = accuracy(args.scene, out, rungs=args.rungs, repeats=args.repeats, frames=args.frames, cost=args.cost)
    ok = sum(r["status"] == "ok" for r in rows)
    print(f"{ok} of {len(rows)} settings ran; report in {out}/accuracy.md, accuracy.csv, accuracy.png")
    print(open(f"{out}/accuracy.md").read())
    return 0


def _cmd_render(args):
    from .render import render_outdir
    from .render.cli import options
    job = render_outdir(args.outdir, options(args), frames=args.frames, movie=args.movie)
    print(job.report())
    return 0


def _cmd_export(args):
    from .output.export import export_gsd
    print(export_gsd(args.outdir, args.out))
    return 0


def _cmd_bench(args):
    from .bench import main as bench_main
    return bench_main(args)


def _state_value(text, dtype):
    """One command-line value for a field of ``dtype``: true/false for flags, else a number."""
    if dtype.kind == "b":
        words = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}
        if text.lower() not in words:
            raise ValueError(f"'{text}' is not true or false")
        return words[text.lower()]
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"'{text}' is not a number") from None


def _cmd_state(args):
    from . import toolkit as tk

    def wrote(s, path):
        s.save(path)
        counts = ", ".join(f"{t} {len(next(iter(c.values()), ()))}" for t, c in s.tables.items())
        print(f"wrote {path}: {s.n} particles" + (f", {counts}" if counts else ""))

    if args.state_command == "info":
        s = tk.load(args.file)
        print(f"{args.file}: {tk.summary(s)}")
    elif args.state_command == "fuse":
        a, b = tk.load(args.a), tk.load(args.b)
        fill = {}
        for item in args.fill or ():
            name, sep, text = item.partition("=")
            if not sep or not name:
                raise ValueError(f"--fill {item}: expected NAME=VALUE")
            have = a.arrays.get(name, b.arrays.get(name))
            if have is None:
                raise ValueError(f"--fill {item}: neither state has a field '{name}'")
            try:
                fill[name] = _state_value(text, have.dtype)
            except ValueError as exc:
                raise ValueError(f"--fill {item}: {exc}") from None
        s = tk.fuse(a, b, fill)
        print(f"fused {args.a} ({a.n} particles) and {args.b} ({b.n}); ids of the second from "
              f"{s.arrays['id'][a.n] if b.n else '-'}")
        wrote(s, args.out)
    elif args.state_command == "optimise":
        s = tk.load(args.file)
        n = s.n
        report = tk.optimise(s, args.tolerance)
        print(f"optimised {args.file} (tolerance {args.tolerance:g}): merged {report['particles']} of {n} particles"
              + "".join(f"; {k.replace('_', ' ')}: {v}" for k, v in report.items() if k != "particles"))
        wrote(s, args.out)
    elif args.state_command == "set":
        s = tk.load(args.file)
        if args.field not in s.arrays:
            raise ValueError(f"unknown field '{args.field}'; {args.file} has {', '.join(s.arrays)}")
        try:
            values = [_state_value(v, s.arrays[args.field].dtype) for v in args.value]
        except ValueError as exc:
            raise ValueError(f"--value: {exc}") from None
        mask = tk.select(s, node=args.node, material=args.material, ids=args.ids, box=args.box)
        if not mask.any():
            raise ValueError(f"the selection matches none of the {s.n} particles; nothing written")
        value = values[0] if len(values) == 1 else values
        k = tk.set_field(s, mask, args.field, value)
        print(f"set {args.field} = {' '.join(args.value)} on {k} of {s.n} particles")
        wrote(s, args.out)
    return 0


def parser():
    from .render.cli import add_arguments as render_arguments, at_least
    p = argparse.ArgumentParser(prog="fisxkit", description="Lagrangian particle physics with shadow particles.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene, writing frames, diagnostics and checkpoints")
    r.add_argument("scene")
    r.add_argument("--out", help="output folder (default out/<scene name>)")
    r.add_argument("--frames", type=at_least(1), help="run to this frame count instead of the scene's")
    r.add_argument("--resume", action="store_true", help="continue from the output folder's checkpoint")
    r.add_argument("--overwrite", action="store_true", help="replace what the output folder holds even if it "
                   "is the run of another scene (or no fisxkit run)")
    r.set_defaults(fn=_cmd_run)
    v = sub.add_parser("validate", help="check a scene and report every problem; runs nothing")
    v.add_argument("scene")
    v.set_defaults(fn=_cmd_validate)
    sc_ = sub.add_parser("scenes", help="list the bundled scenes (fisxkit run NAME runs one from any folder)")
    sc_.set_defaults(fn=_cmd_scenes)
    pl = sub.add_parser("plugins", help="list every installed plugin with its parameters")
    pl.set_defaults(fn=_cmd_plugins)
    sc = sub.add_parser("schema", help="print a JSON Schema of scene files for editors, from the installed plugins")
    sc.add_argument("-o", "--out", help="file to write (default: standard output)")
    sc.set_defaults(fn=_cmd_schema)
    k = sub.add_parser("kernel", help="print the fused kernel source generated for a scene")
    k.add_argument("scene")
    k.set_defaults(fn=_cmd_kernel)
    rp = sub.add_parser("report", help="accuracy: error against run time over a ladder of settings; "
                                       "stability: the torture suite")
    rp.add_argument("kind", choices=["accuracy", "stability", "validation"])
    rp.add_argument("scene", nargs="?", help="accuracy: the scene; validation: one case (default: all)")
    rp.add_argument("--quick", action="store_true", help="stability: the quick subset; validation: the short runs")
    rp.add_argument("--out", help="accuracy: report folder (default out/<scene>-accuracy); "
                                  "stability: the Markdown file (default out/stability.md); "
                                  "validation: report folder (default out/validation)")
    rp.add_argument("--rungs", type=at_least(1), default=4, help="settings per integrator and step controller")
    rp.add_argument("--repeats", type=at_least(1), default=2, help="timed runs per setting; the fastest counts")
    rp.add_argument("--frames", type=at_least(1), help="frames to run (default the scene's)")
    rp.add_argument("--cost", choices=["seconds", "evaluations"], default="seconds",
                    help="accuracy: the cost axis, run time or force evaluations (machine-independent)")
    rp.set_defaults(fn=_cmd_report)
    b = sub.add_parser("bench", help="throughput of the benchmark workloads in particle-steps per second, "
                                     "beside a hand-written loop; --compare gates regressions")
    b.add_argument("--n", type=at_least(2), nargs="+", default=[50],
                   help="particles per box edge of the lattice (fluid-box: N = n^3; flood: unused)")
    b.add_argument("--steps", type=at_least(1), default=200)
    b.add_argument("--threads", type=at_least(0), default=0, help="0: all cores")
    b.add_argument("--repeat", type=at_least(1), default=2, help="timed passes of each side, alternated; the best counts")
    b.add_argument("--backend", default="single-scope", choices=["single-scope", "multi-scope"])
    b.add_argument("--precision", default="float64", choices=["float64", "float32"],
                   help="what the pair kernels read (single-scope's `precision`); sums and state stay float64")
    b.add_argument("--workload", nargs="+", default=["fluid-box"],
                   choices=["fluid-box", "fluid", "fluid-thermal", "fluid-container", "binders", "cylinders", "flood"],
                   help="fluid-box: the yardstick; fluid: repulsion + attraction + viscosity (two phases); "
                        "fluid-thermal: fluid plus thermal; fluid-container: fluid in a box of about 2,000 faces; "
                        "binders: the lattice as a solid of binders; cylinders: fluid-box through a rack of "
                        "fixed rods; flood: the bundled flood scene (its own N, timed after 1,000 steps)")
    b.add_argument("--start", action="store_true", help="also time the first step from a cold and a warm kernel cache")
    b.add_argument("--compare", metavar="BASELINE", help="exit 1 if a ratio to the hand-written loop falls below "
                   "0.85 of the baseline's (a file from --save)")
    b.add_argument("--save", metavar="BASELINE", help="write the measured ratios as a baseline")
    b.add_argument("--json", metavar="FILE", help="write every figure measured")
    b.add_argument("--plot", metavar="PNG", help="draw throughput against N")
    b.add_argument("--table", metavar="MD", help="write the figures as docs/performance.md's table (Markdown)")
    b.set_defaults(fn=_cmd_bench)
    rd = sub.add_parser("render", help="draw a run's frames off-screen to PNG (spheres or fluid surface), "
                                       "and a movie")
    render_arguments(rd)
    rd.set_defaults(fn=_cmd_render)
    ex = sub.add_parser("export", help="a run's frames as a trajectory for other tools (GSD: OVITO, freud, HOOMD-blue)")
    ex.add_argument("outdir", help="a run's output folder (with frames/frame_NNNNN.vtp)")
    ex.add_argument("--format", choices=["gsd"], default="gsd", help="trajectory format (default gsd)")
    ex.add_argument("-o", "--out", help="file to write (default OUTDIR/trajectory.gsd)")
    ex.set_defaults(fn=_cmd_export)
    st = sub.add_parser("state", help="the simplex toolkit: inspect, fuse, optimise and edit saved states "
                                      "(checkpoint .npz files)")
    sts = st.add_subparsers(dest="state_command", required=True)
    si = sts.add_parser("info", help="particles, fields, tables and header of a saved state")
    si.add_argument("file")
    sf = sts.add_parser("fuse", help="the particles and tables of A followed by those of B (ids of B renumbered)")
    sf.add_argument("a")
    sf.add_argument("b")
    sf.add_argument("-o", "--out", required=True, help="file to write (may be A or B)")
    sf.add_argument("--fill", action="append", metavar="NAME=VALUE",
                    help="value of a field only one state has, for the other's particles (repeatable)")
    so = sts.add_parser("optimise", help="merge coincident particles; drop self-loop and duplicate binders, "
                                         "cylinders and faces")
    so.add_argument("file")
    so.add_argument("-o", "--out", required=True, help="file to write (may be FILE)")
    so.add_argument("--tolerance", type=float, default=1e-9,
                    help="particles at most this far apart (same fixed flag) merge (default 1e-9)")
    ss = sts.add_parser("set", help="set a field of the selected particles (all, unless selected)")
    ss.add_argument("file")
    ss.add_argument("-o", "--out", required=True, help="file to write (may be FILE)")
    ss.add_argument("--field", required=True)
    ss.add_argument("--value", required=True, nargs="+", help="one value, or 3 for position, velocity, force")
    ss.add_argument("--node", type=int, nargs="+", help="node indices")
    ss.add_argument("--material", type=int, nargs="+", help="material indices")
    ss.add_argument("--ids", type=int, nargs="+", help="particle ids")
    ss.add_argument("--box", type=float, nargs=6, metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"),
                    help="axis-aligned box, bounds included")
    st.set_defaults(fn=_cmd_state)
    return p


def main(argv=None) -> int:
    """Run a command; exit code 0, 2 (bad input) or 1 (simulation failure). Under MPI every
    process runs it, the first alone prints errors, and an error that is not every process's
    (or an interruption) stops them all, so none is left waiting."""
    from .comm import launched_ranks, world
    from .interrupts import install
    args = parser().parse_args(argv)
    args.argv = ["fisxkit", *(sys.argv[1:] if argv is None else argv)]  # what run.json records
    install()
    ranks = world() if launched_ranks() > 1 and args.command in ("run", "bench") else None
    quiet = ranks is not None and ranks.rank > 0

    def say(*lines):
        if not quiet:
            for line in lines:
                print(line, file=sys.stderr)
    try:
        return args.fn(args)
    except SceneError as exc:
        n = len(exc.problems)
        say(f"error: {n} problem{'s' * (n != 1)} in the scene:", *(f"  {p}" for p in exc.problems))
        return 2
    except FisxError as exc:
        kind = "simulation failed" if isinstance(exc, SimulationFailure) else "error"  # e.g. no GL to render
        say(f"{kind}: {exc}")
        return exc.exit_code
    except BrokenPipeError:  # output piped into a reader that stopped (head)
        sys.stderr.close()
        return 0
    except (OSError, ValueError) as exc:  # e.g. a missing checkpoint, an output folder that cannot be written
        say(f"error: {exc}")
        if ranks is not None and not getattr(exc, "collective", False):
            ranks.abort(2)  # this process's alone: the others may be waiting in an exchange
        return 2
    except KeyboardInterrupt as exc:
        say(str(exc) or "interrupted")
        code = getattr(exc, "exit_code", 130)
        if ranks is not None:
            ranks.abort(code)  # the others may be waiting in an exchange
        return code
    except Exception:
        if ranks is None:
            raise
        import traceback
        traceback.print_exc()
        ranks.abort(1)
