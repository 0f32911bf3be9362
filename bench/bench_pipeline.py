"""Pipeline time on the synthetic campaigns (targets: full under 20 s, quick under 6 s,
the one-point stitch under 2 s, on 2 idle cores).

Generates the campaign once (cached under tests/artifacts/cache/ like the test fixtures), then
times ``run_pipeline`` on it into a fresh folder and prints the per-stage timings from
results.json, the wall and CPU time of the whole call, the number of point models and failures,
and the results.json size. CPU time is the steadier figure when other jobs share the cores.

Options:

* ``--quick``: the quick campaign (TP1, TP3, TP3L) instead of the full one;
* ``--one-point``: a one-test-point campaign (TP3 of the quick campaign with its trims and
  validation records, copied into a temporary folder), for the stitch stage of a single point;
* ``--fresh-numba``: an empty numba cache (``NUMBA_CACHE_DIR`` in a temporary folder), so the
  stitch kernels compile cold, as on the first run after a checkout or a kernel change;
* ``--manifest PATH``: time that campaign.toml instead (with ``--one-point``: cut from it), for
  before/after runs of another engine on the same records, ``PYTHONPATH`` naming that engine;
* ``--results PATH``: also copy results.json to PATH (to compare two engines' results).

Run: /work/main/.venv/bin/python bench/bench_pipeline.py [--quick|--one-point] [--fresh-numba]
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
ONE_POINT = "TP3"


def campaign(quick: bool) -> Path:
    from conftest import campaign_dir  # the test fixtures' cached campaign

    t0 = time.perf_counter()
    path = campaign_dir(quick)
    print(f"campaign {path.name}: {time.perf_counter() - t0:.1f} s (0 when cached)")
    return path / "campaign.toml"


def one_point_campaign(source: Path, folder: Path, test_point: str = ONE_POINT) -> Path:
    """``source``'s manifest cut to ``test_point`` (its records, every trim and validation
    record), written with copies of the record files into ``folder``."""
    import tomllib

    import tomli_w

    doc = tomllib.loads(source.read_text(encoding="utf-8"))
    doc["test_point"] = [t for t in doc["test_point"] if t["id"] == test_point]
    doc["record"] = [r for r in doc["record"] if r.get("test_point") in (None, test_point)]
    for r in doc["record"]:
        shutil.copyfile(source.parent / r["file"], folder / r["file"])
    out = folder / "campaign.toml"
    out.write_text(tomli_w.dumps(doc), encoding="utf-8")
    return out


def main(argv: list[str]) -> None:
    quick, one = "--quick" in argv, "--one-point" in argv
    with tempfile.TemporaryDirectory() as tmp_root:
        tmp_root_p = Path(tmp_root)
        if "--fresh-numba" in argv:  # before numba is imported
            os.environ["NUMBA_CACHE_DIR"] = str(tmp_root_p / "numba")
        manifest = (Path(argv[argv.index("--manifest") + 1]) if "--manifest" in argv
                    else campaign(quick or one))
        if one:
            (tmp_root_p / "one").mkdir()
            manifest = one_point_campaign(manifest, tmp_root_p / "one")
        c_imp, t_imp = time.process_time(), time.perf_counter()
        from flightid.pipeline import run_pipeline
        import_s, import_cpu = time.perf_counter() - t_imp, time.process_time() - c_imp
        out = tmp_root_p / "out"
        t0, c0 = time.perf_counter(), time.process_time()
        results = run_pipeline(manifest, out).to_json()
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        size = (out / "results.json").stat().st_size / 1e6
        if "--results" in argv:
            shutil.copyfile(out / "results.json", argv[argv.index("--results") + 1])
    kind = "one-point" if one else "quick" if quick else "full"
    print(f"\n{kind} campaign, engine {sys.modules['flightid'].__file__}")
    print(f"{'stage':22s} {'time [s]':>9s}")
    for stage, t in results["timings_s"].items():
        print(f"{stage:22s} {t:9.2f}")
    target = {"one-point": 2.0, "quick": 6.0, "full": 20.0}[kind]
    print(f"{'total (wall)':22s} {total:9.2f}   target < {target:g} s ({'stitch' if one else 'total'})")
    print(f"{'total (CPU)':22s} {cpu:9.2f}")
    print(f"{'import flightid.pipeline':22s} {import_s:9.2f}   (CPU {import_cpu:.2f})")
    print(f"point models {len(results['point_models'])}, failures {len(results['failures'])}, "
          f"stitched {'yes' if results.get('stitched') else 'no'}, results.json {size:.2f} MB, "
          f"numba cache {'a fresh temporary folder' if 'NUMBA_CACHE_DIR' in os.environ else 'default (beside the sources)'}")
    from _report import machine, table, write_fragment

    rows = [(stage, f"{t:.2f}") for stage, t in results["timings_s"].items()]
    rows.append(("**total (wall)**", f"**{total:.2f}**"))
    rows.append(("total (CPU)", f"{cpu:.2f}"))
    write_fragment("bench_pipeline", f"## Campaign pipeline ({kind} campaign)\n\n"
                   f"`run_pipeline` on the {kind} synthetic campaign (seed 0): "
                   f"{len(results['point_models'])} point models, {len(results['failures'])} "
                   f"failures, results.json {size:.1f} MB; total {total:.1f} s wall, {cpu:.1f} s "
                   f"CPU (target {target:g} s). Machine: {machine()}.\n\n"
                   + table(("stage", "time (s)"), rows))


if __name__ == "__main__":
    main(sys.argv[1:])
