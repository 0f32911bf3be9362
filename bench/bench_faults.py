"""kill -9 fault injections against a live ``flightid serve`` (127.0.0.1, temporary data
directory, one worker process): the server, its worker or both killed during campaign uploads,
jobs (one storing point models) and streams of review decisions, the server restarted, and after
each injection the data directory and the clients' view checked (``tests/api/faultharness.py``):
``PRAGMA integrity_check``, every stored file against its row's sha256, no file without a row or row
without a file, no job left running, every upload, review decision and job the server had
answered still there.

An injection *survived* when all of that holds; *lost* when something a client was told was
committed is missing; *corrupt* when a check of the directory failed.

Usage: python bench/bench_faults.py [--injections 24] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
from collections import defaultdict
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "api"))
import faultharness  # noqa: E402  (the API tests' injection harness)

OUT = ROOT / "bench" / "out" / "bench_faults.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--injections", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-faults-") as tmp:
        outcomes, harness = faultharness.run(Path(tmp) / "data", args.injections, seed=args.seed)
    rows: dict[str, list] = defaultdict(list)
    for o in outcomes:
        rows[o.scenario].append(o)
    lines = ["| injected kill -9 | tried | survived | lost | corrupt | mean s each |", "|---|---:|---:|---:|---:|---:|"]
    for scenario in faultharness.SCENARIOS:
        os_ = rows.get(scenario, [])
        if os_:
            lines.append(f"| {scenario} | {len(os_)} | {sum(o.survived for o in os_)} | {sum(bool(o.lost) for o in os_)} "
                         f"| {sum(bool(o.corrupt) for o in os_)} | {sum(o.seconds for o in os_) / len(os_):.1f} |")
    tried, survived = len(outcomes), sum(o.survived for o in outcomes)
    lost, corrupt = sum(bool(o.lost) for o in outcomes), sum(bool(o.corrupt) for o in outcomes)
    lines.append(f"| **all** | **{tried}** | **{survived}** | **{lost}** | **{corrupt}** | |")
    summary = (f"injections tried {tried}, survived {survived}, lost {lost}, corrupt {corrupt}; "
               f"{harness.restarts} server restarts; ledger checked: {len(harness.uploads)} uploads, "
               f"{len(harness.reviews)} review decisions, {len(harness.jobs)} jobs; "
               f"stored files without a row removed at restart: {harness.swept_files}")
    print("\n".join(lines))
    print(summary)
    failures = [f"- {o.scenario} ({o.detail}): {'; '.join(o.lost + o.corrupt)[:300]}" for o in outcomes if not o.survived]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join([
        "## Fault injection (kill -9)", "",
        (f"Measured {datetime.now():%Y-%m-%d} on {platform.node()} ({os.cpu_count()} CPUs, Python "
        f"{platform.python_version()}): `python bench/bench_faults.py --injections {args.injections} --seed {args.seed}`, "
        "a live `flightid serve` with one worker on a temporary data directory; after each kill the server is "
        "restarted if needed and, once every job is final, integrity_check, every stored file against its "
        "row's sha256, orphans both ways, jobs left running and every committed upload, review and job are checked."),
        "", *lines, "", summary + ".", *([""] + failures if failures else []), ""]), encoding="utf-8")
    print(f"wrote {OUT}")
    return 0 if survived == tried else 1


if __name__ == "__main__":
    raise SystemExit(main())
