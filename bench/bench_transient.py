"""Transient path (docs/method.md §T1-T8): time per axis, scatter of T3 and T4 estimates over seeds against
the corrected (colored-residual) Cramér-Rao bounds, and the transient campaign through the
pipeline (its time, its estimates against truth, and the sweep path's windowed estimate on the
same records).

1. Timing: one axis (longitudinal, the 20 s pitch 3-2-1-1 and flaperon 3-2-1-1 of TP3) by T3
   from the a priori start and by T4 from T3's estimate; wall clock and process CPU time,
   median over the seeds (the machine is shared: the CPU time is the work, the wall clock
   includes waiting for a core).
2. Monte Carlo: for each seed the transient records of TP3 (``flightid.flightsim.transient``:
   20 s 3-2-1-1s and doublets, closed loop, the campaign's sensors, light turbulence unless
   ``--calm``) are flown and both axes fitted as in
   ``tests/unit/identify/test_transient_output_error.py``. Per graded derivative: the scatter
   (standard deviation over seeds) over the median corrected bound, and the mean error (bias)
   in bounds. The issue asks scatter/bound within a factor of 1.5.
3. Campaign (``--campaign``): ``generate_transient_campaign`` (``flightid simulate-campaign
   --maneuvers transient``; ``--quick`` for TP1, TP3, TP3L), then the pipeline's identify
   stage with ``method = auto`` (the transient path) and ``method = frequency_response``
   (which has no sweep to use and says so), then on a copy whose 20 s 3-2-1-1s are labelled
   ``sweep`` (as a sweep-only tool's user would) with ``frequency_response`` (the windowed
   spectra of the sweep path on short transient records: its bias, measured) and ``auto``
   (which then takes them for sweeps): the time of each, and per test point and axis the
   largest error on a graded derivative and whether the point model carries a flag ("data
   inadequate" or a guideline flag).

Usage: ``python bench/bench_transient.py [--seeds 20] [--calm] [--campaign] [--quick]``; writes
``bench/out/bench_transient.md``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import machine, table, write_fragment  # noqa: E402
from flightid.flightsim.transient import (  # noqa: E402
    AXIS_SETUP,
    corrected_records,
    fly_transients,
    generate_transient_campaign,
    identification_setup,
)
from flightid.identify.output_error import fourier_output_error, output_error, start_from  # noqa: E402

PRIMARY = {"longitudinal": ("Zw", "Mq", "Zde", "Mde", "Zdf", "Mdf"),
           "lateral": ("Yv", "Lv", "Nv", "Lp", "Nr", "Lda", "Nda", "Ldr", "Ndr")}


def _timed(f: Any, *a: Any) -> tuple[Any, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    r = f(*a)
    return r, time.perf_counter() - t0, time.process_time() - c0


def monte_carlo(seeds: int, calm: bool) -> tuple[str, str]:
    est: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    times: dict[str, list[tuple[float, float]]] = {"T3": [], "T4": []}
    truth = {}
    for seed in range(seeds):
        flight = fly_transients("TP3", seed=seed, turbulence=None if calm else "light")
        for axis in AXIS_SETUP:
            truth[axis] = flight.truth[axis]
            structure, ps = identification_setup(flight, axis)
            recs = corrected_records(flight, axis, AXIS_SETUP[axis]["fit"])
            if axis == "longitudinal":  # the timed case: two 20 s records of one axis
                r, w3, c3 = _timed(fourier_output_error, structure, recs[:2], ps)
                _, w4, c4 = _timed(output_error, structure, recs[:2], start_from(r))
                times["T3"].append((w3, c3))
                times["T4"].append((w4, c4))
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
        ratio = v.std(ddof=1) / cr if len(v) > 1 else float("nan")
        rows.append((axis, tag, name, f"{t:.5g}", f"{100 * (v.mean() - t) / abs(t):+.2f}",
                     f"{ratio:.2f}", "yes" if ratio <= 1.5 else "no", f"{(v.mean() - t) / cr:+.2f}"))
    mc = table(("axis", "method", "parameter", "truth", "mean error %", "scatter / CR_corrected",
                "within 1.5", "bias / CR_corrected"), rows)
    med = {k: (float(np.median([a for a, _ in v])), float(np.median([b for _, b in v])))
           for k, v in times.items()}
    timing = table(("case", "median wall (s)", "median CPU (s)", "goal (s)", "before (wall, s)"), [
        ("T3, one axis, two 20 s records", f"{med['T3'][0]:.3f}", f"{med['T3'][1]:.3f}", "0.2",
         "2.632"),
        ("T4 from T3, same", f"{med['T4'][0]:.3f}", f"{med['T4'][1]:.3f}", "1.0", "14.496")])
    return mc, timing


def _graded(results: dict[str, Any], truth: dict[str, Any]) -> list[tuple[Any, ...]]:
    rows = []
    for pm in results["point_models"]:
        tp, axis = pm["test_point"], pm["axis"]
        t = truth["conditions"][tp][axis]
        worst, worst_nb, name = 0.0, 0.0, "-"
        for k in PRIMARY[axis]:
            p = pm["parameters"].get(k)
            if not p or p["status"] != "free" or not t.get(k):
                continue
            err = 100.0 * (p["value"] - t[k]) / abs(t[k])
            if abs(err) > abs(worst):
                worst, name = err, k
                worst_nb = abs(p["value"] - t[k]) / p["cr"] if p.get("cr") else float("inf")
        diag = pm.get("diagnostics") or {}
        flags = pm.get("flags") or {}
        flagged = bool(diag.get("inadequate")) or not flags.get("all_ok", True)
        rows.append((tp, axis, pm.get("method"), name, f"{worst:+.1f}", f"{worst_nb:.1f}",
                     "yes" if flagged else "no",
                     "**unflagged, > 25 % off**" if abs(worst) > 25 and not flagged else ""))
    return rows


def campaign(quick: bool) -> str:
    import json

    from flightid.pipeline import run_identify

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = generate_transient_campaign(Path(tmp) / "camp", seed=0, quick=quick)
        t_gen = time.perf_counter() - t0
        truth = json.loads(Path(s.truth_path).read_text())
        # the same records with the 20 s 3-2-1-1s labelled "sweep", as a user of a sweep-only
        # tool would: the frequency-response path then runs on them (windowed spectra)
        relabelled = Path(tmp) / "camp_as_sweeps"
        shutil.copytree(Path(s.manifest_path).parent, relabelled)
        toml = relabelled / "campaign.toml"
        toml.write_text(toml.read_text().replace('maneuver = "3211"', 'maneuver = "sweep"'))
        out: dict[str, Any] = {}
        lines = []
        runs = (("auto", s.manifest_path, "auto"),
                ("frequency_response", s.manifest_path, "frequency_response"),
                ("3211 labelled sweep, frequency_response", toml, "frequency_response"),
                ("3211 labelled sweep, auto", toml, "auto"))
        for label, manifest, method in runs:
            ident = [{"test_point": tp, "axis": ax, "method": method}
                     for tp in s.test_points for ax in ("longitudinal", "lateral")]
            t0 = time.perf_counter()
            try:
                out[label] = run_identify(manifest, Path(tmp) / f"out_{len(out)}",
                                          identification=ident)
                dt = time.perf_counter() - t0
                lines.append((label, f"{dt:.1f}", len(out[label]["point_models"]),
                              len(out[label]["failures"])))
            except Exception as err:  # a bench reports what happened
                lines.append((label, "-", 0, f"error: {err}"))
        text = (f"Transient campaign ({'quick: TP1, TP3, TP3L' if quick else 'TP1-TP5, TP3L'}, "
                f"seed 0, {s.n_records} records, light turbulence): generated in {t_gen:.1f} s.\n\n"
                + table(("identify stage, method", "time (s)", "point models", "failures"), lines))
        for method, res in out.items():
            text += (f"\n\n{method}: largest error on a graded derivative per point model "
                     "(error in % and in corrected bounds), and whether the model is flagged\n\n"
                     + table(("test point", "axis", "method", "parameter", "error %", "bounds",
                              "flagged", ""), _graded(res, truth)))
        return text


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--calm", action="store_true")
    ap.add_argument("--campaign", action="store_true", help="also the transient campaign")
    ap.add_argument("--quick", action="store_true", help="quick transient campaign")
    args = ap.parse_args()
    mc, timing = monte_carlo(args.seeds, args.calm)
    text = (f"## Transient path: time per axis, scatter against corrected bounds, campaign\n\n"
            f"TP3, {args.seeds} seeds, {'calm air' if args.calm else 'light turbulence'}, "
            f"closed loop, campaign sensors. Machine: {machine()}.\n\n{timing}\n\n{mc}\n")
    if args.campaign:
        text += "\n" + campaign(args.quick) + "\n"
    print(text)
    write_fragment(Path(__file__).stem, text)


if __name__ == "__main__":
    main()
