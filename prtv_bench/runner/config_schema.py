"""The JSON Schema (draft 2020-12) of a run config, for editors: ``prtv-bench schema
config``, shipped as ``configs/config.schema.json``.

The structure is pydantic's schema of :class:`~.config_models.RunConfigModel`; the
``parameters`` / ``sweep.grid`` / ``locomotion`` mappings are pydantic's schemas of the
parameter models (:class:`~prtv_bench.params.PlannerParams`, :class:`OmplParams`,
:class:`~prtv_bench.locomotion.params.LocomotionParams`): names, types, defaults, ranges and
descriptions all come from their fields.
"""

from __future__ import annotations

from typing import Any

from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams
from prtv_bench.runner.config_models import RunConfigModel


def params_schema(cls: type) -> dict[str, Any]:
    """JSON Schema of the overrides of a parameter model (every key optional)."""
    schema = cls.model_json_schema()
    props = {}
    for name, prop in schema["properties"].items():
        prop = {k: v for k, v in prop.items() if k != "title"}
        props[name] = prop
    return {"type": "object", "properties": props, "additionalProperties": False}


def config_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a run config, for editors (validation, completion)."""
    schema = RunConfigModel.model_json_schema()
    params = params_schema(PlannerParams)
    defs = schema.setdefault("$defs", {})
    defs["PlannerParameters"] = params
    ompl = params_schema(OmplParams)
    for v in ompl["properties"].values():
        text = v.get("description", "")
        v["description"] = "OMPL peers (ompl-* planners) only: " + text[:1].lower() + text[1:]
    defs["OmplParameters"] = ompl
    both = {"type": "object", "additionalProperties": False,
            "properties": {**params["properties"], **ompl["properties"]}}
    defs["PlannerAndOmplParameters"] = both
    ref = {"$ref": "#/$defs/PlannerAndOmplParameters"}
    schema["properties"]["parameters"] = {**ref, "description": "Planner parameter overrides "
                                          "for every planner (defaults: the paper's); OMPL "
                                          "parameters apply to the ompl-* planners only."}
    defs["PlannerItem"]["properties"]["parameters"] = {**ref, "description": "Planner "
                                                       "parameter overrides (OMPL "
                                                       "parameters: ompl-* planners only)."}
    defs["SweepModel"]["properties"]["grid"] = {
        "type": "object", "minProperties": 1, "additionalProperties": False,
        "description": "Parameter name -> list of values (Cartesian product).",
        "properties": {k: {"type": "array", "minItems": 1, "items": v}
                       for k, v in both["properties"].items()}}
    from prtv_bench.locomotion.params import LocomotionParams

    defs["LocomotionParameters"] = params_schema(LocomotionParams)
    schema["properties"]["locomotion"] = {"$ref": "#/$defs/LocomotionParameters",
                                          "description": "Locomotion parameter overrides."}
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "https://prtv-bench/config.schema.json"
    schema["title"] = "prtv-bench run config"
    return schema
