"""The whole flightid flow over REST with httpx, as a flight-test engineer's script would run it.

    FLIGHTID_TOKEN=... python examples/rest_flow.py CAMPAIGN_DIR [--base http://127.0.0.1:8000]
                                 [--out exports] [--max-j-ave 100]

The token is a reviewer's API token (``flightid users add NAME --role reviewer --token``): the
audit trail names that user. A reviewer may not decide on point models of a job they started, so
on a service where the same user ran the pipeline before, the reviews are refused (403).

1. upload the campaign folder (``campaign.toml`` and its records, zipped; ``truth.json`` is left
   out) with an ``Idempotency-Key`` derived from its content, so a re-run stores nothing twice;
2. queue the ``pipeline`` job (202 + ``Location``; 200 when the same inputs were processed
   before) and poll it, honouring ``Retry-After``, printing stage and progress;
3. review every newest point model still provisional: GET it (``ETag``), then POST the decision with ``If-Match``:
   accept when its ``J_ave`` meets the guideline (docs/method.md §8.6: J_ave <= 100), else reject;
4. build the stitched model from the accepted point models (a ``stitch`` job) and poll it;
5. download the stitched model in every export format (csv zip, json, hdf5) into ``--out``.

Start a service first: ``flightid serve --data-dir DIR`` (or ``flightid demo``). Needs only httpx.
Without ``FLIGHTID_TOKEN`` it works against ``flightid serve --no-auth`` only.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import os
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

import httpx

FINAL = ("succeeded", "failed", "cancelled")
EXPORTS = {"csv": "zip", "json": "json", "hdf5": "h5"}
J_AVE_GUIDELINE = 100.0


def zip_campaign(folder: Path) -> bytes:
    """The campaign folder as one zip (paths relative to the folder), without ``truth.json``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(folder.rglob("*")):
            if path.is_file() and path.name != "truth.json" and not path.name.startswith("."):
                zf.write(path, path.relative_to(folder).as_posix())
    return buf.getvalue()


def check(r: httpx.Response, *ok: int) -> httpx.Response:
    """Stop with the server's problem document when the status is not one of ``ok``."""
    if r.status_code not in ok:
        raise SystemExit(f"{r.request.method} {r.request.url} -> {r.status_code}: {r.text}")
    return r


def upload(client: httpx.Client, folder: Path) -> dict[str, Any]:
    body = zip_campaign(folder)
    key = "campaign-" + hashlib.sha256(body).hexdigest()[:32]  # same content -> same key -> stored once
    r = check(client.post("/api/campaigns/upload", files={"files": (f"{folder.name}.zip", body, "application/zip")},
                          headers={"Idempotency-Key": key}), 200, 201)
    campaign = r.json()
    replay = "" if campaign.get("created", True) and not r.headers.get("idempotent-replayed") else " (stored before)"
    print(f"campaign {campaign['id']} {campaign['name']!r}: {campaign['n_records']} records{replay}")
    return campaign


def wait(client: httpx.Client, location: str, what: str, timeout_s: float = 3600.0) -> dict[str, Any]:
    """Poll a job resource until it is final; print each new stage."""
    deadline = time.monotonic() + timeout_s
    last = None
    while True:
        r = check(client.get(location), 200)
        job = r.json()
        now = (job["stage"], round(100 * job["progress"]))
        if now != last:
            print(f"  {what} job {job['id']}: {job['status']:<9} [{now[1]:3d} %] {now[0]}")
            last = now
        if job["status"] in FINAL:
            if job["status"] != "succeeded":
                log = client.get(job["log_url"]).text
                raise SystemExit(f"{what} job {job['id']} {job['status']}: {job['error']}\n{log}")
            return job
        if time.monotonic() > deadline:
            raise SystemExit(f"{what} job {job['id']} did not finish in {timeout_s} s")
        time.sleep(min(float(r.headers.get("retry-after", 1)), 2.0))


def run_job(client: httpx.Client, body: dict[str, Any], path: str = "/api/jobs", intent: str = "") -> dict[str, Any]:
    """Queue a job and wait for it. The Idempotency-Key (from the request and ``intent``) makes a
    retried POST safe: the service answers it with the response it stored the first time."""
    key = "job-" + hashlib.sha256(f"{path} {sorted(body.items())!r} {intent}".encode()).hexdigest()[:32]
    r = check(client.post(path, json=body, headers={"Idempotency-Key": key}), 200, 202)
    job = r.json()
    if r.status_code == 200 or job["reused"]:
        print(f"  job {job['id']} ({job['kind']}) reused: same inputs and parameters as before")
    return wait(client, r.headers["location"], job["kind"])


