"""Shared test fixtures. Numerical tests compare with known truth within stated tolerances.

The quick synthetic campaign (issue 3) and the pipeline run on it (issue 6) are expensive, so they
are built once and kept under ``tests/artifacts/cache/`` (gitignored), keyed by a hash of the
source files that determine them: editing the generator (or the engine) builds them anew, an
unchanged tree reuses them. Builds go to a temporary folder that is renamed into place, so
concurrent test runs never see a half-written cache. Tests must treat both folders as read-only
(copy them to ``tmp_path`` before changing anything).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

# One BLAS thread in every test process and in the servers, workers and CLIs the tests start
# (they inherit the environment), as the pipeline does for itself (flightid.pipeline.fanout.
# one_blas_thread): OpenBLAS' own threads spin while they wait, and with two xdist workers on
# two cores they only take the CPU from each other. Measured on the transient and campaign unit
# tests: 31 CPU-seconds with the default two threads, 13 with one. Set before numpy loads OpenBLAS
# (which reads it once); `make test` sets it too.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

if "numpy" in sys.modules:  # loaded by a plugin before this file: limit the running pools
    from threadpoolctl import threadpool_limits

    threadpool_limits(int(os.environ["OPENBLAS_NUM_THREADS"]))

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
PACKAGE = ROOT / "backend" / "flightid"
CACHE = ROOT / "tests" / "artifacts" / "cache"
QUICK_SEED = 0

# What determines the campaign: the generator and everything it imports.
CAMPAIGN_SOURCES = ("flightsim", "physics", "io", "aircraft.py", "conventions.py", "units.py",
                    "errors.py")
# What determines the pipeline result: the engine, not the service.
ENGINE_EXCLUDED = ("api", "db", "jobs", "cli")


def _hash_sources(paths: Iterable[Path], extra: str = "") -> str:
    h = hashlib.sha256(extra.encode())
    for path in sorted(paths):
        h.update(path.relative_to(PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _py_files(names: Iterable[str]) -> list[Path]:
    files: list[Path] = []
    for name in names:
        p = PACKAGE / name
        files.extend(p.rglob("*.py") if p.is_dir() else [p])
    return files


def _cached(name: str, build) -> Path:
    """``CACHE/name``, built by ``build(tmp_dir)`` into a temporary folder and renamed into place.

    One process builds it: the others (pytest-xdist workers, a concurrent run, the prebuild
    process of ``pytest_sessionstart``) wait on ``CACHE/.name.lock`` and then read the copy it
    made, instead of computing the same thing again on the other core."""
    import fcntl

    target = CACHE / name
    if target.is_dir():
        return target
    CACHE.mkdir(parents=True, exist_ok=True)
    with open(CACHE / f".{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if target.is_dir():  # built while this process waited
            return target
        tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=CACHE))
        try:
            build(tmp)
            try:
                os.rename(tmp, target)
            except OSError:  # another run (without the lock) finished first: use its copy
                if not target.is_dir():
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    _prune(name.rsplit("-", 1)[0])
    return target


def _prune(prefix: str, keep: int = 3, min_age_s: float = 1800.0) -> None:
    """Drop all but the ``keep`` newest cached builds of ``prefix``; only builds untouched for
    ``min_age_s``, so a concurrent run still reading an older build is left alone."""
    import time

    builds = sorted((p for p in CACHE.glob(f"{prefix}-*") if p.is_dir()),
                    key=lambda p: p.stat().st_mtime, reverse=True)
    for old in builds[keep:]:
        if time.time() - old.stat().st_mtime > min_age_s:
            shutil.rmtree(old, ignore_errors=True)
            (CACHE / f".{old.name}.lock").unlink(missing_ok=True)


def campaign_dir(quick: bool = True) -> Path:
    """The synthetic campaign (``generate_campaign(quick=..., seed=0)``, CSV records), cached;
    the quick one unless ``quick=False``."""
    from flightid.flightsim.campaign import generate_campaign

    extra = f"seed={QUICK_SEED}" + ("" if quick else ",full")
    key = _hash_sources(_py_files(CAMPAIGN_SOURCES), extra)
    return _cached(f"{'quick' if quick else 'full'}-campaign-{key}",
                   lambda d: generate_campaign(d, seed=QUICK_SEED, quick=quick, fmt="csv"))


def pipeline_dir(campaign: Path, prefix: str) -> Path:
    """Output folder of ``run_pipeline`` on ``campaign`` (a campaign.toml), cached by the engine's
    sources and the campaign folder."""
    pipeline = pytest.importorskip("flightid.pipeline")
    engine = [p for p in PACKAGE.rglob("*.py")
              if p.relative_to(PACKAGE).parts[0] not in ENGINE_EXCLUDED]
    key = _hash_sources(engine, campaign.parent.name)
    return _cached(f"{prefix}-pipeline-{key}", lambda d: pipeline.run_pipeline(campaign, d))


@pytest.fixture(scope="session")
def quick_campaign() -> Path:
    """Path to the quick campaign's ``campaign.toml`` (``truth.json`` beside it). Read-only."""
    return campaign_dir() / "campaign.toml"


