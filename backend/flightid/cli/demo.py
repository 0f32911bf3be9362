"""`flightid demo`: generate the synthetic campaign, process it as a pipeline job of the service
and serve the dashboard on it (issues 3, 6, 7, 8).

Everything lands in one folder (``--dir``, default ``demo-campaign``)::

    DIR/campaign/        (or campaign-quick/) the synthetic campaign: campaign.toml, records, truth.json
    DIR/data/            the service's data directory: flightid.db, files/, jobs/N/out/results.json

A second run reuses all of it: the campaign folder when its manifest exists, the stored campaign
when the same files were uploaded before, and the finished pipeline job (same inputs and
parameters give the same result, so it is not recomputed).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from flightid.cli import command

TRUTH = "truth.json"
"""Written by the generator beside the campaign; the exact answers, never uploaded."""


@command
def _register_demo(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="synthetic campaign -> pipeline job -> dashboard, in one command",
                       description="Generate the synthetic F-16-class campaign (unless DIR already has it), "
                       "store it in the service's data directory DIR/data, run the whole pipeline as a job "
                       "(printing its progress and summary), then serve the review dashboard and the REST "
                       "API. A second run reuses the campaign, the stored upload and the finished job.")
    p.add_argument("--dir", default="demo-campaign", help="folder for the campaign and the data (default demo-campaign)")
    p.add_argument("--host", default="127.0.0.1", help="interface to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--quick", action="store_true",
                   help="the quick campaign (TP1, TP3, TP3L, shorter sweeps; about a minute on 2 cores)")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic campaign (default 0)")
    p.add_argument("--workers", type=int, default=1, help="job workers while serving (default 1)")
    p.add_argument("--no-serve", action="store_true", help="stop after the pipeline summary (scripts, tests)")
    p.set_defaults(handler=cmd_demo)


def say(text: str) -> None:
    print(f"flightid demo: {text}", flush=True)


class _Background:
    """A daemon thread that runs :meth:`_run` while the ``with`` block runs; ``_stop`` ends it."""

    def __init__(self, name: str, every_s: float) -> None:
        import threading

        self.every_s = every_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def _run(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> _Background:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


class Heartbeat(_Background):
    """While a long step without progress of its own runs (generating the campaign, storing the
    upload), says every ``every_s`` seconds that it still runs and for how long: the terminal is
    never silent for minutes."""

    def __init__(self, what: str, every_s: float = 10.0) -> None:
        super().__init__("demo-heartbeat", every_s)
        self.what = what
        self.t0 = time.perf_counter()

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            print(f"  ... still {self.what} ({time.perf_counter() - self.t0:.0f} s)", flush=True)


def ensure_campaign(folder: Path, *, quick: bool, seed: int) -> Path:
    """The campaign's manifest in ``folder``, generated first when missing. Generated into a
    temporary sibling folder and renamed, so an interrupted run leaves no half campaign."""
    import shutil
    import tempfile

    manifest = folder / "campaign.toml"
    if manifest.is_file():
        say(f"using the campaign in {folder}")
        return manifest
    from flightid.flightsim.campaign import generate_campaign

    say(f"generating the {'quick ' if quick else ''}synthetic campaign (seed {seed}) into {folder} ...")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))
    try:
        t0 = time.perf_counter()
        with Heartbeat("designing, flying and writing the records"):
            summary = generate_campaign(tmp, seed=seed, quick=quick, fmt="csv")
        shutil.rmtree(folder, ignore_errors=True)
        tmp.rename(folder)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    say(f"  {summary.n_records} records, test points {', '.join(summary.test_points)} "
        f"({time.perf_counter() - t0:.0f} s)")
    return manifest


def campaign_files(root: Path) -> dict[str, Path]:
    """Campaign-relative path -> file, everything the upload needs (not the truth)."""
    return {p.relative_to(root).as_posix(): p for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != TRUTH and not p.name.startswith(".")}


def ensure_uploaded(state: Any, manifest: Path) -> int:
    """The id of the stored campaign of these files: uploaded now, or found (same files)."""
    from flightid.api.services.campaigns import upload_campaign

    files = campaign_files(manifest.parent)
    size_mb = sum(p.stat().st_size for p in files.values()) / 1e6
    say(f"storing the campaign ({len(files)} files, {size_mb:.0f} MB) in {state.settings.data_dir} ...")
    handles = [(rel, open(p, "rb")) for rel, p in files.items()]
    try:
        with state.factory() as session, Heartbeat("checking and storing the files"):
            status, out = upload_campaign(state, session, handles, None)
    finally:
        for _, fh in handles:
            fh.close()
    say(f"campaign {out.id} ({out.name!r}): {out.n_records} records"
        + (" (stored now)" if out.created else " (stored before: same files)"))
    return out.id


class ProgressPrinter(_Background):
    """Prints the job's stage and progress (read from the database, as the dashboard does)
    whenever the stage changes, from a thread, while the job runs in this process."""

    def __init__(self, factory: Any, job_id: int, every_s: float = 1.0) -> None:
        super().__init__("demo-progress", every_s)
        self.factory, self.job_id = factory, job_id

    def _run(self) -> None:
        from flightid.db import models
        from flightid.db.session import read_session

        last = None
        while not self._stop.wait(self.every_s):
            with read_session(self.factory) as session:
                job = session.get(models.Job, self.job_id)
                now = (job.stage, round(job.progress * 100)) if job else None
            if now and now != last and job is not None and job.status == "running":
                print(f"  [{now[1]:3d} %] {now[0]}", flush=True)
                last = now


def run_pipeline_job(app: Any, campaign_id: int) -> Any:
    """Create (or reuse) the campaign's pipeline job and run it here; returns the final job row."""
    from sqlalchemy import select

    from flightid.api.app import run_queued
    from flightid.api.auth.accounts import Principal, principal
    from flightid.api.schemas import JobCreate
    from flightid.api.services.jobs import create_job
    from flightid.db import models
    from flightid.db.session import read_session

    state = app.state.flightid
    with state.factory() as session:
        # the demo's pipeline is the first admin's job (the local admin without accounts), so
        # that a reviewer other than the admin decides on its point models
        admin = session.scalar(select(models.User).where(models.User.role == "admin")
                               .order_by(models.User.id))
        user = principal(admin, "token") if admin is not None else Principal("local", "admin")
        status, job, _ = create_job(state, session, JobCreate(kind="pipeline", campaign_id=campaign_id),
                                    user)
    if job.status == "succeeded":
        say(f"pipeline job {job.id} finished before: reusing its result (same inputs and parameters)")
    else:
        say(f"running pipeline job {job.id} (progress below; the dashboard shows it too) ...")
        t0 = time.perf_counter()
        try:
            with ProgressPrinter(state.factory, job.id):
                ran = run_queued(app, job.id)
        except KeyboardInterrupt:
            # give the attempt back: the next `flightid demo` (or the served worker) runs it again
            from flightid.jobs import queue
            queue.recover(state.factory, workers=["inline"], penalty=False)
            raise
        if not ran:
            say(f"job {job.id} was not queued any more (another process runs it?)")
        say(f"  pipeline job {job.id} done in {time.perf_counter() - t0:.0f} s")
    with read_session(state.factory) as session:
        return session.get(models.Job, job.id)


