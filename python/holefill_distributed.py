"""holefill on Dask distributed: a campaign's merge in bricks, each brick a
task on a worker (docs/distributed.md).

    import holefill_distributed
    r = holefill_distributed.reconstruct("scans.conf", "mesh.ply", bricks=8,
                                         scheduler="tcp://127.0.0.1:8786")

reconstruct() takes holefill.reconstruct's options and gives its dict (the
same mesh), with "bricks": what each brick took, and where. Each brick runs
holefill.merge_brick on a worker, which releases the GIL; the bricks' volumes
go through files in the work folder (which every worker must see at the same
path), never through this process. Without a scheduler the bricks run on a
local cluster of one worker process per core, on 127.0.0.1.

A worker that dies in the middle of a brick: Dask runs the brick again on
another worker, and the brick writes the same bytes (its file is written to
a temporary and renamed). A brick that fails on bad input stops the run
with the brick and the scan named, and nothing is written where the outputs
go.

`python3 -m holefill_distributed run-bricks JOB.json` is what `holefill
reconstruct --bricks` runs: JOB.json names the plan and the bricks' files;
it prints "bricks DONE TOTAL" on stdout as bricks finish and writes
JOB.result.json (each brick's figures, or the error that stopped the run).
"""

import argparse
import json
import logging
import os
import shutil
import sys
import tempfile
import time
import uuid

import holefill

__all__ = ["reconstruct", "run_bricks", "local_client"]


def _merge_brick(plan, index, output):
    """One brick, on a worker: the figures holefill.merge_brick returns,
    with the worker's name."""
    result = holefill.merge_brick(plan, index, output)
    try:
        from distributed import get_worker

        result["worker"] = get_worker().address
    except (ImportError, ValueError):
        result["worker"] = "local"
    return result


def local_client(workers=None):
    """A Dask client on a local cluster of `workers` worker processes (None:
    one per core), one thread each, on 127.0.0.1 only, with no dashboard."""
    from distributed import Client, LocalCluster

    workers = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    return Client(cluster)


def _progress_printer(stream):
    """Prints "bricks DONE/TOTAL, ETA N s" in place on a terminal."""
    if stream is None or not stream.isatty():
        return None
    start = time.monotonic()

    def show(done, total):
        elapsed = time.monotonic() - start
        eta = f", ETA {elapsed * (total - done) / done:.0f} s" if 0 < done < total else ""
        end = "\n" if done == total else ""
        stream.write(f"\rbricks {done}/{total}{eta}\x1b[K{end}")
        stream.flush()

    return show


def run_bricks(plan, outputs, client, progress=None):
    """Merges brick i of `plan` (a plan.json) into outputs[i] on the client's
    workers; returns each brick's figures, in order. progress(done, total) is
    called as bricks finish. The first brick to fail stops the run: the
    others are cancelled and its error is raised."""
    from distributed import as_completed

    run = uuid.uuid4().hex[:8]
    futures = [
        client.submit(_merge_brick, plan, i, out, key=f"holefill-brick-{i + 1}-{run}", pure=False)
        for i, out in enumerate(outputs)
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    results = [None] * len(futures)
    done = 0
    try:
        for future in as_completed(futures):
            results[index[future.key]] = future.result()
            done += 1
            if progress:
                progress(done, len(futures))
    except BaseException:
        client.cancel(futures)
        raise
    return results


def reconstruct(conf, output=None, bricks=None, scheduler=None, workers=None, work_dir=None, quiet=False, **options):
    """holefill.reconstruct with the merge in `bricks` bricks (None: one per
    worker) on Dask: on the scheduler at `scheduler` ("tcp://HOST:PORT"), or
    on a local cluster of `workers` processes. `options` are
    holefill.reconstruct's (voxel_size, fill, recipe, ..., max_memory, which
    then bounds each worker's share). Writes the mesh to `output` if given
    (atomically). work_dir: a folder every worker sees at the same path; a
    fresh folder in it (default: in the system's temporary folder) holds the
    plan and the bricks' volumes and is removed afterwards."""
    client = holefill_client = None
    work_dir = tempfile.mkdtemp(prefix=".holefill-bricks-", dir=work_dir)
    try:
        if scheduler:
            from distributed import Client

            client = Client(scheduler, timeout="30s")
        else:
            client = holefill_client = local_client(workers)
        nworkers = max(1, len(client.scheduler_info()["workers"]))
        bricks = bricks or nworkers
        # On one machine the cores are shared among the workers; a remote
        # worker's brick takes its machine's cores.
        threads_per_brick = max(1, (os.cpu_count() or 1) // nworkers) if holefill_client else 0
        progress = None if quiet else _progress_printer(sys.stderr)
        figures = []

        def run(plan, outputs):
            figures.extend(run_bricks(plan, outputs, client, progress))

        result = holefill.reconstruct_in_bricks(
            conf, run, bricks=bricks, work_dir=work_dir, threads_per_brick=threads_per_brick, **options
        )
        result["bricks"] = figures
        if output:
            holefill.write_mesh(output, result["vertices"], result["faces"])
        return result
    finally:
        if client is not None:
            cluster = client.cluster if holefill_client else None
            client.close()
            if cluster is not None:
                cluster.close()
        shutil.rmtree(work_dir, ignore_errors=True)


def _error_record(error):
    """The kind of a holefill error, for the command line's exit status; a
    scheduler that cannot be reached is an I/O failure."""
    for kind in ("InputError", "IoError", "NumericError", "ResourceError"):
        if isinstance(error, getattr(holefill, kind)):
            return {"type": kind, "message": str(error)}
    if isinstance(error, (OSError, TimeoutError)):
        return {"type": "IoError", "message": f"Dask: {type(error).__name__}: {error}"}
    return {"type": type(error).__name__, "message": str(error)}


def _run_bricks_command(args):
    with open(args.job) as f:
        job = json.load(f)
    result_path = args.job[: -len(".json")] + ".result.json" if args.job.endswith(".json") else args.job + ".result"
    record = {}
    status = 0
    client = None
    try:
        if args.scheduler:
            from distributed import Client

            client = Client(args.scheduler, timeout="30s")
        else:
            client = local_client(args.workers or None)

        def progress(done, total):
            print(f"bricks {done} {total}", flush=True)

        record["bricks"] = run_bricks(job["plan"], job["outputs"], client, progress)
        workers = {}
        for b in record["bricks"]:
            workers[b["worker"]] = max(workers.get(b["worker"], 0.0), b["peak_rss_mb"])
        record["workers"] = workers
    except Exception as error:  # reported to the command line, which exits with its status
        record["error"] = _error_record(error)
        status = 2
    finally:
        if client is not None:
            cluster = None if args.scheduler else client.cluster
            client.close()
            if cluster is not None:
                cluster.close()
    tmp = result_path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(record, f)
    os.replace(tmp, result_path)
    return status


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m holefill_distributed")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run-bricks", help="merge a plan's bricks on Dask (what reconstruct --bricks runs)")
    run.add_argument("job", help="JSON naming the plan (\"plan\") and the bricks' files (\"outputs\")")
    run.add_argument("--scheduler", help="tcp://HOST:PORT of a running dask-scheduler (default: a local cluster)")
    run.add_argument("--workers", type=int, default=0, help="local cluster: worker processes (0 = one per core)")
    args = parser.parse_args(argv)
    return _run_bricks_command(args)


if __name__ == "__main__":
    sys.exit(main())
