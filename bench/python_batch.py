#!/usr/bin/env python3
"""Batch throughput: N copies of the sample sets, stitched by the CLI's `batch --jobs 1/2` and by
convexstitch.batch on a Dask LocalCluster of 1 and 2 worker processes (one thread each).

    build-venv/bin/python bench/python_batch.py --copies 4 --cli build/app/convexstitch

Prints one line per run (folders, seconds, folders per minute) and checks that every run wrote
the same panoramas as the CLI with --jobs 1. Each folder stitches with --threads 1, so the runs
compare the schedulers, not the per-folder threading. docs/benchmarks.md has the numbers."""

import argparse
import filecmp
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import convexstitch as cs

REPO = Path(__file__).resolve().parents[1]
SETS = {"arches": ("*.jpg",), "roofs": ("*.jpg",), "graf": ("*.png",)}


def make_root(root: Path, copies: int) -> int:
    for k in range(copies):
        for name, patterns in SETS.items():
            folder = root / f"{name}_{k:02d}"
            folder.mkdir(parents=True)
            for pattern in patterns:
                for image in (REPO / "sample_images" / name).glob(pattern):
                    shutil.copy(image, folder / image.name)
    return copies * len(SETS)


def same_panoramas(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.glob("*.png"))
    return names == sorted(p.name for p in b.glob("*.png")) and all(
        filecmp.cmp(a / n, b / n, shallow=False) for n in names)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--copies", type=int, default=4)
    parser.add_argument("--cli", default=str(REPO / "build" / "app" / "convexstitch"))
    args = parser.parse_args()
    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        folders = make_root(tmp / "root", args.copies)
        runs = []
        for jobs in (1, 2):
            out = tmp / f"cli_{jobs}"
            start = time.perf_counter()
            subprocess.run([args.cli, "batch", tmp / "root", "-o", out, "--jobs", str(jobs),
                            "--threads", "1"], check=False, capture_output=True)
            runs.append((f"CLI batch --jobs {jobs}", time.perf_counter() - start, out))
        for workers in (1, 2):
            out = tmp / f"dask_{workers}"
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                client.run(lambda: __import__("convexstitch"))  # Imported before timing.
                start = time.perf_counter()
                cs.batch(tmp / "root", out, client=client, threads=1)
                runs.append((f"Dask LocalCluster {workers} worker(s)",
                             time.perf_counter() - start, out))
        reference = runs[0][2]
        print(f"{folders} folders ({args.copies} copies of {', '.join(SETS)})")
        for name, seconds, out in runs:
            print(f"{name:32s} {seconds:7.2f} s  {60 * folders / seconds:6.1f} folders/min  "
                  f"same panoramas: {same_panoramas(reference, out)}")


if __name__ == "__main__":
    main()
