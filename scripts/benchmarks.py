#!/usr/bin/env python3
"""Writes docs/benchmarks.md: holefill's default `reconstruct` against VRIP
0.31 on every model, the stages of each run against the speed goals, and how
time and memory grow as the voxel halves.

VRIP's figures (wall seconds and peak memory of `vripnew -carve_conservative`
then `vripsurf -fill_holes`, one thread, 2 cores) are those measured on this
kind of machine and recorded in the project's issues; VRIP is not available
here to rerun. Every holefill figure is measured by this script, each run
its own process; CPU/wall is the run's user + system time over its wall
time (2.0 = both cores busy throughout).

The statue is a case of our own making, as statues scanned on a turntable
are: the zippered bunny closed by `fill-fan`, scanned by `scan-sim` from 15
views on a ring 20 degrees up at 0.3 mm spacing, standing on a table (its
base unseen), with two dark regions that return no data (the top of its
head and one flank), and 0.03 mm of range noise: large unseen regions,
where the cut and the caps dominate.

With --baseline OLD_BINARY, the same runs of another build side by side
(old -> new).

Usage: scripts/benchmarks.py [--runs 2] [--binary build/holefill]
                             [--baseline OLD/holefill] [--no-fine] [-o docs/benchmarks.md]
"""
import argparse
import datetime
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUNNY = os.path.join(ROOT, "data", "bunny", "scans", "bun.conf")
DRAGON = os.path.join(ROOT, "..", "shared", "data", "stanford", "dragon_stand", "dragonStandRight.conf")
# VRIP 0.31 on this kind of machine: (wall seconds, peak MB), None where not measured.
VRIP = {"bunny 0.5 mm": (7.3, 434), "bunny 0.25 mm": (27.7, 1809), "bunny 0.125 mm": (183, 7215),
        "dragon 0.35 mm": (35.0, 2415), "statue 0.35 mm": (None, None)}
STAGES = ["load", "align", "merge", "ops", "fill", "handles", "extract", "caps", "report", "write"]
GOALS = "merge >= 150 M voxels/s, cut >= 60 M UNSEEN voxels/s, caps >= 1 M cap vertices/s, handles and report < 5 % each"


