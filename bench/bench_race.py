"""A race: flightid's spectra against a straightforward scipy.signal.csd baseline.

Records: three 90 s closed-loop pitch sweeps at 64 Hz of a known plant with exact truth q/de
(``tests/unit/spectral/race.py``: short period with a 47 ms delay, pitch-rate feedback, gusts and
sensor noise), written as CSV sweep records and read back, so every tool sees the same samples.
Errors against the exact q/de on the 300-point log grid of the project: rms magnitude error (dB)
and phase error (deg) over 0.5-15 rad/s, and the rms magnitude error over 0.5-2 rad/s.

Rows:

* flightid composite (5 windows, ends padded as for sweeps), ``direct`` (H1 of q/de) and ``jio``
  (reference dlon), called as a library: compute s on the first call in a fresh process and
  warm (best of ``REPEATS`` after it); process s = the whole child process (start, imports,
  reading the records, one call) measured from outside;
* the same from the command line (``flightid frequency-response --json``): process s only;
* scipy.signal.csd / welch with one fixed window (Hann, 80 % overlap, per record, averaged
  over the records by segment count, H1 = P_xy / P_xx interpolated from its FFT bins onto the
  grid; window 31.8 s, the middle of flightid's five); the same composite rule is not applied;
* peers (pyAircraftIden's ``AircraftIden``) only where installed.

Every time is the median of ``RUNS`` fresh processes; compute times as wall and as the process's
CPU time (the steadier figure when other jobs share the cores). One BLAS thread (OPENBLAS_NUM_THREADS=1
unless set), since the 2 cores are shared. The roofline: multiply-adds of the spectral step
(the DFT-matrix products and the X^H X products) per warm second against the machine's peak,
measured with a 2000 x 2000 float64 matmul, both per CPU second.

Run: /work/main/.venv/bin/python bench/bench_race.py [runs]
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
BACKEND = Path(os.environ.get("FLIGHTID_BACKEND", ROOT / "backend"))
"""The engine raced: this checkout's, or another's (``FLIGHTID_BACKEND``, e.g. an exported older
commit for before/after figures)."""
SPECTRAL_TESTS = ROOT / "tests" / "unit" / "spectral"
REPEATS = 5
RUNS = 5
BAND = (0.3, 20.0)
BASELINE_WINDOW_S = 31.8


def write_records(folder: Path) -> list[Path]:
    """The race records as CSV sweep records in ``folder``."""
    import numpy as np

    sys.path.insert(0, str(SPECTRAL_TESTS))
    from race import race_records
    from synth import DT_S

    from flightid.io.records import Record, write_record

    paths = []
    for k, ch in enumerate(race_records()):
        t = np.arange(ch["q"].size) * DT_S
        rec = Record(f"race_{k + 1}", t, ch, {"dlon": "in", "de": "deg", "q": "deg/s"},
                     {"maneuver": "sweep", "axis": "pitch", "excited_input": "dlon"})
        paths.append(folder / f"race_{k + 1}.csv")
        write_record(rec, paths[-1])
    return paths


def errors(freq_radps, h) -> dict[str, float]:
    """rms dB and deg over 0.5-15 rad/s, rms dB over 0.5-2 rad/s, against the exact q/de."""
    import numpy as np

    sys.path.insert(0, str(SPECTRAL_TESTS))
    from race import truth_q_de

    w, h = np.asarray(freq_radps), np.asarray(h)
    ratio = h / truth_q_de(w)
    db, deg = 20 * np.log10(np.abs(ratio)), np.degrees(np.angle(ratio))
    m, lo = (w >= 0.5) & (w <= 15.0), (w >= 0.5) & (w <= 2.0)
    return {"rms_db": float(np.sqrt(np.mean(db[m] ** 2))),
            "rms_deg": float(np.sqrt(np.mean(deg[m] ** 2))),
            "low_db": float(np.sqrt(np.mean(db[lo] ** 2)))}


def spectral_mac(spectra) -> float:
    """Multiply-adds of the spectral step: per window two real (n_f x n_up) (n_up x K n_ch)
    products and n_f complex (n_ch x K) (K x n_ch) products (4 real multiply-adds each)."""
    total = 0.0
    for s in spectra:
        n_f, n_ch = int(s.valid.sum()), len(s.channels)
        L = int(round(s.window_s * 64.0))
        total += 2.0 * n_f * ((L + 1) // 2) * s.K * n_ch + 4.0 * n_f * n_ch * n_ch * s.K
    return total


def child_flightid(method: str, files: list[str]) -> dict:
    """One fresh process: read the records, first call, warm calls."""
    from flightid.io.records import read_records
    from flightid.spectral import flowpath_spectra, frequency_responses

    records = [r for f in files for r in read_records(f)]
    refs = ["dlon"] if method == "jio" else None

    def call():
        return frequency_responses(records, None, ["de"], ["q"], references=refs, method=method)

    t0, c0 = time.perf_counter(), time.process_time()
    r = call()[("q", "de")]
    first, cpu_first = time.perf_counter() - t0, time.process_time() - c0
    warm, cpu_warm = _best(call)
    names = ["de", "q"] + (refs or [])
    spectra = flowpath_spectra(records, None, names, band_radps=BAND)
    return {"first": first, "warm": warm, "cpu_first": cpu_first, "cpu_warm": cpu_warm,
            "mac": spectral_mac(spectra), **_response(r.freq_radps, r.response)}


def child_csd(files: list[str]) -> dict:
    """The baseline: scipy.signal csd/welch on one fixed window, H1 interpolated onto the grid."""
    import numpy as np
    from scipy import signal

    from flightid.io.records import read_records
    from flightid.spectral.spectra import log_grid

    records = [r for f in files for r in read_records(f)]

    def call():
        pxy, pxx, k_total = 0.0, 0.0, 0
        for rec in records:
            fs = rec.sample_rate_hz
            L = int(round(BASELINE_WINDOW_S * fs))
            step = int(round(0.2 * L))
            k = (rec.n_samples - L) // step + 1
            kw = dict(fs=fs, window="hann", nperseg=L, noverlap=L - step, detrend="constant")
            f, gxy = signal.csd(rec["de"], rec["q"], **kw)
            _, gxx = signal.welch(rec["de"], **kw)
            pxy, pxx, k_total = pxy + k * gxy, pxx + k * gxx, k_total + k
        h = pxy / pxx
        w = 2 * np.pi * f
        grid = log_grid(BAND)
        return grid, np.interp(grid, w, h.real) + 1j * np.interp(grid, w, h.imag)

    t0, c0 = time.perf_counter(), time.process_time()
    grid, h = call()
    first, cpu_first = time.perf_counter() - t0, time.process_time() - c0
    warm, cpu_warm = _best(call)
    return {"first": first, "warm": warm, "cpu_first": cpu_first, "cpu_warm": cpu_warm,
            **_response(grid, h)}


def _response(freq_radps, h) -> dict:
    """The response for the parent, which scores it (the truth needs scipy.signal, which the
    child must not import: it is part of what the process time measures)."""
    return {"freq_radps": list(map(float, freq_radps)), "re": list(map(float, h.real)),
            "im": list(map(float, h.imag))}


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _best(fn) -> tuple[float, float]:
    """(best wall s, CPU s of that run) of ``REPEATS`` calls."""
    runs = []
    for _ in range(REPEATS):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        runs.append((time.perf_counter() - t0, time.process_time() - c0))
    return min(runs)


def peak_mac_per_s() -> float:
    """Float64 multiply-adds per CPU second of a 2000 x 2000 matmul (best of 3)."""
    import numpy as np

    a = np.random.default_rng(0).standard_normal((2000, 2000))
    a @ a
    best = min(_best_cpu(lambda: a @ a) for _ in range(3))
    return 2000.0**3 / best


def _best_cpu(fn) -> float:
    c0 = time.process_time()
    fn()
    return time.process_time() - c0


def timed_process(cmd: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s user + system, stdout) of one child process, from outside."""
    import resource

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=os.environ.copy())
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return dt, cpu, out.stdout


