"""Scale: a grid campaign's pipeline (``flightid simulate-campaign --points N``) through each
executor of the per-point tasks with 1 and 2 workers on this machine.

Figures per run: end-to-end wall time, the wall time of the per-point stage (frequency responses,
identification and verification of every test point and axis as tasks), the mean time of one
task (measured inside it), the executor overhead per task (workers x stage wall - sum of task
times, over the tasks: scheduling, transfer of the inputs, process start and JIT warm-up, idle
workers at the end), throughput in point models per minute of the per-point stage, and the
parallel efficiency at 2 workers (stage wall at 1 worker / (2 x stage wall at 2 workers)).
The results of every run are checked equal to the inline run's (volatile keys aside).

    python bench/bench_scale.py [--points 100] [--executors inline,processes,dask]

Extrapolation to a cluster: with per-task time t and overhead o per task, W workers finish n
tasks in about n (t + o) / W plus the serial stages (validate, load, checks, LSS, stitch), which
do not shrink with W.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import machine, table, write_fragment  # noqa: E402

VOLATILE = ("created_utc", "timings_s", "campaign_file")


def campaign(points: int, seed: int) -> Path:
    from flightid.flightsim.campaign import generate_campaign

    root = Path(__file__).resolve().parent / "out" / f"scale-campaign-{points}-{seed}"
    if not (root / "campaign.toml").is_file():
        tmp = root.with_name(root.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        t0 = time.perf_counter()
        generate_campaign(tmp, seed=seed, points=points)
        print(f"generated the {points}-point campaign in {time.perf_counter() - t0:.0f} s", flush=True)
        shutil.rmtree(root, ignore_errors=True)
        tmp.rename(root)
    return root / "campaign.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--executors", default="inline,processes,dask")
    args = ap.parse_args()

    from flightid.pipeline import run_pipeline
    from flightid.pipeline.fanout import Dask, Inline, Processes

    manifest = campaign(args.points, args.seed)
    runs = []
    for kind in args.executors.split(","):
        for workers in ((1,) if kind == "inline" else (1, 2)):
            executor = {"inline": Inline(), "processes": Processes(workers), "dask": Dask(workers=workers)}[kind]
            out = manifest.parent.with_name(f"{manifest.parent.name}-out-{kind}-{workers}")
            t0 = time.perf_counter()
            results = run_pipeline(manifest, out, executor=executor).to_json()
            wall = time.perf_counter() - t0
            ts = results["timings_s"]
            n_tasks = len({(tp["id"]) for tp in results["campaign"]["test_points"]}) * 2
            task_s = sum(ts.get(k, 0.0) for k in ("frequency_responses", "identify", "verify"))
            stage = ts["point_tasks_wall"]
            runs.append({"executor": kind, "workers": workers, "wall_s": wall, "stage_s": stage,
                         "n_tasks": n_tasks, "task_s": task_s / n_tasks,
                         "overhead_s": (workers * stage - task_s) / n_tasks,
                         "models": len(results["point_models"]),
                         "results": {k: v for k, v in results.items() if k not in VOLATILE}})
            r = runs[-1]
            print(f"{kind:9s} x{workers}: {wall:7.1f} s end to end, per-point stage {stage:7.1f} s, "
                  f"{r['models']} point models, task {r['task_s']:.2f} s, overhead {r['overhead_s']:+.2f} s/task",
                  flush=True)
    ref = runs[0]["results"]
    same = {(r["executor"], r["workers"]): r["results"] == ref for r in runs}
    one = {r["executor"]: r["stage_s"] for r in runs if r["workers"] == 1}
    rows = []
    for r in runs:
        eff = (f"{one[r['executor']] / (2 * r['stage_s']):.2f}" if r["workers"] == 2 and r["executor"] in one else "")
        rows.append([r["executor"], r["workers"], f"{r['wall_s']:.1f}", f"{r['stage_s']:.1f}", r["models"],
                     f"{60 * r['models'] / r['stage_s']:.1f}", f"{r['task_s']:.2f}", f"{r['overhead_s']:+.2f}", eff,
                     "yes" if same[(r["executor"], r["workers"])] else "NO"])
    header = ["executor", "workers", "end to end (s)", "per-point stage (s)", "point models",
              "point models / min (stage)", "task (s)", "overhead (s/task)", "efficiency at 2", "results = inline"]
    text = table(header, rows)
    print(text)
    print(json.dumps({f"{k[0]}x{k[1]}": v for k, v in same.items()}))
    write_fragment(Path(__file__).stem, f"## Scale: per-point tasks on local processes and Dask\n\n{text}\n\n"
                   f"A {args.points}-point grid campaign (`flightid simulate-campaign --points {args.points}`, seed "
                   f"{args.seed}, both loadings) through `run_pipeline(executor=...)`; task = frequency responses, "
                   "identification and verification of one test point and axis; overhead = (workers x stage wall - "
                   f"sum of task times) / tasks. Machine: {machine()}.")
    if not all(same.values()):
        raise SystemExit("results differ between executors")


if __name__ == "__main__":
    main()
