#!/usr/bin/python3
"""Counts the cap vertices of a reconstruction that lie more than MARGIN
metres outside the box of its observed vertices. The caps' vertices are those
that differ from the same reconstruction with flat caps (same connectivity);
the others are observed and give the box.
Usage: scripts/caps_beyond_box.py FLAT.ply SHAPED.ply MARGIN_M"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "python"))
import holefill  # noqa: E402
import numpy as np  # noqa: E402


def main():
    flat_path, shaped_path, margin = sys.argv[1], sys.argv[2], float(sys.argv[3])
    flat, _ = holefill.read_mesh(flat_path)
    shaped, _ = holefill.read_mesh(shaped_path)
    if flat.shape != shaped.shape:
        sys.exit(f"{shaped_path}: {len(shaped)} vertices, {flat_path} has {len(flat)}")
    moved = np.any(flat != shaped, axis=1)
    lo = flat[~moved].min(axis=0) - margin
    hi = flat[~moved].max(axis=0) + margin
    outside = np.any((shaped[moved] < lo) | (shaped[moved] > hi), axis=1)
    print(int(outside.sum()))


main()
