"""Timings of the truth airframe: trim per point, linearization, batched state derivative.

Run: ``.venv/bin/python bench/bench_airframe.py``. Prints figures only (no assertions).
"""

from __future__ import annotations

import time

import numpy as np

from _report import machine, table, write_fragment
from flightid.aircraft import HEAVY, LIGHT
from flightid.flightsim import Airframe


def best_of(fn, repeat: int = 5, number: int = 1) -> float:  # type: ignore[no-untyped-def]
    """Best wall time (s) per call over ``repeat`` runs of ``number`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def main() -> None:
    af = {"heavy": Airframe(HEAVY), "light": Airframe(LIGHT)}
    rows = []  # (what, time per call, note) for the fragment
    points = [("heavy", k) for k in (200.0, 250.0, 300.0, 360.0, 420.0)] + [("light", 300.0)]
    print("trim (level, 20,000 ft): time per point")
    for name, kias in points:
        t = best_of(lambda: af[name].trim(20000.0, kias))
        tr = af[name].trim(20000.0, kias)
        print(f"  {name:5s} {kias:4.0f} KIAS  {t * 1e3:7.2f} ms  residual {tr.residual_max:.1e}")
        rows.append((f"trim, {name} {kias:.0f} KIAS", f"{t * 1e3:.2f} ms",
                     f"residual {tr.residual_max:.1e}"))
    tr = af["heavy"].trim(20000.0, 300.0)
    t = best_of(lambda: af["heavy"].trim(20000.0, 310.0, throttle_deg=tr.throttle_deg))
    print(f"  fixed-throttle trim (LSS point)   {t * 1e3:7.2f} ms")
    rows.append(("fixed-throttle trim (LSS point)", f"{t * 1e3:.2f} ms", ""))
    for method in ("central", "complex"):
        t = best_of(lambda: af["heavy"].linearize(tr, method=method), number=10)
        print(f"linearize ({method:7s}, 14 states + 6 controls): {t * 1e3:7.2f} ms")
        rows.append((f"linearize ({method})", f"{t * 1e3:.2f} ms", "14 states + 6 controls"))
    rng = np.random.default_rng(0)
    for n in (1, 100, 1000):
        x = tr.x0 + rng.normal(size=(n, 14)) * 0.01
        u = np.broadcast_to(tr.controls0, (n, 6))
        wind = rng.normal(size=(n, 3))
        t = best_of(lambda: af["heavy"].state_derivative(x, u, wind), number=20)
        print(f"state_derivative, batch {n:5d}: {t * 1e6:9.1f} us per call, "
              f"{n / t:12.0f} state evaluations per second")
        rows.append((f"state_derivative, batch {n}", f"{t * 1e6:.1f} us",
                     f"{n / t:.0f} state evaluations/s"))
    # the campaign's batch: 113 records, both loadings stacked into one airframe
    n = 113
    stacked = Airframe.stacked([af["heavy"]] * 90 + [af["light"]] * (n - 90))
    x = tr.x0 + rng.normal(size=(n, 14)) * 0.01
    u = np.broadcast_to(tr.controls0, (n, 6))
    wind = rng.normal(size=(n, 3))
    rates = rng.normal(size=(n, 3)) * 1e-3
    t_st = best_of(lambda: stacked.state_derivative(x, u, wind, rates), number=20)
    t_two = best_of(lambda: (af["heavy"].state_derivative(x[:90], u[:90], wind[:90], rates[:90]),
                             af["light"].state_derivative(x[90:], u[90:], wind[90:], rates[90:])),
                    number=20)
    print(f"campaign batch of {n} (heavy + light): stacked {t_st * 1e6:7.1f} us per call, "
          f"two calls by loading {t_two * 1e6:7.1f} us (ratio {t_two / t_st:.2f})")
    rows.append((f"campaign batch of {n}, loadings stacked", f"{t_st * 1e6:.1f} us",
                 f"two calls by loading {t_two * 1e6:.1f} us (ratio {t_two / t_st:.2f})"))
    write_fragment("bench_airframe", "## Truth airframe: trim, linearization, state derivative\n\n"
                   "Best wall time per call of the synthetic campaign's truth airframe (20,000 ft). "
                   f"Machine: {machine()}.\n\n" + table(("call", "time per call", "note"), rows))


if __name__ == "__main__":
    main()
