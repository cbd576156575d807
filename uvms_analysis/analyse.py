"""``uvms analyse BAG... [--out DIR]``: metrics.json and figures from recorded bags.

Each bag (a rosbag2 folder written by the graph, or by a real vehicle's bridge with the contract's
topics) gives ``<out>/<name>/metrics.json`` and the figures of uvms_analysis.figures, where
``<name>`` is the run's case (from the parameters stored in the bag) or the bag's folder name.
Several bags also give ``<out>/comparison.md``, ``comparison.json`` and ``comparison.png``.

metrics.json also holds ``contract``: what in the bag did not meet the topic contract (rejected
messages by topic and reason, extra publishers, the nodes' rejection counts; see
uvms_analysis.contract), each problem also printed as a warning line.

Damaged input (uvms_analysis.salvage): a truncated bag (a killed recorder's: no metadata.yaml,
or an MCAP cut short) is analysed up to its last complete chunk, from a rebuilt copy (the bag is
left as it is), with a warning saying how much was lost; a bag missing a topic every step needs,
or with a message layout the contract does not know, is refused with the reason. Errors are one
line each on stderr, never a traceback; the exit code is 1 when any bag could not be analysed.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from .bag import BagError
from .compare import comparison
from .figures import plot_comparison, plot_run
from .metrics import RunRecord
from .run_record import read_run, report_of_run
from .salvage import Recovery, readable_bag
from .series import figure_series


def analyse(bags: Sequence[Path], out: Path | None, stream: IO[str] | None = None) -> int:
    """Analyse ``bags``; the exit code (0, or 1 when any bag could not be analysed)."""
    stream = stream or sys.stderr
    metrics, records, failed = {}, {}, 0
    for bag in bags:
        try:
            with readable_bag(bag) as (path, recovery):
                record, extras = read_run(path)
                m, warnings = report_of_run(record, extras)
                if recovery is not None:
                    m["truncated"] = truncation_warning(recovery, record, extras)
                    warnings.insert(0, m["truncated"])
                name = m["case"] or Path(bag).resolve().parent.name
                folder = (out or Path(bag).resolve().parent) / (name if out else "")
                folder.mkdir(parents=True, exist_ok=True)
                (folder / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
                used = extras["description"]
                plot_run(
                    record,
                    folder,
                    name,
                    joint_limits=(used.q_min, used.q_max),
                    **figure_series(path, extras["stamps_ns"]),
                )
        except BagError as error:
            print(f"uvms analyse: {error}", file=stream)
            failed += 1
            continue
        except OSError as error:  # an unwritable --out, a full disk
            print(f"uvms analyse: {bag}: {error}", file=stream)
            failed += 1
            continue
        for warning in warnings:
            print(f"uvms analyse: {bag}: warning: {warning}", file=stream)
        print(
            f"{name}: {record.t.size} steps, EE RMS {m['ee_position_error_rms_m']:.4f} m, "
            f"max |pitch| {m['vehicle_pitch_max_abs_deg']:.1f} deg -> {folder}",
            file=stream,
        )
        metrics[name], records[name] = m, record
    if len(metrics) > 1:
        try:
            _compare(metrics, records, out or Path.cwd(), stream)
        except OSError as error:
            print(f"uvms analyse: cannot write the comparison: {error}", file=stream)
            failed += 1
    return 1 if failed else 0


def truncation_warning(recovery: Recovery, record: RunRecord, extras: Mapping[str, Any]) -> str:
    """What was lost of a truncated bag: the steps (and seconds) of the run after its last complete
    chunk when the plant reported the run's length on /diagnostics, and the torn bytes."""
    recovered = record.t.size
    text = (
        f"truncated bag ({recovery.reason}): analysed up to its last complete chunk, "
        f"{recovered} steps (t = {record.t[0]:.2f} .. {record.t[-1]:.2f} s)"
    )
    periods = extras.get("run_steps")
    if periods:
        expected = periods + 1  # the states at t_0 .. t_K of K control periods
        lost = max(0, expected - recovered)
        seconds = lost * extras["dt"]
        text += f" of the {expected} the plant reported: {lost} steps ({seconds:.2f} s) lost"
    else:
        text += ": how much of the run came after is unknown (no plant report kept)"
    text += (
        f"; {recovery.chunks} chunks, {recovery.messages} messages kept, a torn tail of "
        f"{recovery.lost_bytes} of {recovery.file_bytes} bytes of {recovery.file.name} dropped"
    )
    if not recovery.custom_data:
        text += "; the run's metadata (scenario, parameters) was lost too"
    return text


def _compare(
    metrics: Mapping[str, Any], records: Mapping[str, RunRecord], target: Path, stream: IO[str]
) -> None:
    table, data = comparison(metrics)
    target.mkdir(parents=True, exist_ok=True)
    (target / "comparison.md").write_text(table)
    (target / "comparison.json").write_text(json.dumps(data, indent=2) + "\n")
    plot_comparison(records, target)
    print(table, file=stream)
