"""``gearbox-floquet dataset-export``: the files of a dataset sweep (labels.parquet,
signals.h5, manifest.json), written by :func:`validation.sweep.dataset.export`."""

from __future__ import annotations

import json
from pathlib import Path

from validation.sweep.dataset import export

__all__ = ["register", "cmd_export"]


def register(subparsers) -> None:
    """The CLI subcommand ``dataset-export SWEEP_DIR [--out DIR] [--json]``."""
    sp = subparsers.add_parser(
        "dataset-export", help="labels.parquet, signals.h5 and manifest.json of a dataset sweep")
    sp.add_argument("sweep_dir", help="output directory of a sweep with analysis = 'dataset'")
    sp.add_argument("--out", default=None, help="target directory (default SWEEP_DIR/dataset)")
    sp.add_argument("--json", action="store_true", help="print the manifest as JSON")
    sp.set_defaults(func=cmd_export)


def cmd_export(args) -> int:
    """Run ``gearbox-floquet dataset-export``; exit status 0."""
    man = export(args.sweep_dir, args.out)
    if args.json:
        print(json.dumps({k: v for k, v in man.items() if k != "sweep"}, indent=2))
    else:
        target = Path(args.out) if args.out else Path(args.sweep_dir) / "dataset"
        print(f"dataset: {man['rows']} cases -> {target}/labels.parquet, signals.h5, "
              "manifest.json")
    return 0
