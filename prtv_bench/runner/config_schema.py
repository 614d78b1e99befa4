"""The JSON Schema (draft 2020-12) of a run config, for editors: ``prtv-bench schema
config``, shipped as ``configs/config.schema.json``.

The structure is pydantic's schema of :class:`~.config_models.RunConfigModel`; the
``parameters`` / ``sweep.grid`` / ``locomotion`` mappings are filled in from the parameter
dataclasses (:class:`~prtv_bench.params.PlannerParams`, :class:`OmplParams`,
:class:`~prtv_bench.locomotion.params.LocomotionParams`): names, types and defaults from
their fields, descriptions from the ``- ``name``: text`` items of their docstrings.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams
from prtv_bench.runner.config_models import RunConfigModel


def _param_docs(cls: type) -> dict[str, str]:
    docs: dict[str, str] = {}
    text = cls.__doc__ or ""
    for m in re.finditer(r"^\s*- (``[a-z0-9_]+``[^:\n]*): (.+?)(?=^\s*- ``|^\s*$|\Z)",
                         text, flags=re.M | re.S):
        desc = " ".join(m.group(2).split())
        for name in re.findall(r"``([a-z0-9_]+)``", m.group(1)):
            docs[name] = desc
    return docs


def _params_schema(cls: type) -> dict[str, Any]:
    """JSON Schema of a parameter dataclass's overrides (names, types, defaults)."""
    docs = _param_docs(cls)
    props: dict[str, Any] = {}
    default = cls()
    for f in dataclasses.fields(cls):
        value = getattr(default, f.name)
        if isinstance(value, bool):
            s: dict[str, Any] = {"type": "boolean"}
        elif isinstance(value, int):
            s = {"type": "integer"}
        elif isinstance(value, float):
            s = {"type": "number"}
        elif isinstance(value, str):
            s = {"type": "string"}
        elif isinstance(value, tuple):
            s = {"type": "array", "items": {"type": "number"}, "minItems": len(value),
                 "maxItems": len(value)}
            value = list(value)
        elif value is None:  # an optional number (OmplParams.disk_radius_m, range_m)
            s = {"type": ["number", "null"]} if "float" in str(f.type) else {}
        else:  # pragma: no cover
            s = {}
        s["default"] = value
        if f.name in docs:
            s["description"] = docs[f.name]
        props[f.name] = s
    return {"type": "object", "properties": props, "additionalProperties": False}


def config_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a run config, for editors (validation, completion)."""
    schema = RunConfigModel.model_json_schema()
    params = _params_schema(PlannerParams)
    defs = schema.setdefault("$defs", {})
    defs["PlannerParameters"] = params
    ompl = _params_schema(OmplParams)
    from prtv_bench.peers.ompl import SIMPLIFY_MODES

    ompl["properties"]["simplify"] = {
        "anyOf": [{"enum": list(SIMPLIFY_MODES)}, {"type": "boolean"}],
        **{k: v for k, v in ompl["properties"]["simplify"].items() if k != "type"}}
    for v in ompl["properties"].values():
        v["description"] = "OMPL peers (ompl-* planners) only: " + v.get("description", "")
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
    try:
        from prtv_bench.locomotion.params import LocomotionParams

        defs["LocomotionParameters"] = _params_schema(LocomotionParams)
        schema["properties"]["locomotion"] = {"$ref": "#/$defs/LocomotionParameters",
                                              "description": "Locomotion parameter overrides."}
    except ImportError:  # pragma: no cover
        pass
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "https://prtv-bench/config.schema.json"
    schema["title"] = "prtv-bench run config"
    return schema
