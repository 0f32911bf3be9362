"""Model stitching: point models + trim data -> one continuous full-envelope model (docs/method.md §11).

Pipeline entry points::

    pms = point_models_from_results(results, {"heavy": HEAVY, "light": LIGHT})
    tables = build_tables(pms, reference=HEAVY, trim_shots=shots)
    model = StitchedModel(tables, tau_f_s=1.0)
    trim = model.trim(kias=330.0, alt_ft=20000.0, loading=LIGHT)
    lin = model.linearize(trim)                  # Eq. 7/8 dicts
    sim = model.simulate(time_s, trim, {"de": de_deg})
    val = validate_record(model, time_s, inputs, outputs, loading, alt_ft, kias=300.0)
    export_stitched(model, "stitched.h5", input_hashes={...}); load_stitched("stitched.h5")

Whole campaign (what the pipeline calls)::

    res = stitch_campaign(results["point_models"], load_campaign(toml), root)
    res.to_dict(); export_all(res, out_dir)
"""

from flightid.stitch.baseline import (
                                      AnchorModel,
                                      InertiaRatio,
                                      StitchPointModel,
                                      baseline,
                                      from_force_form,
                                      inertia_ratio_estimate,
                                      linear_level_trim,
                                      move_moment_reference,
                                      point_models_from_results,
                                      rescale_to_loading,
                                      to_force_form,
)
from flightid.stitch.campaign import StitchResult, export_all, stitch_campaign
from flightid.stitch.export import export_stitched, load_stitched
from flightid.stitch.model import (
                                      SimulationResult,
                                      StitchedLinear,
                                      StitchedModel,
                                      StitchedTrim,
                                      ValidationResult,
                                      validate_record,
)
from flightid.stitch.tables import StitchTables, TrimFit, build_tables, repurpose_lss

__all__ = [
    "AnchorModel", "InertiaRatio", "StitchPointModel", "SimulationResult", "StitchResult",
    "StitchTables", "export_all", "stitch_campaign",
    "StitchedLinear", "StitchedModel", "StitchedTrim", "TrimFit", "ValidationResult", "baseline",
    "build_tables", "export_stitched", "from_force_form", "inertia_ratio_estimate",
    "linear_level_trim", "load_stitched", "move_moment_reference", "point_models_from_results",
    "repurpose_lss", "rescale_to_loading", "to_force_form", "validate_record",
]
