"""The offline campaign pipeline (issue 6): one call from manifest to point models, stitched
model and exports. The command line (``flightid pipeline``), the service jobs and the tests all
run this code. The code is in :mod:`flightid.pipeline.run` (the calls) and
:mod:`flightid.pipeline.stages` (the stages, in order); this module only names them.

    result = run_pipeline("campaign.toml", "out/")   # a flightid.results.PipelineResult,
    print(summary(result))                          # also written to out/results.json

Stages, in order (:data:`flightid.pipeline.stages.STAGES`; progress callback
``progress(fraction, stage)`` once per stage)
    1. ``validate``      :func:`flightid.io.campaign.validate_campaign`; any problem stops the run
    2. ``load``          every record of the manifest
    3. ``checks``        kinematic consistency per pilot-input sweep record, surface
                         cross-correlation for the first sweep of each input; combined per
                         test point they give the sensor corrections (:mod:`.checks`)
    4. ``lss``           stabilized segments, trim gradients, Eq. 11 constraints (:mod:`.lss`)
    5. ``frequency_responses``  pooled sweeps per (test point, axis); conditioned, or JIO with
                         the pilot and injection references when the surfaces are correlated
                         above the guideline (:mod:`.responses`)
    6. ``identify``      point models with structure determination (:mod:`.identification`),
                         or by output error from transient records (:mod:`.transient`); a
                         failure is recorded in ``failures`` and the others go on
    7. ``verify``        VERIFY on the doublets of each point model (:mod:`.verification`)
    8. ``stitch``        :func:`flightid.stitch.campaign.stitch_campaign`: baselining, tables,
                         trim check, validation records, trends; exports JSON, HDF5, CSV
    9. ``write``         ``results.json`` (atomic: temporary file then rename)

Stages 5-7 run as one task per test point and axis (:func:`flightid.pipeline.stages.run_point`)
on the executor of :mod:`.fanout`.

``only_approved``: a list of point models (:class:`flightid.results.PointModel` or their JSON,
as written in ``point_models``, plus ``point_model_id``, ``version`` and ``source`` {model_id,
version, reviewer, approved_at}). Then stages 3-7 are skipped: the stitched model is built from
exactly those models, their provenance goes into the export, and ``point_models`` holds them
unchanged.

results.json is :meth:`flightid.results.PipelineResult.to_json`; the types of
:mod:`flightid.results` are its schema (fields, units, descriptions) and docs/formats.md
§results.json describes it. Parameter units: each parameter's ``unit``
(:func:`flightid.identify.structures.parameter_unit`, Table 2 convention). Cramér-Rao bounds:
``cr_percent`` is the H-based (CIFER) bound, ``cr_scaled_percent`` the residual-scaled one,
``cr_colored_percent`` the one corrected for colored residuals, which predicts the scatter
(:mod:`flightid.identify.derivid` says why all three and what each is for).
"""

from flightid.pipeline.run import (
    SCHEMA_VERSION,
    run_frequency_responses,
    run_identify,
    run_lss,
    run_pipeline,
    run_validate_stitched,
    run_verify,
    summary,
    write_results,
)

__all__ = ["SCHEMA_VERSION", "run_pipeline", "summary", "run_frequency_responses",
           "run_identify", "run_verify", "run_lss", "run_validate_stitched", "write_results"]
