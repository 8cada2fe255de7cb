"""The campaign in bricks on a real Dask cluster (issue 28): a dask-scheduler
and two dask-worker processes on 127.0.0.1, the bunny and a scanned torus in
bricks against the one-process pipeline, a worker killed in the middle of a
brick, and a brick that fails on a damaged scan."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import distributed
import numpy as np
import pytest

import holefill
import holefill_distributed

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.environ.get("HOLEFILL_DATA_DIR", os.path.join(HERE, "..", "..", "data"))
BUNNY_CONF = os.path.join(DATA, "bunny", "scans", "bun.conf")
HOLEFILL = os.environ.get("HOLEFILL_BIN", os.path.join(HERE, "..", "..", "build", "holefill"))
BIN = os.path.dirname(sys.executable)
# Every wait of these tests is bounded.
START_TIMEOUT_S = 60
RUN_TIMEOUT_S = 300


class Cluster:
    """A dask-scheduler and `workers` dask-worker processes (no nanny: a
    killed worker stays dead) on 127.0.0.1, each worker one thread."""

    def __init__(self, folder, workers=2):
        self.folder = folder
        self.scheduler_file = os.path.join(folder, "scheduler.json")
        self.processes = []
        env = dict(os.environ)
        self.processes.append(
            subprocess.Popen(
                [os.path.join(BIN, "dask-scheduler"), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                 "--scheduler-file", self.scheduler_file],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + START_TIMEOUT_S
        while not os.path.exists(self.scheduler_file):
            if time.monotonic() > deadline:
                self.close()
                raise RuntimeError("dask-scheduler did not start")
            time.sleep(0.1)
        self.workers = []
        for _ in range(workers):
            self.workers.append(
                subprocess.Popen(
                    [os.path.join(BIN, "dask-worker"), "--scheduler-file", self.scheduler_file, "--host", "127.0.0.1",
                     "--nthreads", "1", "--nworkers", "1", "--no-nanny", "--no-dashboard", "--death-timeout", "60"],
                    env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        self.processes += self.workers
        self.client = distributed.Client(scheduler_file=self.scheduler_file, timeout="30s")
        try:
            self.client.wait_for_workers(workers, timeout=START_TIMEOUT_S)
        except BaseException:
            self.close()
            raise
        self.address = self.client.scheduler.address

    def close(self):
        if getattr(self, "client", None) is not None:
            self.client.close()
        for p in reversed(self.processes):
            if p.poll() is None:
                p.terminate()
        for p in self.processes:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(str(tmp_path))
    yield c
    c.close()


def same_mesh(a, b):
    return np.array_equal(a["vertices"], b["vertices"]) and np.array_equal(a["faces"], b["faces"])


def run(args, **kwargs):
    return subprocess.run([HOLEFILL] + args, capture_output=True, text=True, timeout=RUN_TIMEOUT_S, **kwargs)


def test_bunny_in_bricks_on_two_workers_is_the_one_process_mesh(cluster, tmp_path):
    out = str(tmp_path / "bunny.ply")
    bricked = holefill_distributed.reconstruct(BUNNY_CONF, out, bricks=4, scheduler=cluster.address, voxel_size=0.001)
    whole = holefill.reconstruct(BUNNY_CONF, voxel_size=0.001)
    assert same_mesh(bricked, whole)
    assert bricked["report"]["genus"] == 0 and bricked["report"]["closed"]
    assert len(bricked["bricks"]) == 4
    assert len({b["worker"] for b in bricked["bricks"]}) == 2, "both workers merged bricks"
    vertices, faces = holefill.read_mesh(out)
    assert np.array_equal(faces, whole["faces"])


def test_a_scanned_torus_in_bricks_from_the_command_line_is_the_one_process_file(cluster, tmp_path):
    # A torus meshed, scanned from 10 views (misaligned), reconstructed both ways.
    assert run(["synth", "torus", "-o", str(tmp_path / "torus.hfv"), "--scale", "0.04", "--voxel", "0.0006"]).returncode == 0
    assert run(["extract", str(tmp_path / "torus.hfv"), "-o", str(tmp_path / "torus.ply")]).returncode == 0
    scans = tmp_path / "scans"
    r = run(["scan-sim", str(tmp_path / "torus.ply"), "--views", "10", "-o", str(scans), "--misalign", "0.3mm"])
    assert r.returncode == 0, r.stderr
    conf = str(scans / "scans.conf")
    one = run(["reconstruct", conf, "-o", str(tmp_path / "one.ply"), "--voxel", "1mm", "-q"])
    assert one.returncode == 0, one.stderr
    work = tmp_path / "work"
    bricked = run(["reconstruct", conf, "-o", str(tmp_path / "bricks.ply"), "--voxel", "1mm", "--bricks", "6",
                   "--scheduler", cluster.address, "--work-dir", str(work)])
    assert bricked.returncode == 0, bricked.stderr
    with open(tmp_path / "one.ply", "rb") as a, open(tmp_path / "bricks.ply", "rb") as b:
        assert a.read() == b.read()
    assert "Genus                    1" in bricked.stdout
    assert "bricks: 6 on 2 workers" in bricked.stdout
    assert os.listdir(work) == [], "the bricks' folder is removed"


def test_a_worker_killed_in_the_middle_of_a_brick_changes_nothing(cluster, tmp_path):
    whole = holefill.reconstruct(BUNNY_CONF, voxel_size=0.0007)
    watcher = distributed.Client(cluster.address, timeout="30s")
    pids = watcher.run(os.getpid)  # worker address -> its process
    killed = {}

    def kill_a_worker_mid_brick():
        deadline = time.monotonic() + RUN_TIMEOUT_S
        while time.monotonic() < deadline and not killed:
            for address, keys in watcher.processing().items():
                if any("holefill-brick" in str(k) for k in keys):
                    os.kill(pids[address], signal.SIGKILL)
                    killed["address"], killed["keys"] = address, list(keys)
                    return
            time.sleep(0.02)

    thread = threading.Thread(target=kill_a_worker_mid_brick)
    thread.start()
    try:
        bricked = holefill_distributed.reconstruct(BUNNY_CONF, None, bricks=6, scheduler=cluster.address,
                                                   voxel_size=0.0007)
    finally:
        thread.join(timeout=RUN_TIMEOUT_S)
        watcher.close()
    assert killed, "no worker was seen merging a brick"
    assert sum(p.poll() is not None for p in cluster.workers) == 1, "one worker is dead"
    assert len(bricked["bricks"]) == 6
    assert same_mesh(bricked, whole)


def test_a_brick_that_fails_on_a_damaged_scan_stops_the_run_naming_brick_and_scan(cluster, tmp_path):
    scans = tmp_path / "bunny"
    shutil.copytree(os.path.dirname(BUNNY_CONF), scans)
    conf = str(scans / "bun.conf")
    damaged = scans / "bun045.ply"

    def damage_then_run(plan, outputs):
        # The scan changes after the plan was made (a worker's copy, say).
        with open(damaged, "r+b") as f:
            f.truncate(200)
        holefill_distributed.run_bricks(plan, outputs, cluster.client)

    work = tmp_path / "work"
    work.mkdir()
    with pytest.raises(holefill.InputError) as error:
        holefill.reconstruct_in_bricks(conf, damage_then_run, bricks=3, work_dir=str(work), voxel_size=0.001)
    message = str(error.value)
    assert "brick " in message and " of 3" in message, message
    assert "bun.conf:" in message and "bun045.ply" in message, message
    assert not any(name.endswith(".ply") for name in os.listdir(tmp_path))


def test_bad_input_in_bricks_exits_2_and_leaves_nothing(tmp_path):
    scans = tmp_path / "bunny"
    shutil.copytree(os.path.dirname(BUNNY_CONF), scans)
    with open(scans / "bun000.ply", "r+b") as f:
        f.truncate(300)
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    out = tmp_path / "out" / "mesh.ply"
    r = run(["reconstruct", str(scans / "bun.conf"), "-o", str(out), "--voxel", "2mm", "--bricks", "2", "--workers",
             "1"], env=dict(os.environ, TMPDIR=str(temporary)))
    assert r.returncode == 2, r.stderr
    assert "bun000.ply" in r.stderr
    assert not out.exists()
    assert os.listdir(temporary) == []


def test_bricks_options_without_bricks_are_a_usage_error(tmp_path):
    r = run(["reconstruct", BUNNY_CONF, "-o", str(tmp_path / "m.ply"), "--scheduler", "tcp://127.0.0.1:1"])
    assert r.returncode == 1 and "--bricks" in r.stderr, r.stderr
    assert not (tmp_path / "m.ply").exists()