def pipeline_summary(results: dict[str, Any]) -> str:
    """The library's summary (``flightid.pipeline.summary``) of a results.json; a short count
    of what is in it when this version's pipeline has none."""
    try:
        from flightid.pipeline import summary
    except ImportError:
        pms = results.get("point_models", [])
        lines = [f"{len(pms)} point models:"]
        lines += [f"  {pm.get('test_point')} {pm.get('loading', '')} {pm.get('axis')}: J_ave {pm.get('j_ave')}"
                  for pm in pms]
        return "\n".join(lines)
    return str(summary(results))


def cmd_demo(args: argparse.Namespace) -> int:
    import json

    from flightid.api.app import create_app
    from flightid.api.settings import Settings
    from flightid.errors import FlightIdError

    root = Path(args.dir).resolve()
    manifest = ensure_campaign(root / ("campaign-quick" if args.quick else "campaign"), quick=args.quick, seed=args.seed)
    settings = Settings(data_dir=root / "data", workers=args.workers, host=args.host, port=args.port)
    app = create_app(settings)
    state = app.state.flightid
    from flightid.cli.serve import banner
    print(banner(False, state.initial_admin_token), file=sys.stderr, flush=True)
    campaign_id = ensure_uploaded(state, manifest)
    job = run_pipeline_job(app, campaign_id)
    if job.status != "succeeded":
        err = job.error or {}
        tail = "".join((job.log or "").splitlines(keepends=True)[-15:])
        print(f"--- end of the log of job {job.id} ---\n{tail}---", file=sys.stderr)
        raise FlightIdError(str(err.get("code", "job_failed")), f"pipeline job {job.id} {job.status}: "
                            f"{err.get('detail', '')}")
    results = json.loads(Path(job.result_path).read_text(encoding="utf-8"))
    print(pipeline_summary(results), flush=True)
    say(f"results: {job.result_path}")
    if args.no_serve:
        state.engine.dispose()
        return 0
    import uvicorn

    url = f"http://{args.host}:{args.port}/"
    say(f"dashboard at {url}  (REST API {url}api, OpenAPI {url}docs; Ctrl-C stops)")
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning")
    return 0

