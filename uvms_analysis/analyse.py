"""``uvms analyse BAG... [--out DIR]``: metrics.json and figures from recorded bags.

Each bag (a rosbag2 folder written by the graph, or by a real vehicle's bridge with the contract's
topics) gives ``<out>/<name>/metrics.json`` and the figures of uvms_analysis.figures, where
``<name>`` is the run's case (from the parameters stored in the bag) or the bag's folder name.
Several bags also give ``<out>/comparison.md``, ``comparison.json`` and ``comparison.png``. Errors
(a missing, damaged or foreign bag) are one line each on stderr, never a traceback.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO

from .bag import BagError, figure_series, metrics_from_bag, read_run
from .compare import comparison
from .figures import plot_comparison, plot_run


def analyse(bags: Sequence[Path], out: Path | None, stream: IO[str] | None = None) -> int:
    """Analyse ``bags``; the exit code (0, or 1 when any bag could not be analysed)."""
    stream = stream or sys.stderr
    metrics, records, failed = {}, {}, 0
    for bag in bags:
        try:
            record, extras = read_run(bag)
            m = metrics_from_bag(bag, extras["description"])
        except BagError as error:
            print(f"uvms analyse: {error}", file=stream)
            failed += 1
            continue
        name = m["case"] or Path(bag).resolve().parent.name
        folder = (out or Path(bag).resolve().parent) / (name if out else "")
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
        plot_run(record, folder, name, **figure_series(bag, extras["stamps_ns"]))
        for warning in extras.get("warnings", []):
            print(f"uvms analyse: {bag}: warning: {warning}", file=stream)
        print(
            f"{name}: {record.t.size} steps, EE RMS {m['ee_position_error_rms_m']:.4f} m, "
            f"max |pitch| {m['vehicle_pitch_max_abs_deg']:.1f} deg -> {folder}",
            file=stream,
        )
        metrics[name], records[name] = m, record
    if len(metrics) > 1:
        target = out or Path.cwd()
        table, data = comparison(metrics)
        target.mkdir(parents=True, exist_ok=True)
        (target / "comparison.md").write_text(table)
        (target / "comparison.json").write_text(json.dumps(data, indent=2) + "\n")
        plot_comparison(records, target)
        print(table, file=stream)
    return 1 if failed else 0
