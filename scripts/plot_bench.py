#!/usr/bin/env python3
"""Plots CPU frame time (sync + flush + encode) against object count for the GPU-driven path
and the CPU-driven baseline, from `editor bench --json` files.

Usage: python3 scripts/plot_bench.py OUT.png BENCH.json [BENCH.json ...]   (needs matplotlib)
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> int:
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, files = sys.argv[1], sys.argv[2:]
    cases = [c for f in files for c in json.load(open(f))]
    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    device = cases[0]["device"] if cases else ""
    for path, label, style in [("gpu", "GPU-driven", "o-"), ("cpu", "CPU-driven baseline", "s--")]:
        for moving in sorted({c["moving"] for c in cases}):
            points = sorted((c["objects"], c["cpu"]["median_ms"]) for c in cases if c["path"] == path and c["moving"] == moving)
            if points:
                xs, ys = zip(*points)
                ax.plot(xs, ys, style, label=f"{label}, {moving} moving")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("objects")
    ax.set_ylabel("CPU ms per frame (sync + flush + encode, median)")
    ax.set_title(f"CPU frame time against scene size\n{device}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
