"""Full pipeline time on the full synthetic campaign (issue 6 target: under 60 s on this machine).

Generates the full campaign once (TP1-TP5 heavy and TP3L light, cached under
tests/artifacts/cache/ like the test fixtures), then times ``run_pipeline`` on it into a fresh
folder and prints the per-stage timings from results.json, the number of point models and
failures, and the results.json size.

Run: /work/main/.venv/bin/python bench/bench_pipeline.py [--quick]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def campaign(quick: bool) -> Path:
    from conftest import campaign_dir  # the test fixtures' cached campaign

    t0 = time.perf_counter()
    path = campaign_dir(quick)
    print(f"campaign {path.name}: {time.perf_counter() - t0:.1f} s (0 when cached)")
    return path / "campaign.toml"


def main(quick: bool = False) -> None:
    from flightid.pipeline import run_pipeline

    manifest = campaign(quick)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        results = run_pipeline(manifest, Path(tmp)).to_json()
        total = time.perf_counter() - t0
        size = (Path(tmp) / "results.json").stat().st_size / 1e6
    print(f"\n{'stage':22s} {'time [s]':>9s}")
    for stage, t in results["timings_s"].items():
        print(f"{stage:22s} {t:9.2f}")
    print(f"{'total (wall)':22s} {total:9.2f}   target < 60 s -> ratio {total / 60.0:.2f}")
    print(f"point models {len(results['point_models'])}, failures {len(results['failures'])}, "
          f"stitched {'yes' if results.get('stitched') else 'no'}, results.json {size:.2f} MB")
    from _report import machine, table, write_fragment

    rows = [(stage, f"{t:.2f}") for stage, t in results["timings_s"].items()]
    rows.append(("**total (wall)**", f"**{total:.2f}**"))
    kind = "quick" if quick else "full"
    write_fragment("bench_pipeline", f"## Campaign pipeline ({kind} campaign)\n\n"
                   f"`run_pipeline` on the {kind} synthetic campaign (seed 0): "
                   f"{len(results['point_models'])} point models, {len(results['failures'])} "
                   f"failures, results.json {size:.1f} MB; total {total:.1f} s against the 60 s "
                   f"target (ratio {total / 60.0:.2f}). Machine: {machine()}.\n\n"
                   + table(("stage", "time (s)"), rows))


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
