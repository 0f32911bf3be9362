"""`flightid simulate-campaign`: the synthetic flight-test campaign (issue 3)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command


@command
def _register_simulate_campaign(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate-campaign", help="generate the synthetic closed-loop F-16 flight-test campaign",
        description="Fly the synthetic campaign (test points TP1-TP5 at 20,000 ft heavy and TP3 "
        "light: sweeps of every input, doublets, LSS, SHSS; trim shots; validation doublets) "
        "through the truth airframe and its flight control system, and write campaign.toml, the "
        "records and truth.json (exact trims, Eq. 7/8 derivatives, modes) into OUT_DIR. "
        "Deterministic for a seed. Exit 2 on bad arguments or an error.")
    p.add_argument("out_dir", metavar="OUT_DIR", help="folder to write (created if missing)")
    p.add_argument("--seed", type=int, default=0, help="random seed (integer >= 0, default 0)")
    p.add_argument("--quick", action="store_true",
                   help="reduced campaign (TP1, TP3, TP3L; shorter sweeps) as the tests use")
    p.add_argument("--points", type=int, default=None, metavar="N",
                   help="N test points on a grid of altitudes (10,000-20,000 ft) and airspeeds (220-380 KIAS), "
                   "both loadings, one sweep per input each (instead of TP1-TP5 and TP3L), up to 400")
    p.add_argument("--format", choices=("csv", "hdf5"), default="csv", dest="fmt",
                   help="records as one CSV file each (default) or one HDF5 file")
    p.add_argument("--maneuvers", choices=("sweeps", "transient"), default="sweeps",
                   help="sweeps: the campaign above (default); transient: at every test point "
                   "20 s 3-2-1-1s and 12 s doublets in pitch, roll and yaw and the flaperon and "
                   "differential-tail injection 3-2-1-1s, in closed loop, for the transient path "
                   "(docs/method.md §T1-T8)")
    p.set_defaults(handler=cmd_simulate_campaign)


def cmd_simulate_campaign(args: argparse.Namespace) -> int:
    import time

    from flightid.errors import FlightIdError
    from flightid.flightsim.campaign import generate_campaign

    if args.seed < 0:
        raise FlightIdError("bad_argument", f"seed must be >= 0, got {args.seed}", field="seed")
    t0 = time.perf_counter()
    if args.maneuvers == "transient":
        from flightid.flightsim.transient import generate_transient_campaign

        if args.points is not None:
            raise FlightIdError("bad_argument", "--points is for the sweep campaign",
                                field="points")
        s = generate_transient_campaign(args.out_dir, seed=args.seed, quick=args.quick,
                                        fmt=args.fmt)
    else:
        s = generate_campaign(args.out_dir, seed=args.seed, quick=args.quick, fmt=args.fmt,
                              points=args.points)
    total = time.perf_counter() - t0
    kind = f"{args.points}-point grid" if args.points is not None else "quick" if args.quick else "full"
    if args.maneuvers == "transient":
        kind += " transient"
    print(f"{kind} campaign, seed {args.seed}: {s.n_records} records, test points "
          f"{', '.join(s.test_points)}")
    print(f"  manifest {s.manifest_path}")
    print(f"  truth    {s.truth_path}")
    print(f"  records  {len(s.record_files)} {args.fmt} file(s) in {s.out_dir}")
    stages = ", ".join(f"{k} {v:.1f} s" for k, v in s.timings_s.items())
    print(f"  time     {total:.1f} s ({stages})")
    sys.stdout.flush()
    return 0
