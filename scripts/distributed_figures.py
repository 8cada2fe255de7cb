#!/usr/bin/python3
"""Rewrites the figures of docs/distributed.md (between its "figures" markers):
the bunny reconstructed in one process and in bricks on a local Dask cluster
of 1 and 2 workers, each worker's and the coordinator's peak memory, the
600 MB campaign, and what the measured costs predict for N machines.

    scripts/distributed_figures.py [--holefill build/holefill] [--voxel 0.2mm] [--bricks 8]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONF = os.path.join(ROOT, "data", "bunny", "scans", "bun.conf")
DOC = os.path.join(ROOT, "docs", "distributed.md")
BEGIN, END = "<!-- figures: scripts/distributed_figures.py -->", "<!-- end of figures -->"


def reconstruct(holefill, out, args):
    """One run: (wall seconds, its --json record or None, exit status, stderr's last line)."""
    start = time.monotonic()
    r = subprocess.run([holefill, "reconstruct", CONF, "-o", out, "--json", "-q"] + args, capture_output=True,
                       text=True)
    wall = time.monotonic() - start
    record = json.loads(r.stdout) if r.returncode == 0 else None
    last = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
    return wall, record, r.returncode, last


def brick_peaks(voxel_m, counts):
    """Per brick count: the bricks' estimates (MB: min, mean, max) and, for
    the middle brick merged alone in a fresh process, its seconds and peak
    memory (MB, /usr/bin/time's maximum resident set)."""
    sys.path.insert(0, os.path.join(ROOT, "build", "python"))
    import holefill

    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "build", "python"))
    rows = []
    for count in counts:
        with tempfile.TemporaryDirectory() as work:
            found = {}

            def run(plan, outputs):
                with open(plan) as f:
                    estimates = [b["memory_bytes"] / 1e6 for b in json.load(f)["bricks"]]
                i = len(outputs) // 2
                code = (f"import holefill, time; t = time.monotonic(); holefill.merge_brick({plan!r}, {i}, "
                        f"{outputs[i]!r}); print(time.monotonic() - t)")
                r = subprocess.run(["/usr/bin/time", "-f", "%M", sys.executable, "-c", code], capture_output=True,
                                   text=True, env=env, check=True)
                found.update(estimates=estimates, seconds=float(r.stdout.split()[-1]),
                             peak=int(r.stderr.split()[-1]) / 1024)
                raise StopIteration  # the rest of the run is not needed

            try:
                holefill.reconstruct_in_bricks(CONF, run, bricks=count, work_dir=work, threads_per_brick=1,
                                               voxel_size=voxel_m)
            except StopIteration:
                pass
            e = found["estimates"]
            rows.append((count, min(e), sum(e) / len(e), max(e), found["seconds"], found["peak"]))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--holefill", default=os.path.join(ROOT, "build", "holefill"))
    parser.add_argument("--voxel", default="0.2mm")
    parser.add_argument("--bricks", type=int, default=8)
    parser.add_argument("--limit", default="600MB", help="the --max-memory the campaign does not fit")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        one_mesh, rows = os.path.join(tmp, "one.ply"), []
        wall, one, status, _ = reconstruct(args.holefill, one_mesh, ["--voxel", args.voxel])
        assert status == 0, "the one-process run failed"
        rows.append(("one process (2 threads)", wall, one, None))
        bricked = {}
        for workers in (1, 2):
            mesh = os.path.join(tmp, f"bricks{workers}.ply")
            wall, record, status, last = reconstruct(
                args.holefill, mesh, ["--voxel", args.voxel, "--bricks", str(args.bricks), "--workers", str(workers)])
            assert status == 0, last
            with open(one_mesh, "rb") as a, open(mesh, "rb") as b:
                same = a.read() == b.read()
            bricked[workers] = record
            rows.append((f"{args.bricks} bricks, {workers} worker{'s' if workers > 1 else ''}", wall, record, same))
        limited = []
        for label, extra in (("one process", []), (f"{args.bricks} bricks", ["--bricks", str(args.bricks)])):
            _, _, status, last = reconstruct(args.holefill, os.path.join(tmp, "limited.ply"),
                                             ["--voxel", args.voxel, "--max-memory", args.limit] + extra)
            limited.append((label, status, last))

    voxel_m = float(args.voxel[:-2]) / 1000 if args.voxel.endswith("mm") else float(args.voxel)
    per_brick = brick_peaks(voxel_m, (1, 8, 27, 64))

    lines = [BEGIN, "",
             f"The bundled bunny at {args.voxel} ({one['merged']['seen'] + one['merged']['empty'] + one['merged']['unseen']:,} "
             f"voxels), default options, on this 2-core machine, measured by `scripts/distributed_figures.py` "
             f"({time.strftime('%Y-%m-%d')}). A local cluster's workers are processes of this machine; "
             "\"peak\" is the resident set's maximum.", "",
             "| run | wall s | merge s (plan + bricks + assembly) | stages after the merge s | coordinator peak MB | "
             "peak per worker MB | mesh = one process's |",
             "|---|--:|--:|--:|--:|--:|---|"]
    for label, wall, r, same in rows:
        t = r["seconds"]
        stages = t["ops"] + t["fill"] + t["handles"] + t["extract"] + t["caps"] + t["report"]
        if "bricks" in r:
            b = r["bricks"]["seconds"]
            merge = f"{t['merge']:.2f} ({b['plan']:.2f} + {b['run']:.2f} + {b['assemble']:.2f})"
            peaks = ", ".join(f"{v:.0f}" for v in r["bricks"]["worker_peak_mb"].values())
        else:
            merge, peaks = f"{t['merge']:.2f}", "–"
        lines.append(f"| {label} | {wall:.2f} | {merge} | {stages:.2f} | {r['peak_rss_mb']:.0f} | {peaks} | "
                     f"{'–' if same is None else ('byte for byte' if same else 'NO')} |")
    lines += ["", f"With `--max-memory {args.limit}`:", ""]
    for label, status, last in limited:
        lines.append(f"- {label}: exit {status}, `{last}`")

    lines += ["", "One brick's merge alone, as a worker runs it (one thread, its scans read, the windows of their "
              "images that its box maps to rendered, its volume written): the middle brick of each split, in a fresh "
              "process, with the plan's estimates of every brick:", "",
              "| bricks | estimate MB (min / mean / max) | the middle brick's seconds | its peak MB |",
              "|--:|--:|--:|--:|"]
    for count, lo, mean, hi, seconds, peak in per_brick:
        lines.append(f"| {count} | {lo:.0f} / {mean:.0f} / {hi:.0f} | {seconds:.2f} | {peak:.0f} |")
    lines += ["", "The floor is the interpreter and the brick's scans, which every brick reads whole."]

    # The prediction: the serial part (everything but running the bricks)
    # stays; the bricks' seconds divide among N machines of one worker each.
    r = bricked[1]
    b = r["bricks"]
    work = sum(b["brick_seconds"])
    serial = r["seconds"]["total"] - b["seconds"]["run"]
    overhead = b["seconds"]["run"] - work  # starting the cluster, scheduling, files
    lines += ["", "What the 1-worker run's costs predict for N machines of one worker each (the bricks' "
              f"{work:.2f} s of merging divided among them, the serial {serial:.2f} s of loading, aligning, planning, "
              "assembling and the stages after the merge unchanged, and the "
              f"{overhead:.2f} s of starting the cluster and moving files once), as "
              "T(N) = serial + overhead + bricks / N:", "",
              "| machines | predicted wall s | speed-up over one worker |", "|--:|--:|--:|"]
    t1 = serial + overhead + work
    for n in (1, 2, 4, 8, 16):
        tn = serial + overhead + work / n
        lines.append(f"| {n} | {tn:.2f} | {t1 / tn:.2f}× |")
    lines += ["", f"The limit is {t1 / (serial + overhead):.2f}×, set by the serial part: the stages after the merge "
              "run in one process today.", "", END]

    with open(DOC) as f:
        text = f.read()
    if BEGIN not in text:
        sys.exit(f"{DOC}: no figures marker")
    text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), "\n".join(lines), text, flags=re.S)
    with open(DOC + ".tmp", "w") as f:
        f.write(text)
    os.replace(DOC + ".tmp", DOC)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
