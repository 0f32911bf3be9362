"""Before/after figures of the speed work in one run on one machine: an older commit's engine (exported
with ``git archive``) and this checkout's, each through the same benches on the same records.

Per engine: bench_race.py (compute warm and first call, process time, import times of
``flightid`` and ``flightid.cli``, ``--help`` and ``inspect``), bench_pipeline.py on the full
and quick campaigns and the one-point stitch with a cold and a warm numba cache; then the
quick campaign's results.json of both engines compared number by number (largest relative
difference). Wall times on a shared machine are unreliable: the benches print CPU time beside
them, and the load average is printed at the start and end.

Run: python bench/bench_before_after.py [BEFORE_REV] [race runs]
(default BEFORE_REV: c7f30af, the commit the speed work started from).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def export(rev: str, dest: Path) -> Path:
    """``backend/`` of ``rev`` written under ``dest``; returns the backend folder."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "backend"], check=True,
                          capture_output=True).stdout
    tar = dest / "backend.tar"
    tar.write_bytes(blob)
    with tarfile.open(tar) as t:
        t.extractall(dest, filter="data")
    return dest / "backend"


def run(args: list[str], backend: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(backend), "FLIGHTID_BACKEND": str(backend),
           "OPENBLAS_NUM_THREADS": "1"}
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                         cwd=str(ROOT))
    if out.returncode:
        raise RuntimeError(f"{args} failed:\n{out.stderr[-3000:]}")
    print(f"  ({' '.join(a for a in args if not a.startswith('/'))}: {time.perf_counter() - t0:.0f} s,"
          f" load {os.getloadavg()[0]:.1f})", flush=True)
    return out.stdout


def leaves(x: object, path: str = "") -> dict[str, float]:
    """Numeric leaves of a JSON document by path (timings and dates left out)."""
    out: dict[str, float] = {}
    if isinstance(x, dict):
        for k, v in x.items():
            if k not in ("timings_s", "created_utc", "campaign_file", "software_version"):
                out.update(leaves(v, f"{path}/{k}"))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            out.update(leaves(v, f"{path}[{i}]"))
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        out[path] = float(x)
    return out


def compare(a: Path, b: Path) -> str:
    la, lb = leaves(json.loads(a.read_text())), leaves(json.loads(b.read_text()))
    common = la.keys() & lb.keys()
    worst, where = 0.0, ""
    for k in common:
        x, y = la[k], lb[k]
        if math.isnan(x) and math.isnan(y):
            continue
        d = abs(x - y) / max(abs(x), abs(y), 1e-300) if x != y else 0.0
        if d > worst:
            worst, where = d, k
    return (f"{len(common)} numbers in common ({len(la.keys() ^ lb.keys())} in one only); "
            f"largest relative difference {worst:.2e}" + (f" at {where}" if where else ""))


def main(rev: str, race_runs: int) -> None:
    from conftest import campaign_dir

    full, quick = campaign_dir(False) / "campaign.toml", campaign_dir(True) / "campaign.toml"
    print(f"load average at the start {os.getloadavg()}, {os.cpu_count()} CPUs", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_p = Path(tmp)
        engines = {f"before ({rev})": export(rev, tmp_p), "after (this checkout)": ROOT / "backend"}
        report = []
        for name, backend in engines.items():
            print(f"== {name}: {backend}", flush=True)
            parts = [f"### {name}\n"]
            race = run([str(ROOT / "bench" / "bench_race.py"), str(race_runs)], backend)
            parts.append("\n".join(ln for ln in race.splitlines() if ln.startswith(("|", "Roof"))))
            res = tmp_p / f"quick-{len(report)}.json"
            one = ["--one-point", "--manifest", str(quick)]
            # the exported engine's numba cache (beside its sources) starts empty: the first
            # one-point run fills it, so the later runs of both engines stitch with a warm cache
            for label, args in (("one-point, cold numba (empty NUMBA_CACHE_DIR)", [*one, "--fresh-numba"]),
                                ("one-point, first run on the engine's own cache", one),
                                ("one-point, warm numba", one),
                                ("quick", ["--quick", "--manifest", str(quick), "--results", str(res)]),
                                ("full", ["--manifest", str(full)])):
                out = run([str(ROOT / "bench" / "bench_pipeline.py"), *args], backend)
                keep = [ln for ln in out.splitlines()
                        if ln.split(" ")[0] in ("stitch", "total", "point", "import", "load",
                                                "checks", "identify", "frequency_responses")]
                parts.append(f"\npipeline, {label}:\n" + "\n".join(keep))
            report.append("\n".join(parts))
        diff = compare(tmp_p / "quick-0.json", tmp_p / "quick-1.json")
    text = "\n\n".join(report) + f"\n\nquick campaign results.json, before vs after: {diff}\n"
    text += f"load average at the end {os.getloadavg()}\n"
    print(text)
    out = ROOT / "bench" / "out"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_before_after.md").write_text(f"## Speed before and after (one run, one machine)\n\n```\n{text}```\n",
                                          encoding="utf-8")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "c7f30af",
         int(sys.argv[2]) if len(sys.argv) > 2 else 3)
