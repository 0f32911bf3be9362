"""Transient path (issue 19): scatter of T3 and T4 estimates over seeds against the corrected
(colored-residual) Cramér-Rao bounds, and the time of one axis by T3 and by T4.

For each seed: the transient records of TP3 (``flightid.flightsim.transient``: 20 s 3-2-1-1s and
doublets, closed loop, the campaign's sensors, light turbulence unless ``--calm``) are flown and
both axes are fitted as in ``tests/unit/identify/test_transient_output_error.py``. Per graded
derivative: the scatter (standard deviation over seeds) over the median corrected bound, and
the mean error (bias) in bounds. The issue asks scatter/bound within a factor of 1.5.

Timing: one axis (longitudinal, one 20 s 3-2-1-1 plus the flaperon 3-2-1-1) by T3 from the a
priori start and by T4 from T3's estimate, wall clock, median of the seeds.

Usage: ``python bench/bench_transient.py [--seeds 20] [--calm]``; writes
``bench/out/bench_transient.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from flightid.flightsim.transient import AXIS_SETUP, corrected_records, fly_transients, identification_setup
from flightid.identify.output_error import fourier_output_error, output_error, start_from

PRIMARY = {"longitudinal": ("Zw", "Mq", "Zde", "Mde", "Zdf", "Mdf"),
           "lateral": ("Yv", "Lv", "Nv", "Lp", "Nr", "Lda", "Nda", "Ldr", "Ndr")}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--calm", action="store_true")
    args = ap.parse_args()
    est: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    times: dict[str, list[float]] = {"T3": [], "T4": []}
    truth = {}
    for seed in range(args.seeds):
        flight = fly_transients("TP3", seed=seed, turbulence=None if args.calm else "light")
        for axis in AXIS_SETUP:
            truth[axis] = flight.truth[axis]
            structure, ps = identification_setup(flight, axis)
            recs = corrected_records(flight, axis, AXIS_SETUP[axis]["fit"])
            if axis == "longitudinal":  # the timed case: two 20 s records of one axis
                t0 = time.perf_counter()
                r = fourier_output_error(structure, recs[:2], ps)
                times["T3"].append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                output_error(structure, recs[:2], start_from(r))
                times["T4"].append(time.perf_counter() - t0)
            r3 = fourier_output_error(structure, recs, ps)
            r4 = output_error(structure, recs, start_from(r3))
            for res, tag in ((r3, "T3"), (r4, "T4")):
                for name in PRIMARY[axis]:
                    p = res.estimate(name)
                    est.setdefault((axis, tag, name), []).append((p.value, p.cr))
        print(f"seed {seed} done", flush=True)
    rows = []
    for (axis, tag, name), vals in est.items():
        v = np.array([a for a, _ in vals])
        cr = float(np.median([b for _, b in vals]))
        t = truth[axis][name]
        rows.append((axis, tag, name, t, 100 * (v.mean() - t) / abs(t), v.std(ddof=1) / cr
                     if len(v) > 1 else float("nan"), (v.mean() - t) / cr))
    hdr = "| axis | method | parameter | truth | mean error % | scatter / CR_corrected | " \
          "bias / CR_corrected |\n|---|---|---|---|---|---|---|\n"
    table = hdr + "\n".join(f"| {a} | {m} | {n} | {t:.5g} | {e:+.2f} | {s:.2f} | {b:+.2f} |"
                            for a, m, n, t, e, s, b in rows)
    t3, t4 = float(np.median(times["T3"])), float(np.median(times["T4"]))
    timing = ("| case | median time (s) | goal (s) |\n|---|---|---|\n"
              f"| T3, one axis, two 20 s records | {t3:.3f} | 0.2 |\n"
              f"| T4 from T3, same | {t4:.3f} | 1.0 |")
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared)"
    text = (f"## Transient path: scatter against corrected bounds, and time per axis\n\n"
            f"TP3, {args.seeds} seeds, {'calm air' if args.calm else 'light turbulence'}, "
            f"closed loop, campaign sensors; {machine}.\n\n{table}\n\n{timing}\n")
    print(text)
    out = Path(__file__).with_name("out")
    out.mkdir(exist_ok=True)
    (out / "bench_transient.md").write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