def run_child(args: list[str]) -> tuple[float, dict]:
    """(process wall s, the child's JSON with the response replaced by its errors and the
    process CPU s as ``process_cpu``)."""
    import numpy as np

    dt, cpu, stdout = timed_process([sys.executable, __file__, *args])
    r = json.loads(stdout.strip().splitlines()[-1])
    h = np.asarray(r.pop("re")) + 1j * np.asarray(r.pop("im"))
    return dt, {**r, **errors(r.pop("freq_radps"), h), "process_cpu": cpu}


def run_cli(files: list[str], out: Path) -> tuple[float, dict]:
    dt, cpu, _ = timed_process([sys.executable, "-m", "flightid", "frequency-response", *files,
                                "--input", "de", "--output", "q", "--method", "direct",
                                "--json", str(out)])
    r = json.loads(out.read_text())["responses"][0]
    import numpy as np

    h = np.asarray(r["response"]["re"]) + 1j * np.asarray(r["response"]["im"])
    return dt, {**errors(r["freq_radps"], h), "process_cpu": cpu}


START_COMMANDS = {
    "import flightid": ["-c", "import flightid"],
    "import flightid.cli": ["-c", "import flightid.cli"],
    "flightid --help": ["-m", "flightid", "--help"],
    "flightid inspect (one race record)": ["-m", "flightid", "inspect", "{record}"],
}
"""Whole processes whose start the command line pays (targets: --help and inspect
under 0.3 s)."""


