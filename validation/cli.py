"""Command line: ``gearbox-floquet COMMAND [options]`` (see DESIGN, "Command line").

Every command defaults to the embedded testbed.  Bad input exits with status 2 and one
line ``gearbox-floquet: error: <field path> = <value>: expected ...``, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from models.shaft_basis import BASIS_KINDS, DEFAULT_BASIS, DEFAULT_MODES_PER_PLANE

from .analyses import MODELS

__all__ = ["main", "build_parser"]



class CLIError(ValueError):
    """A bad command-line argument; the message names it."""


def _positive_int(name):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: expected an integer") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} = {v}: expected an integer >= 1")
        return v

    return parse


def _positive_float(name):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: expected a number") from None
        if not (v > 0 and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"{name} = {v}: expected a number > 0")
        return v

    return parse


def _gearbox(args):
    from models import load_gearbox, testbed

    return testbed() if getattr(args, "config", None) is None else load_gearbox(args.config)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, complex | np.complexfloating):
        return [float(o.real), float(o.imag)]
    raise TypeError(type(o))


def _emit(data: dict, as_json: bool, text: str) -> None:
    if as_json:
        print(json.dumps(data, indent=2, default=_json_default))
    else:
        print(text)


# ----------------------------------------------------------------------------- commands
def cmd_config(args) -> int:
    from models import dumps_gearbox
    from models.testbed import testbed_toml

    if args.config is not None:
        text = dumps_gearbox(_gearbox(args))
    else:
        text = testbed_toml()
    if args.out:
        from .io import write_text_atomic

        write_text_atomic(Path(args.out), text)
    else:
        sys.stdout.write(text)
    return 0


def info_data(gb) -> dict:
    from models.derived import mesh_mean_stiffness
    from models.geometry import (
        contact_ratio,
        fundamental_hz,
        mesh_frequencies_hz,
        mesh_harmonic_numbers,
        shaft_speeds_hz,
    )

    speeds = shaft_speeds_hz(gb)
    meshf = mesh_frequencies_hz(gb)
    harm = mesh_harmonic_numbers(gb)
    return {
        "name": gb.name,
        "speed_rpm": gb.operating.speed_rpm,
        "shafts": [s.name for s in gb.shafts],
        "shaft_speeds_hz": [speeds[s.name] for s in gb.shafts],
        "meshes": [m.name for m in gb.meshes],
        "mesh_frequencies_hz": [meshf[m.name] for m in gb.meshes],
        "mesh_harmonics": [harm[m.name] for m in gb.meshes],
        "fundamental_hz": fundamental_hz(gb),
        "contact_ratios": [contact_ratio(gb, i) for i in range(len(gb.meshes))],
        "mean_mesh_stiffness_n_per_m": [mesh_mean_stiffness(gb, i) for i in range(len(gb.meshes))],
    }


def cmd_info(args) -> int:
    d = info_data(_gearbox(args))
    lines = [f"{d['name']} at {d['speed_rpm']:g} rpm"]
    for s, f in zip(d["shafts"], d["shaft_speeds_hz"], strict=True):
        lines.append(f"  shaft {s:<14s} {f:10.4f} Hz")
    for i, m in enumerate(d["meshes"]):
        lines.append(
            f"  mesh  {m:<14s} {d['mesh_frequencies_hz'][i]:10.4f} Hz "
            f"(harmonic {d['mesh_harmonics'][i]}), contact ratio "
            f"{d['contact_ratios'][i]:.4f}, mean stiffness "
            f"{d['mean_mesh_stiffness_n_per_m'][i]:.4g} N/m"
        )
    lines.append(f"  common fundamental {d['fundamental_hz']:.4f} Hz")
    _emit(d, args.json, "\n".join(lines))
    return 0


def cmd_modes(args) -> int:
    from .analyses import modes_data

    gb = _gearbox(args)
    d = modes_data(gb, args.model, args.modes_per_plane, args.basis, args.elements_per_shaft)
    f = np.asarray(d["frequencies_hz"])
    show = f[: args.count] if args.count else f
    lines = [f"{args.model}: {len(f)} natural frequencies at mean mesh stiffness "
             f"({d['rigid_body_modes']} rigid-body mode(s) left out)"]
    lines += [f"  {i + 1:3d}  {v:12.3f} Hz" for i, v in enumerate(show)]
    _emit(d, args.json, "\n".join(lines))
    return 0


def cmd_floquet(args) -> int:
    from .analyses import floquet_data

    gb = _gearbox(args)
    d = floquet_data(gb, model=args.model, method=args.method, harmonics=args.harmonics,
                     modes_per_plane=args.modes_per_plane, basis=args.basis,
                     elements_per_shaft=args.elements_per_shaft)
    f = np.asarray(d["frequencies_hz"])
    lines = [
        f"{args.model} / {args.method}: fundamental {d['fundamental_hz']:.4f} Hz, "
        f"harmonics {d['harmonics']}, Hill size {d['hill_size']}, "
        f"{'stable' if d['stable'] else 'UNSTABLE'}",
    ]
    if d.get("message"):
        lines.append(f"  {d['message']}")
    shown = sorted(set(np.round(f, 6)))
    lines += [f"  {v:12.3f} Hz" for v in shown]
    _emit(d, args.json, "\n".join(lines))
    return 0


def cmd_simulate(args) -> int:
    from .analyses import simulate_to_dir

    gb = _gearbox(args)
    out = simulate_to_dir(gb, model=args.model, duration=args.duration, out=args.out,
                          modes_per_plane=args.modes_per_plane, basis=args.basis,
                          elements_per_shaft=args.elements_per_shaft)
    print(out)
    return 0


def cmd_validate(args) -> int:
    from .suite import run_suite

    gb = _gearbox(args)
    res = run_suite(gb, quick=args.quick, out=Path(args.out))
    print(res.summary_text())
    return 0 if res.passed else 1


def cmd_sweep(args) -> int:
    from .batch import run_sweep_file

    res = run_sweep_file(args.sweep, out=Path(args.out), workers=args.workers,
                         scheduler=args.scheduler, retry_failed=args.retry_failed,
                         quiet=args.quiet)
    print(res.summary_text())
    return 0 if res.n_failed == 0 else 1


def cmd_bench(args) -> int:
    from .bench import run_bench

    d = run_bench(quick=args.quick)
    if args.json:
        print(json.dumps(d["figures"], indent=2, default=_json_default))
    else:
        print(d["table"])
    return 0


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="gearbox-floquet",
        description="Gearbox vibration from first principles: AMM and Exudyn models, "
        "Floquet/Hill analysis, cross-validation.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp, model=False):
        sp.add_argument("--config", metavar="CONFIG",
                        help="TOML gearbox description (default: the embedded testbed)")
        if model:
            sp.add_argument("--model", choices=MODELS, default="amm")
            sp.add_argument("--modes-per-plane", type=_positive_int("--modes-per-plane"),
                            default=DEFAULT_MODES_PER_PLANE, metavar="N",
                            help="assumed/modal functions per shaft and plane before "
                            f"enrichment (default {DEFAULT_MODES_PER_PLANE})")
            sp.add_argument("--basis", choices=BASIS_KINDS, default=DEFAULT_BASIS,
                            help="Ritz basis: free-free modes enriched with static shapes at "
                            "gears and bearings (default, 0.1 %% below 3 kHz), rigid+elastic "
                            "free-free modes, or the paper's elastic-only modes (with "
                            "--modes-per-plane 3 these two are the paper's 24-DOF size)")
            sp.add_argument("--elements-per-shaft", type=_positive_int("--elements-per-shaft"),
                            default=16, metavar="N", help="beam elements per shaft (exudyn-beam)")

    sp = sub.add_parser("config", help="write the default description as TOML")
    common(sp)
    sp.add_argument("--out", metavar="FILE")
    sp.set_defaults(func=cmd_config)

    sp = sub.add_parser("info", help="speeds, mesh frequencies, fundamental, contact ratios")
    common(sp)
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_info)

    sp = sub.add_parser("modes", help="natural frequencies at mean mesh stiffness")
    common(sp, model=True)
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--count", type=_positive_int("--count"), default=None,
                    help="print only the lowest N (JSON has all)")
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("floquet", help="Floquet exponents (Hill or monodromy)")
    common(sp, model=True)
    sp.add_argument("--method", choices=("hill", "monodromy", "auto"), default="hill",
                    help="hill (default: truncation predicted from the monodromy, one Hill "
                    "solve checked against it), monodromy, or auto (monodromy with "
                    "eigenvector-centred unfolding, the fastest)")
    sp.add_argument("--harmonics", type=_positive_int("--harmonics"), default=None,
                    metavar="H", help="Hill truncation (default: raised until converged)")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_floquet)

    sp = sub.add_parser("simulate", help="time response at the operating point")
    common(sp, model=True)
    sp.add_argument("--duration", type=_positive_float("--duration"), default=0.5,
                    metavar="S", help="simulated time (s)")
    sp.add_argument("--out", default="out/simulate", metavar="DIR")
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("validate", help="the cross-validation suite and its report")
    common(sp)
    sp.add_argument("--quick", action="store_true", help="short runs (CI); every check runs")
    sp.add_argument("--out", default="out/validate", metavar="DIR")
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("sweep", help="batch of cases from a sweep file")
    sp.add_argument("sweep", metavar="SWEEP.toml",
                    help="[sweep] analysis, model, options; [grid] description paths = lists")
    sp.add_argument("--out", default="out/sweep", metavar="DIR",
                    help="output folder: cases/<hash>.json, summary.csv, sweep.json")
    sp.add_argument("--workers", type=_positive_int("--workers"), default=None, metavar="N",
                    help="local worker processes (default: the core count; 1: in-process)")
    sp.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="Dask distributed scheduler address (e.g. tcp://host:8786)")
    sp.add_argument("--retry-failed", action="store_true",
                    help="recompute the cases recorded as failed")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("bench", help="performance figures measured side by side")
    sp.add_argument("--quick", action="store_true")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_bench)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        if os.environ.get("GEARBOX_FLOQUET_DEBUG"):
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"gearbox-floquet: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gearbox-floquet: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
