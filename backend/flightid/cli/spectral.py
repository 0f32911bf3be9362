"""`flightid frequency-response`: composite / conditioned / JIO responses from records (issue 4)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import add_read_options, command, read_options


@command
def _register_frequency_response(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "frequency-response", help="composite frequency responses from flight records",
        description="Read flight-record files (CSV or HDF5, any number of records), analyse them "
        "together (segments never cross a record joint) and compute the composite frequency "
        "response of each --output to each --input (5 Hann windows, 80 %% overlap, docs/method.md "
        "§2-5). Method: direct (SISO per input), conditioned (MISO on all inputs), jio (needs "
        "--reference: pilot or injected signals outside the loop), or auto (jio when there are "
        "at least as many references as inputs, else the input-correlation rule). Prints a "
        "summary per response; --json writes freq_radps, mag_db, phase_deg, coherence, "
        "random_error and the complex response per response. Exit 2 on a bad file or a missing "
        "channel.")
    p.add_argument("files", nargs="+", metavar="FILE", help="record file (.csv, .h5)")
    p.add_argument("--input", action="append", required=True, metavar="NAME",
                   help="input channel (a surface, e.g. de); repeat for several")
    p.add_argument("--output", action="append", required=True, metavar="NAME",
                   help="output channel (e.g. q); repeat for several")
    p.add_argument("--reference", action="append", default=[], metavar="NAME",
                   help="JIO reference channel (e.g. dlon); repeat for several")
    p.add_argument("--method", choices=("auto", "direct", "conditioned", "jio"), default="auto")
    p.add_argument("--band", default="0.3:20", metavar="LO:HI",
                   help="analysis band in rad/s (default 0.3:20)")
    p.add_argument("--pad-ends", action=argparse.BooleanOptionalAction, default=None,
                   help="hold the records at their trim values half a window past each end and "
                        "use the whole record as the longest window (default: when every record "
                        "is a sweep by its metadata)")
    p.add_argument("--json", metavar="OUT", help="write the responses as JSON to OUT ('-': stdout)")
    add_read_options(p)
    p.set_defaults(handler=cmd_frequency_response)


def _band(text: str) -> tuple[float, float]:
    from flightid.errors import FlightIdError

    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise FlightIdError("bad_band", f"--band must be LO:HI in rad/s, got {text!r}",
                            field="band") from None
    if not (0.0 < lo < hi):
        raise FlightIdError("bad_band", f"--band needs 0 < LO < HI, got {text!r}", field="band")
    return lo, hi


def cmd_frequency_response(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    import numpy as np

    from flightid.errors import FlightIdError
    from flightid.io.records import atomic_write, read_records
    from flightid.spectral import frequency_responses

    band = _band(args.band)
    opts = read_options(args)
    records, names = [], []
    for file in args.files:
        for rec in read_records(file, mapping=opts["mapping"], units=opts["units"]):
            records.append(rec)
            names.append((file, rec.name))
    needed = list(dict.fromkeys(args.input + args.output + args.reference))
    for rec, (file, name) in zip(records, names):
        for ch in needed:
            if ch not in rec:
                raise FlightIdError("missing_channel",
                                    f"record {name!r} has no channel {ch!r} (it has "
                                    f"{', '.join(sorted(rec.channels))})", file=file, channel=ch)
    res = frequency_responses(records, None, args.input, args.output,
                              references=args.reference or None, method=args.method,
                              band_radps=band, pad_ends=args.pad_ends)
    out = {
        "files": list(args.files), "records": [n for _, n in names],
        "inputs": args.input, "outputs": args.output, "references": args.reference,
        "method_requested": args.method, "band_radps": list(band), "responses": [],
    }
    for (y, x), r in res.items():
        out["responses"].append({
            "input": x, "output": y, "input_unit": r.input_unit, "output_unit": r.output_unit,
            "method": r.method, "coherence_method": r.coherence_method,
            "conditioned_on": list(r.conditioned_on), "windows_s": list(r.windows_s),
            "freq_radps": r.freq_radps.tolist(), "mag_db": r.mag_db.tolist(),
            "phase_deg": r.phase_deg.tolist(), "coherence": r.coherence.tolist(),
            "random_error": r.random_error.tolist(), "flagged": r.flagged.tolist(),
            "response": {"re": r.response.real.tolist(), "im": r.response.imag.tolist()},
        })
    if args.json:
        text = json.dumps(out, indent=1)
        if args.json == "-":
            print(text)
        else:
            atomic_write(Path(args.json), lambda tmp: tmp.write_text(text, encoding="utf-8"))
    if args.json != "-":
        print(f"{len(records)} record(s) from {len(args.files)} file(s), band {band[0]:g}-{band[1]:g}"
              f" rad/s, windows {', '.join(f'{t:.1f}' for t in next(iter(res.values())).windows_s)} s")
        for r in out["responses"]:
            coh = np.asarray(r["coherence"])
            good = np.asarray(r["freq_radps"])[coh >= 0.6]
            span = f"{good.min():.2f}-{good.max():.2f} rad/s" if good.size else "none"
            unit = f" [{r['output_unit']}/{r['input_unit']}]" if r["output_unit"] else ""
            print(f"  {r['output']}/{r['input']}{unit}: {r['method']} ({r['coherence_method']}), "
                  f"{len(r['freq_radps'])} points {r['freq_radps'][0]:.2f}-{r['freq_radps'][-1]:.2f}"
                  f" rad/s, coherence >= 0.6 over {span}, mean {coh.mean():.2f}")
        if args.json:
            print(f"written {args.json}", file=sys.stderr)
    return 0