def start_times(record: str, n_runs: int) -> list[tuple[str, float, float]]:
    """(what, median wall s, median CPU s) of each of :data:`START_COMMANDS`, plus the bare
    interpreter for reference."""
    rows = []
    cmds = {"python -c pass (the interpreter alone)": ["-c", "pass"], **START_COMMANDS}
    for what, args in cmds.items():
        runs = [timed_process([sys.executable, *[a.format(record=record) for a in args]])[:2]
                for _ in range(n_runs)]
        rows.append((what, statistics.median(r[0] for r in runs),
                     statistics.median(r[1] for r in runs)))
    return rows


def median_rows(runs: list[tuple[float, dict]]) -> dict:
    keys = [k for k, v in runs[0][1].items() if isinstance(v, (int, float))]
    row = {k: statistics.median(r[1][k] for r in runs) for k in keys}
    row["process"] = statistics.median(r[0] for r in runs)
    return row


def main(n_runs: int) -> None:
    env_path = os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")])
    os.environ["PYTHONPATH"] = env_path.rstrip(os.pathsep)
    sys.path.insert(0, str(BACKEND))
    with tempfile.TemporaryDirectory() as tmp:
        files = [str(p) for p in write_records(Path(tmp))]
        rows = {
            "flightid composite direct, library": median_rows(
                [run_child(["--child", "direct", *files]) for _ in range(n_runs)]),
            "flightid composite JIO, library": median_rows(
                [run_child(["--child", "jio", *files]) for _ in range(n_runs)]),
            "flightid composite direct, command line": median_rows(
                [run_cli(files, Path(tmp) / "out.json") for _ in range(n_runs)]),
            f"scipy.signal.csd, one {BASELINE_WINDOW_S} s window": median_rows(
                [run_child(["--child", "csd", *files]) for _ in range(n_runs)]),
        }
        starts = start_times(files[0], n_runs)
        try:
            import AircraftIden  # noqa: F401
            print("pyAircraftIden is installed but not raced yet", file=sys.stderr)
        except ImportError:
            pass
    peak = peak_mac_per_s()
    head = ("| tool | compute s warm | compute s first | CPU s warm | CPU s first | process s "
            "| process CPU s | rms dB | rms deg | 0.5-2 rad/s dB |")
    lines = [head, "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, r in rows.items():
        t = " | ".join(f"{r[k]:.4f}" if k in r else "-"
                       for k in ("warm", "first", "cpu_warm", "cpu_first"))
        lines.append(f"| {name} | {t} | {r['process']:.3f} | {r['process_cpu']:.3f} | "
                     f"{r['rms_db']:.3f} | {r['rms_deg']:.2f} | {r['low_db']:.3f} |")
    start = ["| process | wall s (median) | CPU s (median) |", "| --- | ---: | ---: |"]
    start += [f"| {what} | {wall:.3f} | {cpu:.3f} |" for what, wall, cpu in starts]
    lib = rows["flightid composite direct, library"]
    achieved = lib["mac"] / lib["cpu_warm"]
    roof = (f"Roofline (direct, spectral step only counted): {lib['mac'] / 1e6:.1f} M multiply-adds "
            f"in {lib['cpu_warm'] * 1e3:.1f} ms CPU warm (the whole call) = {achieved / 1e9:.2f} G/s "
            f"against a measured float64 matmul peak of {peak / 1e9:.2f} G/s per CPU second "
            f"({100 * achieved / peak:.0f} %).")
    load = os.getloadavg()[0]
    note = (f"Three 90 s closed-loop pitch sweeps at 64 Hz with exact truth q/de "
            f"(tests/unit/spectral/race.py), medians of {n_runs} fresh processes, "
            f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, on {os.cpu_count()} cores "
            f"(load average {load:.2f}, shared).")
    text = "\n".join(lines)
    start_text = "\n".join(start)
    print(text)
    print(roof)
    print(start_text)
    out = ROOT / "bench" / "out"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_race.md").write_text(
        f"## Race: flightid against scipy.signal.csd\n\n{note}\n\n{text}\n\n{roof}\n\n"
        f"Start of the command line and of the imports (whole processes, engine {BACKEND.parent.name}/{BACKEND.name}):\n\n"
        f"{start_text}\n",
        encoding="utf-8")
    print(f"written {out / 'bench_race.md'}")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        mode, files = sys.argv[2], sys.argv[3:]
        result = child_csd(files) if mode == "csd" else child_flightid(mode, files)
        print(json.dumps(result))
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else RUNS)