@pytest.fixture(scope="session")
def quick_truth(quick_campaign: Path) -> dict:
    """The quick campaign's ``truth.json``."""
    import json

    return json.loads((quick_campaign.parent / "truth.json").read_text())


@pytest.fixture(scope="session")
def quick_pipeline(quick_campaign: Path) -> Path:
    """Output folder of ``flightid.pipeline.run_pipeline`` on the quick campaign (``results.json``
    and the exports). Read-only."""
    return pipeline_dir(quick_campaign, "quick")


@pytest.fixture(scope="session")
def full_campaign() -> Path:
    """Path to the full campaign's ``campaign.toml`` (slow tests only). Read-only."""
    return campaign_dir(quick=False) / "campaign.toml"


@pytest.fixture(scope="session")
def full_pipeline(full_campaign: Path) -> Path:
    """Output folder of the pipeline on the full campaign (slow tests only). Read-only."""
    return pipeline_dir(full_campaign, "full")


@pytest.fixture(scope="session")
def full_campaign_results(full_campaign: Path, full_pipeline: Path) -> tuple[dict, dict]:
    """(results.json, truth.json) of the pipeline on the full campaign (slow tests only)."""
    import json

    return (json.loads((full_pipeline / "results.json").read_text()),
            json.loads((full_campaign.parent / "truth.json").read_text()))


@pytest.fixture(scope="session")
def quick_results(quick_pipeline: Path) -> dict:
    """The quick pipeline's ``results.json``."""
    import json

    return json.loads((quick_pipeline / "results.json").read_text())


# --- pytest-xdist (make test runs ``-n 2``; the scheduler below groups the tests) ---------------
# A worker builds its own copy of each session or module fixture. The campaign and pipeline
# fixtures above are read from the disk cache (one worker builds, the other waits on its lock), so
# both workers may use them; every other fixture wider than a test (one live service, a module's
# shared computation, the browser) puts the tests that use it into one xdist group, so that it is
# built once and its tests run on one worker in file order (the browser modules build on each
# other's state). Tests that share such a fixture are grouped transitively.
DISK_CACHED = {"quick_campaign", "quick_truth", "quick_pipeline", "quick_results", "full_campaign",
               "full_pipeline", "full_campaign_results"}
# Session fixtures that cost next to nothing: every worker makes its own.
CHEAP_SESSION = {"pg_server", "chromium_path", "tmp_path_factory", "worker_id", "testrun_uid"}
# Module fixtures that cost a second or two: each worker makes its own rather than run the
# module's many tests on one worker (the hostile corpus' one service, its short-timeout server).
CHEAP_MODULE = {"hostile", "live_short", "_dispose_engine"}


def _group_keys(item: pytest.Item) -> list[str]:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return []
    keys = []
    for name, defs in info.name2fixturedefs.items():
        if not defs or name in DISK_CACHED or name in CHEAP_SESSION or name in CHEAP_MODULE:
            continue
        fdef = defs[-1]
        if fdef.scope == "session":
            keys.append(f"{fdef.baseid or '.'}::{name}")
        elif fdef.scope in ("package", "module", "class"):
            keys.append(item.nodeid.split("::", 1)[0])
    if item.nodeid.startswith("tests/browser/"):
        keys.append("tests/browser")
    return keys


def xdist_groups(items: list[pytest.Item]) -> dict[str, str]:
    """nodeid -> group name: the tests connected through shared fixtures (union-find)."""
    parent: dict[str, str] = {}

    def find(k: str) -> str:
        while parent.setdefault(k, k) != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    item_keys = {item.nodeid: _group_keys(item) for item in items}
    for keys in item_keys.values():
        for k in keys[1:]:
            parent[find(k)] = find(keys[0])
    return {nodeid: find(keys[0]) for nodeid, keys in item_keys.items() if keys}


def _xdist_workers(config: pytest.Config) -> int:
    if not config.pluginmanager.hasplugin("xdist"):
        return 0
    return int(getattr(config.option, "numprocesses", 0) or 0) or (1 if hasattr(config, "workerinput") else 0)


QUICK = {"quick_campaign", "quick_truth", "quick_pipeline", "quick_results"}
FULL = {"full_campaign", "full_pipeline", "full_campaign_results"}


