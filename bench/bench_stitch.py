"""Timings of the stitched model: simulation real-time factor at 100 Hz, trim, linearization,
table build, and ``stitch_campaign`` on the quick synthetic campaign (truth point models).

Run: ``.venv/bin/python bench/bench_stitch.py [--no-campaign]``. Prints figures only.
Real-time factor = simulated seconds / wall seconds (fixed-step RK4, 4 derivative calls a step).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from _report import machine, table, write_fragment
from flightid.aircraft import HEAVY, LIGHT
from flightid.flightsim import Airframe
from flightid.stitch.baseline import StitchPointModel
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import build_tables

ALT_FT = 20000.0
TARGET_RTF = 200.0


def best_of(fn, repeat: int = 3, number: int = 1) -> float:  # type: ignore[no-untyped-def]
    """Best wall time (s) per call over ``repeat`` runs of ``number`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def truth_model() -> tuple[StitchedModel, float]:
    af = Airframe(HEAVY)
    pms = [StitchPointModel.from_linear_airframe(af.linearize(af.trim(ALT_FT, k)), f"TP{i + 1}")
           for i, k in enumerate((200.0, 250.0, 300.0, 360.0, 420.0))]
    shots = []
    for k in range(200, 441, 20):
        t = af.trim(ALT_FT, float(k))
        shots.append({"kias": float(k), "alt_ft": ALT_FT, "alpha_deg": t.alpha_deg,
                      "theta_deg": t.theta_deg, "de_deg": t.de_deg, "df_deg": t.df_deg,
                      "thrust_lbf": t.thrust_lbf, "loading": HEAVY})
    tb = best_of(lambda: build_tables(pms, HEAVY, trim_shots=shots))
    return StitchedModel(build_tables(pms, HEAVY, trim_shots=shots)), tb


def main() -> None:
    model, t_build = truth_model()
    print(f"build_tables (5 anchors, 13 trim shots, LSS grids, fits): {t_build * 1e3:7.1f} ms")
    rows = [("build_tables (5 anchors, 13 trim shots)", f"{t_build * 1e3:.1f} ms", "")]
    for kias, lo in ((300.0, HEAVY), (330.0, LIGHT)):
        t = best_of(lambda: model.trim(kias=kias, loading=lo), number=5)
        print(f"trim {kias:.0f} KIAS {lo.name:5s}: {t * 1e3:7.2f} ms")
        rows.append((f"trim {kias:.0f} KIAS {lo.name}", f"{t * 1e3:.2f} ms", ""))
    tr = model.trim(kias=330.0, loading=LIGHT)
    t = best_of(lambda: model.linearize(tr), number=5)
    print(f"linearize (12 states + 6 inputs, central differences, one batch): {t * 1e3:7.2f} ms")
    rows.append(("linearize (12 states + 6 inputs)", f"{t * 1e3:.2f} ms", ""))
    dt = 0.01
    for dur, batch in ((60.0, 1), (60.0, 10), (60.0, 100)):
        time_s = np.arange(0.0, dur + dt / 2, dt)
        de = np.where((time_s > 1) & (time_s < 2), 1.0, 0.0) - np.where(
            (time_s >= 2) & (time_s < 3), 1.0, 0.0)
        u = {"de": np.repeat(de[:, None], batch, axis=1)} if batch > 1 else {"de": de}
        x0 = np.tile(tr.x0, (batch, 1))
        wind = np.random.default_rng(0).normal(size=(time_s.size, batch, 3))
        for label, kw in (("calm", {}), ("with wind", {"wind_body": wind})):
            t = best_of(lambda: model.simulate(time_s, tr, u, perturbation=True, x0=x0, **kw),
                        repeat=2)
            rtf = dur * batch / t
            print(f"simulate {dur:.0f} s at 100 Hz, batch {batch:3d}, {label:9s}: "
                  f"{t:6.3f} s wall, real-time factor {rtf:8.0f}x per aircraft "
                  f"({rtf / TARGET_RTF:5.1f} x the {TARGET_RTF:.0f}x target)")
            rows.append((f"simulate {dur:.0f} s at 100 Hz, batch {batch}, {label}", f"{t:.3f} s",
                         f"real-time factor {rtf:.0f}x per aircraft ({rtf / TARGET_RTF:.1f} x the "
                         f"{TARGET_RTF:.0f}x target)"))
    if "--no-campaign" not in sys.argv:
        rows += stitch_quick_campaign()
    write_fragment("bench_stitch", "## Stitched model: tables, trim, linearization, simulation\n\n"
                   "Best wall time of the stitched model's calls (truth point models of the "
                   "synthetic airframe, 20,000 ft) and `stitch_campaign` on the quick campaign. "
                   f"Machine: {machine()}.\n\n" + table(("call", "wall time", "note"), rows))


def stitch_quick_campaign() -> list[tuple[str, str, str]]:
    """``stitch_campaign`` and ``export_all`` on the quick campaign's truth point models."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from conftest import campaign_dir  # noqa: E402
    from flightid.io.campaign import load_campaign
    from flightid.stitch.campaign import export_all, stitch_campaign, truth_point_models

    d = campaign_dir()
    camp = load_campaign(d / "campaign.toml")
    pms = truth_point_models(json.loads((d / "truth.json").read_text()))
    stages: list[tuple[str, float]] = []
    t0 = time.perf_counter()

    def progress(msg: str) -> None:
        stages.append((msg, time.perf_counter() - t0))

    res = stitch_campaign(pms, camp, d, progress=progress)
    total = time.perf_counter() - t0
    print(f"stitch_campaign (quick campaign, truth point models): {total:.2f} s")
    prev = 0.0
    for msg, t in stages:
        print(f"  +{t - prev:6.2f} s  {msg[:90]}")
        prev = t
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        t = best_of(lambda: export_all(res, tmp), repeat=2)
    print(f"export_all (json, hdf5, csv): {t * 1e3:.0f} ms")
    return [("stitch_campaign (quick campaign, truth point models)", f"{total:.2f} s", ""),
            ("export_all (json, hdf5, csv)", f"{t * 1e3:.0f} ms", "")]


if __name__ == "__main__":
    main()
