#!/usr/bin/env python3
"""Median GPU (and CPU) milliseconds per pass from `editor profile` Chrome traces, as one
Markdown table with a column per trace.

    python3 scripts/trace_summary.py demo_low.json demo_high.json ...

A pass that ran in fewer frames than the others (the sky LUT and IBL, which run only when the
sky changes) is marked with the number of frames it ran in. The `frame` row is the median of
each frame's summed GPU time.
"""

import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def summarize(path):
    events = json.loads(Path(path).read_text())["traceEvents"]
    gpu = defaultdict(list)
    per_frame = defaultdict(float)
    order = []
    for e in events:
        if e.get("cat") != "pass" or "gpu_ms" not in e.get("args", {}):
            continue
        name, ms = e["name"], e["args"]["gpu_ms"]
        if name not in gpu:
            order.append(name)
        gpu[name].append(ms)
        per_frame[e["args"]["frame"]] += ms
    frames = len(per_frame)
    rows = {}
    for name in order:
        values = gpu[name]
        cell = f"{statistics.median(values):.3f}"
        if len(values) < frames // 2:
            cell += f" ({len(values)} frames)"
        rows[name] = cell
    rows["frame"] = f"{statistics.median(per_frame.values()):.3f}" if per_frame else "-"
    return rows, order


def main(paths):
    if not paths:
        sys.exit(__doc__)
    summaries = [summarize(p) for p in paths]
    names = []
    for _, order in summaries:
        names += [n for n in order if n not in names]
    names.append("frame")
    print("| pass | " + " | ".join(Path(p).stem for p in paths) + " |")
    print("|---|" + "---:|" * len(paths))
    for name in names:
        print(f"| `{name}` | " + " | ".join(rows.get(name, "-") for rows, _ in summaries) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
