#!/usr/bin/env python3
"""Per-stage timings of holefill's default `reconstruct`, best of N runs, as
a Markdown table against VRIP 0.31's wall time on the same scans (measured
on this kind of machine, 2 cores: `vripnew -carve_conservative` +
`vripsurf -fill_holes`; VRIP is not available here to rerun). With
--baseline OLD_BINARY, the same runs of another build (e.g. the previous
commit's, built in a worktree) side by side: seconds old -> new per stage.

With --scale VOXEL [VOXEL ...], also the synthetic scale case at those voxel
sizes: the zippered bunny closed by `fill-fan`, scanned by `scan-sim` from
16 views at 0.125 mm (13.5 M points, 230 MB of scans in a temporary folder).

Usage: scripts/bench_stages.py [--runs 3] [--binary build/holefill]
                                [--baseline OLD/holefill] [--threads N]
                                [--scale 0.25mm 0.17mm]
"""
import argparse
import os
import subprocess
import sys
import tempfile

from benchmarks import BUNNY, DRAGON, VRIP, add_run_arguments, best  # one reconstruct a process, best of N; VRIP's figures

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# (name, conf, voxel, VRIP's wall seconds)
CASES = [(name, conf, voxel, VRIP[name][0])
         for name, conf, voxel in (("bunny 0.5 mm", BUNNY, "0.5mm"), ("bunny 0.25 mm", BUNNY, "0.25mm"),
                                   ("dragon 0.35 mm", DRAGON, "0.35mm"))]
STAGES = ["load", "merge", "stats", "ops", "fill", "handles", "extract", "caps", "report", "write"]


def main():
    p = argparse.ArgumentParser()
    add_run_arguments(p, runs=3)
    p.add_argument("--scale", nargs="*", default=[], metavar="VOXEL")
    a = p.parse_args()
    cases = list(CASES)
    scale_dir = tempfile.TemporaryDirectory() if a.scale else None
    if scale_dir:
        closed = os.path.join(scale_dir.name, "closed.ply")
        subprocess.run([a.binary, "-q", "fill-fan", os.path.join(ROOT, "data/bunny/reconstruction/bun_zipper.ply"),
                        "-o", closed], check=True, capture_output=True)
        subprocess.run([a.binary, "-q", "scan-sim", closed, "--views", "16", "--spacing", "0.125mm", "-o",
                        os.path.join(scale_dir.name, "scans")], check=True, capture_output=True)
        for voxel in a.scale:
            cases.append((f"synthetic {voxel}", os.path.join(scale_dir.name, "scans", "scans.conf"), voxel, None))
    print(f"Best of {a.runs} runs, {os.cpu_count()} cores; seconds.\n")
    head = "| model | VRIP | holefill | ratio | " + " | ".join(STAGES) + " | peak MB | genus | pieces |"
    print(head)
    print("|---|" + "--:|" * (head.count("|") - 2))
    for name, conf, voxel, vrip in cases:
        if not os.path.exists(conf):
            print(f"| {name} | {vrip} | (scans not found) |", file=sys.stdout)
            continue
        new = best(a.binary, conf, voxel, a.runs, a.threads)
        old = best(a.baseline, conf, voxel, a.runs, a.threads) if a.baseline else None
        s = new["seconds"]

        def cell(stage):
            if old is None:
                return f"{s.get(stage, 0):.2f}"
            return f"{old['seconds'].get(stage, 0):.2f} → {s.get(stage, 0):.2f}"

        wall = s["wall"]
        total = f"{old['seconds']['wall']:.2f} → {wall:.2f}" if old else f"{wall:.2f}"
        ratio = f"{vrip / wall:.1f}×" if vrip else "–"
        print(f"| {name} | {vrip or '–'} | {total} | {ratio} | " + " | ".join(cell(t) for t in STAGES) +
              f" | {new['peak_rss_mb']:.0f} | {new['topology']['genus']} | {new['topology']['components']} |")


if __name__ == "__main__":
    main()