def run(binary, conf, voxel, threads):
    """One reconstruct in its own process: its --json, with CPU seconds."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [binary, "-q", "reconstruct", conf, "--voxel", voxel, "-o", os.path.join(tmp, "m.ply"), "--json",
               "--threads", str(threads)]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.monotonic()
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        wall = time.monotonic() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    j = json.loads(out)
    j["process_wall"] = wall
    j["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return j


def best(binary, conf, voxel, runs, threads):
    return min((run(binary, conf, voxel, threads) for _ in range(runs)), key=lambda j: j["process_wall"])


def make_statue(binary, folder):
    closed = os.path.join(folder, "closed.ply")
    subprocess.run([binary, "-q", "fill-fan", os.path.join(ROOT, "data/bunny/reconstruction/bun_zipper.ply"), "-o",
                    closed], check=True, capture_output=True)
    scans = os.path.join(folder, "statue")
    subprocess.run([binary, "-q", "scan-sim", closed, "-o", scans, "--views", "15", "--layout", "turntable",
                    "--elevation", "20", "--turntable", "0", "--spacing", "0.3mm", "--noise", "0.03mm",
                    "--no-data-cap", "0,1,0,25", "--no-data-cap", "1,0,0,20"], check=True, capture_output=True)
    return os.path.join(scans, "scans.conf")


def mb(x):
    return f"{x:.0f}"


def add_run_arguments(p, runs):
    """The options both benchmark scripts take: runs per case, the build, a baseline build, threads."""
    p.add_argument("--runs", type=int, default=runs)
    p.add_argument("--binary", default=os.path.join(ROOT, "build", "holefill"))
    p.add_argument("--baseline")
    p.add_argument("--threads", type=int, default=0)


def main():
    p = argparse.ArgumentParser()
    add_run_arguments(p, runs=2)
    p.add_argument("--no-fine", action="store_true", help="leave out the bunny at 0.125 mm (2 minutes, 3 GB)")
    p.add_argument("-o", "--output", default=os.path.join(ROOT, "docs", "benchmarks.md"))
    a = p.parse_args()

    tmp = tempfile.TemporaryDirectory()
    statue = make_statue(a.binary, tmp.name)
    cases = [("bunny 0.5 mm", BUNNY, "0.5mm"), ("bunny 0.25 mm", BUNNY, "0.25mm")]
    if not a.no_fine:
        cases.append(("bunny 0.125 mm", BUNNY, "0.125mm"))
    if os.path.exists(DRAGON):
        cases.append(("dragon 0.35 mm", DRAGON, "0.35mm"))
    cases.append(("statue 0.35 mm", statue, "0.35mm"))

    results = {}
    for name, conf, voxel in cases:
        runs = 1 if "0.125" in name else a.runs
        print(f"benchmarks: {name} ...", file=sys.stderr)
        new = best(a.binary, conf, voxel, runs, a.threads)
        old = best(a.baseline, conf, voxel, runs, a.threads) if a.baseline else None
        results[name] = (new, old)

    version = subprocess.run([a.binary, "--version"], capture_output=True, text=True).stdout.strip()
    lines = [
        "# Benchmarks",
        "",
        f"Written by `scripts/benchmarks.py` on {datetime.date.today().isoformat()}, {os.cpu_count()} cores, "
        f"{version}; best of {a.runs} runs (one at 0.125 mm), each its own process, default `reconstruct` "
        "(alignment, merge, `dilate:1,erode:1`, cut, handle stage, extraction, caps, report).",
        "VRIP's figures are VRIP 0.31's on this kind of machine, as recorded in the project's issues "
        "(`vripnew -carve_conservative` then `vripsurf -fill_holes`); VRIP is not available here to rerun.",
        "The statue is a case made with `scan-sim` (a closed bunny on a turntable, 15 views, its base and two dark "
        "regions unseen; the script's docstring gives the scan); VRIP was not run on it.",
        "",
    ]
    if a.baseline:
        old_version = subprocess.run([a.baseline, "--version"], capture_output=True, text=True).stdout.strip()
        lines.append(f"With a baseline: old → new, old = {old_version}.")
        lines.append("")

    def pair(new, old, fmt):
        return f"{fmt(old)} → {fmt(new)}" if old is not None else fmt(new)

    lines += ["## Against VRIP", "",
              "| model | VRIP s | holefill s | ratio | VRIP peak MB | holefill peak MB | memory ratio | CPU/wall | genus | pieces |",
              "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|"]
    for name, (new, old) in results.items():
        vs, vm = VRIP.get(name, (None, None))
        wall = new["process_wall"]
        ratio = f"{vs / wall:.1f}×" if vs else "–"
        mratio = f"{new['peak_rss_mb'] / vm:.2f}" if vm else "–"
        lines.append(
            f"| {name} | {vs or '–'} | {pair(wall, old and old['process_wall'], lambda x: f'{x:.2f}')} | {ratio} | "
            f"{vm or '–'} | {pair(new['peak_rss_mb'], old and old['peak_rss_mb'], mb)} | {mratio} | "
            f"{new['cpu'] / wall:.2f} | {new['topology']['genus']} | {new['topology']['components']} |")

    lines += ["", "## Stages", "", f"Seconds per stage (share of the run). Goals: {GOALS}.", "",
              "| model | " + " | ".join(STAGES) + " |", "|---|" + "--:|" * len(STAGES)]
    for name, (new, old) in results.items():
        s = new["seconds"]
        total = sum(s.get(t, 0) for t in STAGES) or 1

        def cell(t):
            if old is not None:
                return f"{old['seconds'].get(t, 0):.2f} → {s.get(t, 0):.2f}"
            return f"{s.get(t, 0):.2f} ({100 * s.get(t, 0) / total:.0f} %)"

        lines.append(f"| {name} | " + " | ".join(cell(t) for t in STAGES) + " |")

    lines += ["", "Throughput of the stages with goals:", "",
              "| model | merge M voxels/s | cut M UNSEEN voxels/s | caps M cap vertices/s | handles share | report share |",
              "|---|--:|--:|--:|--:|--:|"]
    for name, (new, _) in results.items():
        s = new["seconds"]
        m = new["merged"]
        voxels = m["empty"] + m["unseen"] + m["seen"]
        unseen = new.get("cut", {}).get("unseen", 0) if new.get("cut") else 0
        caps = new.get("caps", {}).get("cap_vertices", 0) if new.get("caps") else 0
        total = sum(s.get(t, 0) for t in STAGES) or 1
        lines.append(f"| {name} | {voxels / s['merge'] / 1e6:.0f} | {unseen / max(s['fill'], 1e-9) / 1e6:.1f} | "
                     f"{caps / max(s['caps'], 1e-9) / 1e6:.3f} | {100 * s['handles'] / total:.0f} % | "
                     f"{100 * s['report'] / total:.0f} % |")

    bunny = [n for n in ("bunny 0.5 mm", "bunny 0.25 mm", "bunny 0.125 mm") if n in results]
    if len(bunny) > 1:
        lines += ["", "## As the voxel halves", "",
                  "Goal: at most ×4 in time and in memory per halving (the surface's growth).", "",
                  "| from → to | holefill time | holefill memory | VRIP time | VRIP memory |", "|---|--:|--:|--:|--:|"]
        for a_name, b_name in zip(bunny, bunny[1:]):
            na, nb = results[a_name][0], results[b_name][0]
            va, vb = VRIP[a_name], VRIP[b_name]
            lines.append(f"| {a_name} → {b_name} | ×{nb['process_wall'] / na['process_wall']:.1f} | "
                         f"×{nb['peak_rss_mb'] / na['peak_rss_mb']:.1f} | ×{vb[0] / va[0]:.1f} | ×{vb[1] / va[1]:.1f} |")
    lines.append("")
    text = "\n".join(lines)
    tmp_out = a.output + ".tmp"
    with open(tmp_out, "w") as f:
        f.write(text)
    os.replace(tmp_out, a.output)
    print(text)


if __name__ == "__main__":
    main()
