"""Record I/O speed: CSV and HDF5 write/read of one large record; prints figures and ratios."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from _report import machine, table, write_fragment
from flightid.io.records import Record, read_csv, read_hdf5, write_csv, write_hdf5


def main(n_samples: int = 100_000, n_channels: int = 30) -> None:
    rng = np.random.default_rng(0)
    t = np.arange(n_samples) / 1000.0
    rec = Record("big", t, {f"x{i}": rng.standard_normal(n_samples) for i in range(n_channels)},
                 {f"x{i}": "-" for i in range(n_channels)})
    with tempfile.TemporaryDirectory() as d:
        figures = {}
        for label, write, read, name in (("csv", lambda p: write_csv(rec, p), read_csv, "big.csv"),
                                         ("hdf5", lambda p: write_hdf5([rec], p), read_hdf5, "big.h5")):
            path = Path(d) / name
            t0 = time.perf_counter()
            write(path)
            t1 = time.perf_counter()
            read(path)
            t2 = time.perf_counter()
            size_mb = path.stat().st_size / 1e6
            figures[label] = (t1 - t0, t2 - t1, size_mb)
            print(f"{label:5s} {size_mb:7.1f} MB  write {t1 - t0:6.2f} s  read {t2 - t1:6.2f} s "
                  f"({size_mb / (t2 - t1):6.1f} MB/s)")
        print(f"{n_samples} samples x {n_channels + 1} columns; CSV/HDF5 read time ratio "
              f"{figures['csv'][1] / figures['hdf5'][1]:.0f}")
    rows = [(k, f"{mb:.1f}", f"{w:.2f}", f"{r:.2f}", f"{mb / r:.1f}") for k, (w, r, mb) in figures.items()]
    write_fragment("bench_io", "## Record I/O: CSV and HDF5\n\n"
                   f"Write and read of one record of {n_samples} samples x {n_channels + 1} columns "
                   f"(`flightid.io.records`); CSV/HDF5 read time ratio "
                   f"{figures['csv'][1] / figures['hdf5'][1]:.0f}. Machine: {machine()}.\n\n"
                   + table(("format", "size (MB)", "write (s)", "read (s)", "read (MB/s)"), rows))


if __name__ == "__main__":
    main()
