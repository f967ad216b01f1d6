"""Benchmark of ``render-walk``'s frame loop: where the time of a frame goes.

Renders a 60-segment millipede walking, 640x360, 64 spp, 24 frames (all
adjustable) into a temporary folder, and prints the median seconds per frame
of each stage (pose, update, render, AOV, id, write), the share of the frame
spent outside ray tracing (target: under 10 %), the time to the first frame
and the peak resident memory. Then, on a smaller shot (160x90, 16 spp, 12
frames), the frames per minute with 1 and 2 local Dask worker processes
(``render-walk --workers N``), cluster start-up counted apart. Run:
``python bench/render.py`` (``--pool-workers`` with no number skips the pool).
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from render.farm_dask import local_cluster, render_on_dask  # noqa: E402
from render.sequence import STAGES, plan_shot, render_sequence  # noqa: E402
from render.shot import Shot  # noqa: E402

OVERHEAD_TARGET = 0.10


def bench_shot(out_dir: str, frames: int, spp: int, width: int, height: int, variant: str) -> Shot:
    """The benchmark shot: a 60-segment millipede on the default S-curve, tracked."""
    return Shot.model_validate({
        "creature": {"kind": "millipede", "segments": 60, "length": 0.15},
        "motion": {"path": {"points": [[0.0, 0.0], [0.05, 0.12], [-0.05, 0.26], [0.0, 0.4]], "start": 0.14}, "speed": 0.008},
        "render": {"resolution": [width, height], "spp": spp, "frames": [1, frames], "variant": variant},
        "output": {"dir": out_dir, "name": "bench", "preview": False, "pose_cache": False},
    })


def pool_rate(workers: int, frames: int, spp: int, width: int, height: int, variant: str) -> tuple[float, float]:
    """Frames per minute of the benchmark shot on ``workers`` local Dask processes.

    Returns
    -------
    (float, float)
        Frames per minute from submitting the frames to the last one on disk
        (each worker's first frame pays for its kernel compile), and the
        seconds the cluster took to start.
    """
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="myriapod-bench-") as out, local_cluster(workers) as client:
        plan = plan_shot(bench_shot(out, frames, spp, width, height, variant))
        t0 = time.perf_counter()
        report = render_on_dask(client, plan, force=True, progress=False)
        rate = 60 * len(report.rendered) / (time.perf_counter() - t0)
    return rate, t0 - start


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--resolution", type=int, nargs=2, default=(640, 360), metavar=("W", "H"))
    p.add_argument("--variant", default="auto")
    p.add_argument("--pool-workers", type=int, nargs="*", default=[1, 2], metavar="N",
                   help="local Dask worker counts to time (default: 1 2; none: skip)")
    p.add_argument("--pool-frames", type=int, default=12)
    p.add_argument("--pool-spp", type=int, default=16)
    p.add_argument("--pool-resolution", type=int, nargs=2, default=(160, 90), metavar=("W", "H"))
    args = p.parse_args(argv)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="myriapod-bench-") as out:
        shot = bench_shot(out, args.frames, args.spp, *args.resolution, args.variant)
        plan = plan_shot(shot)
        t_plan = time.perf_counter() - start
        report = render_sequence(plan, force=True, progress=False)
    total = time.perf_counter() - start
    m = report.medians()
    frame = sum(m.values())
    overhead = frame - m["render"]
    tris = plan.mesh.n_triangles
    print(f"millipede 60 segments, {tris} triangles, {args.resolution[0]}x{args.resolution[1]}, "
          f"{args.spp} spp, {args.frames} frames, variant {report.variant}")
    print(f"rig + walk + mesh + camera: {t_plan:.2f} s")
    print(f"median s/frame: {frame:.3f}")
    for stage in STAGES:
        print(f"  {stage:<7} {m[stage]:.3f} s  ({100 * m[stage] / frame:5.1f} %)")
    verdict = "ok" if overhead / frame < OVERHEAD_TARGET else "OVER TARGET"
    print(f"outside ray tracing: {overhead:.3f} s = {100 * overhead / frame:.1f} % of the frame "
          f"(target < {100 * OVERHEAD_TARGET:.0f} %: {verdict})")
    print(f"time to first frame: {report.first_frame_s:.2f} s (from start of rendering; incl. variant choice, "
          f"scene load, kernel compile)")
    print(f"total: {total:.1f} s; peak memory (RSS): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
    if args.pool_workers:
        w, h = args.pool_resolution
        print(f"Dask pool, {w}x{h}, {args.pool_spp} spp, {args.pool_frames} frames:")
    for workers in args.pool_workers:
        rate, startup = pool_rate(workers, args.pool_frames, args.pool_spp, *args.pool_resolution, args.variant)
        print(f"  {workers} worker{'s' if workers > 1 else ' '}: {rate:6.1f} frames/min (cluster start {startup:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
