"""Timing of the synthetic campaign generation (issue 3): quick and full, CSV and HDF5.

Run: ``.venv/bin/python bench/bench_campaign.py [--only quick|full]``. Prints, per run, wall and
CPU seconds, records per second, the stage split (design: trims, linearizations, FCS gains and
inputs; simulate: batch closed-loop simulation and sensors; write: records, manifest, truth) and
the ratio to the targets (quick < 30 s, full < 60 s). The machine is shared: the load average
before and after each run is printed with it (2 cores; a load above 2 means the run did not
have a core to itself, and wall time exceeds CPU time). Prints figures only (no assertions).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from _report import machine, table, write_fragment
from flightid.flightsim.campaign import generate_campaign

TARGET_S = {"quick": 30.0, "full": 60.0}


def run(kind: str, fmt: str, out: Path) -> tuple[object, ...]:
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    s = generate_campaign(out, seed=0, quick=kind == "quick", fmt=fmt)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    load1 = os.getloadavg()[0]
    stages = ", ".join(f"{k} {v:.1f} s" for k, v in s.timings_s.items())
    size_mb = sum(f.stat().st_size for f in out.iterdir()) / 1e6
    print(f"{kind:5s} {fmt:4s}: {s.n_records:3d} records in {wall:6.1f} s wall, {cpu:6.1f} s CPU "
          f"({s.n_records / wall:5.2f} records/s; {stages}); {size_mb:.0f} MB; "
          f"target {TARGET_S[kind]:.0f} s, ratio {wall / TARGET_S[kind]:.2f}; "
          f"load average {load0:.1f} -> {load1:.1f} on {os.cpu_count()} cores")
    return (kind, fmt, s.n_records, f"{size_mb:.0f}", f"{wall:.1f}", f"{cpu:.1f}", stages,
            f"{wall / TARGET_S[kind]:.2f}", f"{load0:.1f} -> {load1:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", choices=("quick", "full"))
    args = parser.parse_args()
    runs = [("quick", "csv"), ("full", "csv"), ("full", "hdf5")]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        for kind, fmt in runs:
            if args.only in (None, kind):
                rows.append(run(kind, fmt, Path(tmp) / f"{kind}-{fmt}"))
    write_fragment("bench_campaign", "## Synthetic campaign generation\n\n"
                   "`generate_campaign` (seed 0): wall and CPU time, stage split, size, ratio to the "
                   f"target (quick < 30 s, full < 60 s). Machine: {machine()}.\n\n"
                   + table(("campaign", "format", "records", "MB", "wall (s)", "CPU (s)", "stages",
                            "ratio to target", "load average"), rows))


if __name__ == "__main__":
    main()
