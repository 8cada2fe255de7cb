"""One Volume from several threads, memory limits, and arguments checked in the user's words (issue 23)."""
import os
import struct
import subprocess
import sys
import threading
import zlib

import numpy as np
import pytest

import holefill

DATA = os.environ.get("HOLEFILL_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "data"))
BUNNY_CONF = os.path.join(DATA, "bunny", "scans", "bun.conf")

THREADS = 4


def ball_volume(n=48, radius=6.0):
    """A ball in an n^3 grid: UNSEEN inside, a SEEN shell with signed distances, EMPTY outside."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2
    d = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) - radius
    states = np.where(d > 2, 0, np.where(d < -2, 1, 2)).astype(np.uint8)
    distance = np.where(states == 2, d, 0).astype(np.float32)
    weight = np.where(states == 2, 1.0, 0).astype(np.float32)
    return holefill.volume_from_numpy(states, distance, weight, voxel_size=0.001)


def run_threads(work):
    """Runs work(i) on THREADS threads at once; re-raises the first exception any of them raised."""
    errors = []
    start = threading.Barrier(THREADS)

    def body(i):
        try:
            start.wait()
            work(i)
        except BaseException as e:  # noqa: BLE001 - handed to the main thread
            errors.append(e)

    threads = [threading.Thread(target=body, args=(i,)) for i in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]


@pytest.mark.parametrize("attempt", range(3))  # a race shows only in some interleavings
def test_one_volume_from_four_threads_gives_the_serial_result(tmp_path, attempt):
    # Every thread sweeps the same operator, so any interleaving of whole
    # calls gives the serial result; readers (extract, counts, to_numpy,
    # copy, write) run among them and must each see the volume between
    # two sweeps. Without the volume's lock this corrupted the heap.
    iterations = 10
    serial = ball_volume()
    serial_changed = []
    faces_between = {len(holefill.extract(serial)[1])}
    for _ in range(THREADS * iterations):
        serial_changed.append(holefill.apply(serial, "dilate-all", 1))
        faces_between.add(len(holefill.extract(serial)[1]))
    assert all(c > 0 for c in serial_changed)  # every sweep has work to do

    shared = ball_volume()
    changed = [[] for _ in range(THREADS)]
    faces_seen = [[] for _ in range(THREADS)]

    def sweeps(i):
        for k in range(iterations):
            changed[i].append(holefill.apply(shared, "dilate-all", 1))
            faces_seen[i].append(len(holefill.extract(shared)[1]))
            counts = shared.counts()
            assert counts["empty"] + counts["unseen"] + counts["seen"] == 48**3
            assert shared.to_numpy()["states"].shape == (48, 48, 48)
            assert shared.copy().dims == (48, 48, 48)
            shared.write(str(tmp_path / f"t{i}-{k}.hfv"))

    run_threads(sweeps)
    assert sorted(c for per in changed for c in per) == sorted(serial_changed)
    assert all(f in faces_between for per in faces_seen for f in per)
    assert np.array_equal(shared.to_numpy()["states"], serial.to_numpy()["states"])
    assert holefill.read_volume(str(tmp_path / "t0-0.hfv")).dims == (48, 48, 48)

    # fill is idempotent: the first call labels the grown shell outside, the
    # others find nothing to do, whichever thread comes first.
    before_fill = len(holefill.extract(serial)[1])
    serial_outside = holefill.fill(serial)
    assert serial_outside > 0 and holefill.fill(serial) == 0
    after_fill = len(holefill.extract(serial)[1])
    outside = [[] for _ in range(THREADS)]
    faces_seen = [[] for _ in range(THREADS)]

    def fills(i):
        for _ in range(3):
            outside[i].append(holefill.fill(shared))
            faces_seen[i].append(len(holefill.extract(shared)[1]))
            holefill.apply(shared.copy(), "erode", 1)

    run_threads(fills)
    assert sorted(o for per in outside for o in per) == [0] * (3 * THREADS - 1) + [serial_outside]
    assert all(f in (before_fill, after_fill) for per in faces_seen for f in per)
    expected, got = serial.to_numpy(), shared.to_numpy()
    for key in ("states", "distance", "weight", "normals"):
        assert np.array_equal(got[key], expected[key])


@pytest.mark.parametrize(
    "box",
    [(5, 2, 0, 9, 0, 9), (0, 9, 7, 3, 0, 9), (0, 9, 0, 9, 9, 0)],
)
def test_apply_refuses_a_reversed_box_as_the_command_line_does(box):
    vol = ball_volume(16, 3.0)
    before = vol.to_numpy()["states"]
    text = "(" + ", ".join(str(b) for b in box) + ")"
    with pytest.raises(ValueError, match=r"box: " + text.replace("(", r"\(").replace(")", r"\)") + " is not a box"):
        holefill.apply(vol, "dilate-all", 1, box=box)
    assert np.array_equal(vol.to_numpy()["states"], before)


def test_apply_refuses_a_box_beyond_the_volume():
    vol = ball_volume(16, 3.0)
    with pytest.raises(holefill.InputError, match=r"box: \(20, 30, 0, 9, 0, 9\) does not meet the volume \(dims 16x16x16\)"):
        holefill.apply(vol, "dilate-all", 1, box=(20, 30, 0, 9, 0, 9))
    # A box that reaches past the volume is clipped to it, as on the command line.
    assert holefill.apply(vol, "dilate-all", 1, box=(-5, 30, -5, 30, -5, 30)) > 0


@pytest.mark.parametrize("op,sweeps,most", [("diffuse", 0, 64), ("diffuse-normal", 65, 64), ("erode", 0, 65536),
                                            ("dilate", -3, 65536)])
def test_apply_names_the_sweeps_argument(op, sweeps, most):
    vol = ball_volume(16, 3.0)
    with pytest.raises(holefill.InputError, match=rf"^sweeps: {sweeps} not in \[1, {most}\]") as info:
        holefill.apply(vol, op, sweeps)
    assert "reach" not in str(info.value).split("(")[0]


def test_merge_and_reconstruct_take_the_command_lines_default_limit():
    # 0.01 mm voxels: far beyond any machine; refused at once by default,
    # before anything large is allocated, with the estimate and the argument.
    for call in (lambda: holefill.merge(BUNNY_CONF, voxel_size=0.00001),
                 lambda: holefill.reconstruct(BUNNY_CONF, voxel_size=0.00001)):
        with pytest.raises(holefill.ResourceError, match=r"needs about [0-9.]+ [kMGTPE]B .*\(max_memory\)") as info:
            call()
        assert isinstance(info.value, MemoryError)
        assert "max_memory_bytes" not in str(info.value)


def test_an_explicit_limit_is_obeyed_and_zero_means_none():
    with pytest.raises(holefill.ResourceError, match=r"limit of 1.0 kB \(max_memory\)"):
        holefill.merge(BUNNY_CONF, voxel_size=0.004, max_memory=1000)
    assert holefill.merge(BUNNY_CONF, voxel_size=0.004, max_memory=0).dims[0] > 0
    with pytest.raises(TypeError):
        holefill.merge(BUNNY_CONF, voxel_size=0.004, max_memory=-1)


def empty_hfv(path, dims, kind=0):
    """Writes an .hfv of `dims` voxels, all EMPTY (kind 0) or all UNSEEN (kind 1): one constant run a line
    (docs/hfv-format.md)."""
    nx, ny, nz = dims

    def leb128(value):
        out = bytearray()
        while True:
            byte, value = value & 0x7F, value >> 7
            out.append(byte | (0x80 if value else 0))
            if not value:
                return bytes(out)

    run = bytes([kind << 6 | (nx - 1)]) if nx <= 63 else bytes([kind << 6 | 63]) + leb128(nx - 64)
    line = leb128(len(run)) + run
    lines = line * (ny * nz)
    header = b"\x89HFV\r\n\x1a\n" + struct.pack("<II3id3dQ", 1, 3, nx, ny, nz, 0.001, 0, 0, 0, len(lines))
    body = header + lines
    with open(path, "wb") as f:
        f.write(body + struct.pack("<I", zlib.crc32(body)))


def test_to_numpy_estimates_first_and_raises_resource_error(tmp_path):
    vol = ball_volume(16, 3.0)
    with pytest.raises(holefill.ResourceError, match=r"to_numpy needs about 86.0 kB \(16 x 16 x 16 voxels"):
        vol.to_numpy(max_memory=1000)
    assert vol.to_numpy(max_memory=0)["states"].shape == (16, 16, 16)
    # 1.3 MB on disk, 360 GB as dense arrays: refused by default before any
    # allocation, not a bare MemoryError from the allocator.
    path = str(tmp_path / "huge.hfv")
    empty_hfv(path, (65536, 1024, 256))
    huge = holefill.read_volume(path)
    assert huge.dims == (65536, 1024, 256) and huge.counts()["empty"] == 65536 * 1024 * 256
    with pytest.raises(holefill.ResourceError, match=r"to_numpy needs about 361 GB \(65536 x 1024 x 256 voxels") as info:
        huge.to_numpy()
    assert "(max_memory)" in str(info.value)


def test_fill_and_a_diffusion_are_refused_beyond_max_memory():
    vol = ball_volume(16, 3.0)
    with pytest.raises(holefill.ResourceError, match=r"fill needs about .*16 x 16 x 16 grid to fill.*\(max_memory\)"):
        holefill.fill(vol, max_memory=1000)
    with pytest.raises(holefill.ResourceError, match=r"diffuse needs about 41.0 kB \(a box of 4096 voxels"):
        holefill.apply(vol, "diffuse", 4, max_memory=1000)
    assert holefill.fill(vol, max_memory=0) == 0


def test_extract_estimates_its_mesh_first_and_raises_resource_error(tmp_path):
    vol = ball_volume(16, 3.0)
    with pytest.raises(holefill.ResourceError, match=r"extract needs about .*a mesh of about \d+ vertices"):
        holefill.extract(vol, max_memory=1000)
    vertices, faces = holefill.extract(vol, max_memory=0)
    assert len(vertices) > 0 and len(faces) > 0
    # An all-UNSEEN volume of 17 G voxels read from a small file: with VRIP's
    # rule its whole box is surface, refused by default before allocating.
    path = str(tmp_path / "unseen.hfv")
    empty_hfv(path, (65536, 1024, 256), kind=1)
    with pytest.raises(holefill.ResourceError, match=r"extract needs about"):
        holefill.extract(holefill.read_volume(path))


def test_threads_whose_first_call_makes_numpy_arrays_do_not_deadlock(tmp_path):
    # A fresh interpreter that makes no array before its threads do.
    path = tmp_path / "ball.hfv"
    ball_volume(12, 3.0).write(str(path))
    script = tmp_path / "first_arrays.py"
    script.write_text(
        "import sys, threading, holefill\n"
        "vol = holefill.read_volume(sys.argv[1])\n"
        "def work():\n"
        "    for _ in range(3):\n"
        "        holefill.extract(vol)\n"
        "        vol.to_numpy()\n"
        "threads = [threading.Thread(target=work) for _ in range(4)]\n"
        "[t.start() for t in threads]\n"
        "[t.join() for t in threads]\n"
        "print('done')\n"
    )
    for _ in range(3):
        result = subprocess.run([sys.executable, str(script), str(path)], capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, result.stderr
        assert result.stdout.strip() == "done"