def review_all(client: httpx.Client, campaign_id: int, max_j_ave: float) -> dict[str, list[int]]:
    """Accept or reject the newest version of every point model, each under its ETag."""
    decided: dict[str, list[int]] = {"accept": [], "reject": []}
    listed = check(client.get("/api/point-models", params={"campaign_id": campaign_id, "latest": True}), 200).json()
    for pm in listed:
        if pm["status"] != "provisional":  # decided before (a re-run of this script): keep it
            print(f"  point model {pm['id']} {pm['test_point']} {pm['axis']}: already {pm['status']}")
            continue
        r = check(client.get(f"/api/point-models/{pm['id']}"), 200)
        detail, etag = r.json(), r.headers["etag"]
        j_ave = detail["j_ave"]
        good = j_ave is not None and j_ave <= max_j_ave
        decision = "accept" if good else "reject"
        note = f"J_ave {j_ave:.1f} {'<=' if good else '>'} {max_j_ave:g}" if j_ave is not None else "no J_ave"
        r = client.post(f"/api/point-models/{pm['id']}/review", headers={"If-Match": etag},
                        json={"decision": decision, "note": note})
        if r.status_code == 412:  # someone decided since our GET: leave their decision standing
            print(f"  point model {pm['id']}: changed meanwhile (412), not reviewed")
            continue
        check(r, 200)
        decided[decision].append(pm["id"])
        print(f"  point model {pm['id']} {pm['test_point']} {pm['loading']} {pm['axis']} v{pm['version']}: "
              f"{decision} ({note})")
    return decided


def export_all(client: httpx.Client, sm_id: int, out_dir: Path) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for fmt, ext in EXPORTS.items():
        r = check(client.get(f"/api/stitched-models/{sm_id}/export", params={"format": fmt}), 200)
        path = out_dir / f"stitched_{sm_id}.{ext}"
        path.write_bytes(r.content)
        written[fmt] = path
        print(f"  {fmt:<5} -> {path} ({len(r.content)} bytes)")
    return written


def run_flow(base: str, campaign_dir: Path, out_dir: Path, *, token: str | None = None,
             max_j_ave: float = J_AVE_GUIDELINE, timeout_s: float = 60.0) -> dict[str, Any]:
    """The five steps above, with the API token ``token``; returns the ids and files it made."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    with httpx.Client(base_url=base, timeout=timeout_s, headers=headers) as client:
        check(client.get("/api/health"), 200)
        campaign = upload(client, campaign_dir)
        print("pipeline:")
        job = run_job(client, {"kind": "pipeline", "campaign_id": campaign["id"]})
        print(f"  {job['result']['n_point_models']} point models stored (provisional)")
        print("review:")
        decided = review_all(client, campaign["id"], max_j_ave)
        print("stitch:")
        accepted = sorted(p["id"] for p in check(client.get("/api/point-models", params={
            "campaign_id": campaign["id"], "status": "accepted", "latest": True}), 200).json())
        if not accepted:
            raise SystemExit("no point model accepted: nothing to stitch")
        stitch = run_job(client, {"campaign_id": campaign["id"]}, path="/api/stitched-models", intent=f"accepted {accepted}")
        sm_id = stitch["result"]["stitched_model_id"]
        sm = check(client.get(f"/api/stitched-models/{sm_id}"), 200).json()
        print(f"  stitched model {sm_id} from point models {sm['point_model_ids']}")
        print("export:")
        files = export_all(client, sm_id, out_dir)
    return {"campaign_id": campaign["id"], "pipeline_job_id": job["id"], "stitch_job_id": stitch["id"],
            "stitched_model_id": sm_id, "decisions": decided, "exports": files}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path, help="folder with campaign.toml and its records")
    ap.add_argument("--base", default="http://127.0.0.1:8000", help="service URL (default http://127.0.0.1:8000)")
    ap.add_argument("--out", type=Path, default=Path("exports"), help="folder for the exports (default ./exports)")
    ap.add_argument("--max-j-ave", type=float, default=J_AVE_GUIDELINE, help="accept up to this J_ave (default 100)")
    args = ap.parse_args(argv)
    if not (args.campaign_dir / "campaign.toml").is_file():
        print(f"rest_flow: no campaign.toml in {args.campaign_dir}", file=sys.stderr)
        return 2
    out = run_flow(args.base, args.campaign_dir, args.out, token=os.environ.get("FLIGHTID_TOKEN"),
                   max_j_ave=args.max_j_ave)
    print(f"done: campaign {out['campaign_id']}, stitched model {out['stitched_model_id']}, "
          f"{len(out['decisions']['accept'])} accepted, {len(out['decisions']['reject'])} rejected")
    return 0


if __name__ == "__main__":
    sys.exit(main())