def _order(item: pytest.Item, groups: dict[str, str]) -> int:
    """Where an xdist run starts a test (longest chains first, so that no worker is left with one
    at the end; the campaign caches are built meanwhile by ``pytest_configure``'s process): the
    browser's chain (the longest one worker runs; it waits for the quick pipeline), the other
    shared-fixture groups and slow tests that need no campaign (while the other worker's wait
    lasts), those that need the quick one, every other test, and last the full campaign's."""
    names = set(getattr(item, "fixturenames", ()))
    if item.nodeid.startswith("tests/browser/"):
        return 0
    if names & FULL:
        return 4
    heavy = item.nodeid in groups or item.get_closest_marker("slow") is not None
    if heavy:
        return 2 if names & QUICK else 1
    return 3


def _groups_file(testrunuid: str) -> Path:
    return Path(tempfile.gettempdir()) / f"flightid-xdist-groups-{testrunuid}.json"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under xdist: order the tests (``_order``) and hand the groups to the controller's
    scheduler. xdist's own ``--dist loadgroup`` renames each test ``nodeid@group``, which
    pytest 9.2 no longer allows (its nodes keep the id elsewhere), so the worker writes the
    groups to a file named by the run's id and ``GroupScheduling`` reads them."""
    if not _xdist_workers(config):
        return
    import json

    for item in items:  # see SERIAL_TESTS in the Makefile
        if item.nodeid == "tests/api/test_schemathesis.py::test_every_operation_answers_as_documented":
            item.runtest = lambda: pytest.fail(  # type: ignore[method-assign]
                "under xdist schemathesis collapses its per-operation tests into this one item, which "
                "checks no operation: run tests/api/test_schemathesis.py without -n (make test does)")
    groups = xdist_groups(items)
    # a group starts where its latest test would; a stable sort keeps each group's file order
    rank: dict[str, int] = {}
    for item in items:
        if (group := groups.get(item.nodeid)) is not None:
            rank[group] = max(rank.get(group, 0), _order(item, groups))
    items.sort(key=lambda item: rank.get(groups.get(item.nodeid, ""), _order(item, groups)))
    workerinput = getattr(config, "workerinput", None)
    if workerinput is not None:
        path = _groups_file(workerinput["testrunuid"])
        tmp = path.with_name(f"{path.name}.{workerinput['workerid']}")
        tmp.write_text(json.dumps(groups))
        os.replace(tmp, path)  # every worker writes the same map: the last one stays


def _scheduler_class():
    from xdist.scheduler import LoadScopeScheduling

    class GroupScheduling(LoadScopeScheduling):
        """One work unit per group of ``xdist_groups`` (all its tests on one worker, in order),
        one per test otherwise, handed out in collection order (``_order``)."""

        def __init__(self, config: pytest.Config, log=None) -> None:
            super().__init__(config, log)
            self._groups: dict[str, str] | None = None

        def _split_scope(self, nodeid: str) -> str:
            if self._groups is None:  # called once every worker has collected
                import json

                path = _groups_file(self.config.option.testrunuid)
                self._groups = json.loads(path.read_text()) if path.exists() else {}
            return self._groups.get(nodeid, nodeid)

    return GroupScheduling


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config: pytest.Config, log):
    """The groups above are needed whatever ``--dist`` says: the browser modules share one
    service in file order."""
    config.option.loadscopereorder = False
    return _scheduler_class()(config, log)


def prebuild() -> None:
    """Build the cached campaigns and pipeline runs (quick first, then full), each under its
    lock: run by ``pytest_configure`` in the background of an xdist run of the whole suite."""
    import signal

    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(SystemExit(1)))  # run the finallys
    for quick in (True, False):
        pipeline_dir(campaign_dir(quick) / "campaign.toml", "quick" if quick else "full")


_PREBUILD: list = []


def pytest_configure(config: pytest.Config) -> None:
    """On the controller of an xdist run of the whole suite (``make test``), build the campaign
    caches in a background process while the workers collect and run the tests that need none:
    in a fresh clone they are about 100 CPU-seconds, which a worker would otherwise wait for."""
    import subprocess

    if hasattr(config, "workerinput") or not _xdist_workers(config):
        return
    import uuid

    if config.option.testrunuid is None:  # the workers' name for the groups file
        config.option.testrunuid = uuid.uuid4().hex
    if _xdist_workers(config) < 2:
        return
    if config.args_source != pytest.Config.ArgsSource.TESTPATHS or os.environ.get("FLIGHTID_TEST_NO_PREBUILD"):
        return
    code = f"import sys; sys.path.insert(0, {str(ROOT / 'tests')!r}); import conftest; conftest.prebuild()"
    _PREBUILD.append(subprocess.Popen([sys.executable, "-c", code], cwd=ROOT))


def pytest_unconfigure(config: pytest.Config) -> None:
    if not hasattr(config, "workerinput") and getattr(config.option, "testrunuid", None):
        _groups_file(config.option.testrunuid).unlink(missing_ok=True)
    for proc in _PREBUILD:
        if proc.poll() is None:  # the run ended (or stopped) before it needed the rest
            proc.terminate()
        proc.wait(60)
