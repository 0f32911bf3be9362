"""Time to compute every frequency response of one test point, and a straightforward baseline.

The quick campaign's TP3: all 10 sweep records (150 s at 64 Hz), longitudinal references
(dlon, df_inj), surfaces (de, df) and outputs q, alpha, az, ax, theta, udot, wdot; lateral
references (dlat, dped, dh_inj), surfaces (da, dh, dr) and outputs p, r, ay, beta, phi, vdot.
One "test point" = for both axes: the spectral matrices of all channels for the 5 windows on the
300-point log grid (flightid.spectral.flowpath_spectra, sweeps: ends padded, the longest window
the whole record, as the pipeline does), the composite JIO responses with their
window-wise responses (keep_windows) and the composite direct responses (the dashboard's
overlays): 2 x 7 + 3 x 6 = 32 JIO pairs, as many direct, 5 windows each.

Baseline: the same spectral matrices by per-window, per-record, per-channel-pair
``scipy.signal.csd`` loops on the same padded records (same symmetric Hann window, 80 % overlap,
detrend='constant', one-sided density), interpolated from each window's FFT bins onto the same
log grid, then the same
conditioning / composite / JIO code. The ratio compares the spectral step, where the time goes.

Growth with record length: the records are cut to half or tiled 2x, 4x (a record joint every
150 s inside a tiled record, irrelevant for timing).

Times: wall-clock (perf_counter) and the process CPU time of the same run. Warm: best of
``repeats`` after one untimed call, so the window DFT matrices (``spectra.half_dft``, an
lru_cache) are built. Cold: the first call in a fresh process (``--cold``: one subprocess per
measurement, records read before the clock starts), so the matrices are built inside the timed
call and the process touches its memory for the first time; ``repeats`` processes, each printed,
and the best. The machine has 2 cores shared by other jobs, so the CPU time is the steadier
figure (the load average is printed); one BLAS thread (OPENBLAS_NUM_THREADS=1, set here unless
given) is faster than two on a loaded machine.

Run: /work/main/.venv/bin/python bench/bench_spectral.py [repeats]
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from scipy import signal

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from flightid.io.records import read_records  # noqa: E402
from flightid.spectral import flowpath_spectra, responses_from_spectra  # noqa: E402
from flightid.spectral.composite import window_lengths  # noqa: E402
from flightid.spectral.spectra import (  # noqa: E402
    SpectralMatrix,
    log_grid,
    padded,
    welch_equivalent_averages,
    window_samples,
)

AXES = {
    "longitudinal": (("de", "df"), ("q", "alpha", "az", "ax", "theta", "udot", "wdot"),
                     ("dlon", "df_inj"), ("dlon", "df_inj")),
    "lateral": (("da", "dh", "dr"), ("p", "r", "ay", "beta", "phi", "vdot"),
                ("dlat", "dped", "dh_inj"), ("dlat", "dped", "dh_inj")),
}
BAND = (0.3, 20.0)


def one_point(records_by_axis: dict, spectra_fn) -> int:
    """All responses of one test point; returns the number of composite responses."""
    n = 0
    for axis, (inputs, outputs, refs, _) in AXES.items():
        recs = records_by_axis[axis]
        spectra = spectra_fn(recs, list(inputs + outputs + refs))
        jio = responses_from_spectra(spectra, inputs, outputs, references=refs, method="jio",
                                     keep_windows=True)
        direct = responses_from_spectra(spectra, inputs, outputs, method="direct")
        n += len(jio) + len(direct)
    return n


def ours(recs: list[dict], names: list[str]) -> list[SpectralMatrix]:
    return flowpath_spectra(recs, DT, names, band_radps=BAND, pad_ends=True)


def baseline(recs: list[dict], names: list[str]) -> list[SpectralMatrix]:
    """Per-window scipy.signal.csd loops over records and channel pairs, interpolated to the grid."""
    grid = log_grid(BAND)
    lengths = [len(r[names[0]]) * DT for r in recs]
    out = []
    for t_win in window_lengths(lengths, BAND, padded=True):
        L = int(round(t_win / DT))
        step = max(1, int(round(0.2 * L)))
        win = window_samples("hann", L)
        G = np.zeros((grid.size, len(names), len(names)), complex)
        K, K_eq = 0, 0.0
        for rec in recs:
            x = padded(np.stack([rec[n] for n in names], 1), L // 2, int(round(1.0 / DT)))
            r = dict(zip(names, x.T))
            k_i = (len(r[names[0]]) - L) // step + 1
            for i, a in enumerate(names):
                for j in range(i, len(names)):
                    f, p = signal.csd(r[a], r[names[j]], fs=1.0 / DT, window=win, nperseg=L,
                                      noverlap=L - step, detrend="constant")
                    w = 2 * np.pi * f
                    g = np.interp(grid, w, p.real) + 1j * np.interp(grid, w, p.imag)
                    G[:, i, j] += k_i * g
            K += k_i
            K_eq += welch_equivalent_averages(win, step, k_i)
        G /= K
        iu = np.triu_indices(len(names), 1)
        G[:, iu[1], iu[0]] = np.conj(G[:, iu[0], iu[1]])
        valid = (grid >= 4 * np.pi / (L * DT)) & (grid <= BAND[1])
        out.append(SpectralMatrix(grid, L * DT, G, tuple(names), K, K_eq, valid))
    return out


def timed(fn, repeats: int) -> tuple[float, float, int]:
    """(best wall s, CPU s of that run, fn's result)."""
    best, cpu, n = np.inf, np.inf, 0
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        n = fn()
        t, c = time.perf_counter() - t0, time.process_time() - c0
        if t < best:
            best, cpu = t, c
    return best, cpu, n


def load_point() -> tuple[list, dict]:
    """TP3's sweep records and, per axis, their channels as dicts (sets ``DT``)."""
    global DT
    from conftest import campaign_dir

    records = [r for f in sorted(campaign_dir().glob("tp3_sweep_*.csv")) for r in read_records(f)]
    DT = records[0].dt_s
    by_axis = {ax: [dict(r.channels) for r in records if r.metadata["excited_input"] in ex]
               for ax, (_, _, _, ex) in AXES.items()}
    return records, by_axis


def cold() -> None:
    """``--cold``: time the first call of one point in this (fresh) process; prints wall, cpu."""
    _, by_axis = load_point()
    t, c, _ = timed(lambda: one_point(by_axis, ours), 1)
    print(f"{t!r} {c!r}")


def cold_in_subprocesses(n: int) -> list[tuple[float, float]]:
    """(wall s, cpu s) of the first call of one point, each in its own fresh process."""
    out = []
    for _ in range(n):
        r = subprocess.run([sys.executable, __file__, "--cold"], capture_output=True, text=True,
                           check=True, env=os.environ.copy())
        t, c = r.stdout.split()[-2:]
        out.append((float(t), float(c)))
    return out


def main(repeats: int = 3) -> None:
    records, by_axis = load_point()
    print(f"TP3: {len(records)} sweep records of {records[0].duration_s:.0f} s at "
          f"{records[0].sample_rate_hz:.0f} Hz; {BAND[0]}-{BAND[1]} rad/s, 300-point grid, 5 windows")
    print(f"BLAS threads {os.environ['OPENBLAS_NUM_THREADS']}; load average "
          f"{os.getloadavg()[0]:.2f}; times: wall (cpu) s")
    colds = cold_in_subprocesses(repeats)
    t_cold, c_cold = min(colds)
    print("one point, cold (first call in a fresh process, DFT matrices built): "
          + ", ".join(f"{t:.3f} ({c:.3f})" for t, c in colds))
    print(f"ours: warm, best of {repeats} with the DFT matrices cached, and cold (best process);"
          f" baseline: best of {repeats} (one run for the tiled records)")
    print(" record length   ours (warm)     baseline csd        ratio wall (cpu)   responses")
    md = ["| record length s | flightid s (CPU s) | scipy.signal.csd loops s (CPU s) | ratio (CPU) "
          "| responses |", "| ---: | ---: | ---: | ---: | ---: |"]
    for factor in (0.5, 1.0, 2.0, 4.0):
        def scaled(recs: list[dict]) -> list[dict]:
            if factor < 1:
                return [{k: v[: int(len(v) * factor)] for k, v in r.items()} for r in recs]
            return [{k: np.tile(v, int(factor)) for k, v in r.items()} for r in recs]

        data = {ax: scaled(recs) for ax, recs in by_axis.items()}
        one_point(data, ours)  # builds this record length's DFT matrices
        t_ours, c_ours, n = timed(lambda: one_point(data, ours), repeats)
        t_base, c_base, _ = timed(lambda: one_point(data, baseline), 1 if factor > 1 else repeats)
        t_rec = len(data['lateral'][0]['p']) * DT
        print(f" {t_rec:8.1f} s     {t_ours:6.3f} ({c_ours:5.3f})   {t_base:7.2f} ({c_base:6.2f})"
              f"     {t_base / t_ours:5.1f}x ({c_base / c_ours:5.1f}x)    {n}")
        md.append(f"| {t_rec:.1f} | {t_ours:.3f} ({c_ours:.3f}) | {t_base:.2f} ({c_base:.2f}) | "
                  f"{t_base / t_ours:.1f}x ({c_base / c_ours:.1f}x) | {n} |")
        if factor == 1.0:
            md.append(f"| {t_rec:.1f}, first call | {t_cold:.3f} ({c_cold:.3f}) | {t_base:.2f} "
                      f"({c_base:.2f}) | {t_base / t_cold:.1f}x ({c_base / c_cold:.1f}x) | {n} |")
            print(f" {t_rec:8.1f} s cold {t_cold:6.3f} ({c_cold:5.3f})   {t_base:7.2f}"
                  f" ({c_base:6.2f})     {t_base / t_cold:5.1f}x ({c_base / c_cold:5.1f}x)    {n}")
    # the two spectral paths agree at the grid points where the FFT bins fall (sanity)
    recs = by_axis["longitudinal"]
    a, b = ours(recs, ["de", "q"]), baseline(recs, ["de", "q"])
    h_a = a[-1].G[:, 0, 1] / a[-1].G[:, 0, 0]
    h_b = b[-1].G[:, 0, 1] / b[-1].G[:, 0, 0]
    m = a[-1].valid
    print(f"longest window: median |q/de (ours) / q/de (csd, interpolated) - 1| = "
          f"{np.median(np.abs(h_a[m] / h_b[m] - 1)):.3f}")
    print(f"load average {os.getloadavg()[0]:.2f}")
    out = Path(__file__).resolve().parent / "out"
    out.mkdir(exist_ok=True)
    (out / "bench_spectral.md").write_text(
        "## Spectra of one test point\n\nAll responses of the quick campaign's TP3 (both axes, JIO "
        "with window-wise responses and direct, 5 windows, 300-point grid) against per-pair "
        f"scipy.signal.csd loops; warm best of {repeats}, first call in a fresh process; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.2f}.\n\n" + "\n".join(md) + "\n", encoding="utf-8")
    print(f"written {out / 'bench_spectral.md'}")


DT = 1.0 / 64.0

if __name__ == "__main__":
    if sys.argv[1:] == ["--cold"]:
        cold()
    else:
        from _report import printed_fragment

        with printed_fragment("bench_spectral", "Frequency responses of one test point",
                              "All frequency responses of the quick campaign's TP3 against a "
                              "per-window scipy.signal.csd baseline (wall (cpu) s)."):
            main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
