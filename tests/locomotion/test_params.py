"""LocomotionParams: defaults of docs/locomotion.md, validation and overrides."""

from __future__ import annotations

import math

import pytest

from prtv_bench.errors import ConfigError
from prtv_bench.locomotion import LocomotionParams


def test_defaults_are_the_spec_limits():
    p = LocomotionParams()
    assert (p.min_member_length_m, p.max_member_length_m) == (0.1, 3.5)
    assert p.max_member_speed_m_s == 0.05
    assert p.min_node_angle_deg == 25.0 and p.max_face_angle_deg == 155.0
    assert p.min_manipulability == 0.2
    assert p.min_member_distance_ratio == 0.08 and p.stability_margin_ratio == 0.08
    assert p.mass_model == "nodes"
    # the gait's dt is 1 s for the paper's 1.25 m truss
    assert p.time_step_ratio * 1.25 / p.max_member_speed_m_s == pytest.approx(1.0)


def test_overrides_are_coerced_and_checked():
    p = LocomotionParams().with_overrides({"max_member_length_m": 4, "mass_model": "members",
                                           "max_phase_steps": 100.0,
                                           "member_masses_kg": [2] * 12})
    assert p.max_member_length_m == 4.0 and isinstance(p.max_member_length_m, float)
    assert p.max_phase_steps == 100 and isinstance(p.max_phase_steps, int)
    assert p.member_masses_kg == (2.0,) * 12
    assert p.to_dict()["member_masses_kg"] == [2.0] * 12
    assert LocomotionParams().with_overrides(None) == LocomotionParams()


@pytest.mark.parametrize("overrides, field", [
    ({"nope": 1}, "loco.nope"),
    ({"max_member_speed_m_s": "fast"}, "loco.max_member_speed_m_s"),
    ({"max_member_speed_m_s": math.inf}, "loco.max_member_speed_m_s"),
    ({"max_member_speed_m_s": -1.0}, "loco.max_member_speed_m_s"),
    ({"mass_model": "springs"}, "loco.mass_model"),
    ({"mass_model": 3}, "loco.mass_model"),
    ({"max_phase_steps": 2.5}, "loco.max_phase_steps"),
    ({"node_masses_kg": [1, 2]}, "loco.node_masses_kg"),
    ({"switch_margin_ratio": 0.05}, "loco.switch_margin_ratio"),
    ({"min_member_length_m": 5.0}, "loco.min_member_length_m"),
])
def test_bad_overrides_name_the_field(overrides, field):
    with pytest.raises(ConfigError) as info:
        LocomotionParams().with_overrides(overrides, where="loco")
    assert info.value.field == field


def test_names_lists_every_field():
    names = LocomotionParams.names()
    assert "max_member_speed_m_s" in names and len(names) == len(set(names))


def test_the_package_names_load_their_modules_on_first_use():
    """prtv_bench.locomotion exports its names lazily (PEP 562): each one resolves to the
    object of its module, and an unknown name is an AttributeError."""
    import importlib

    import prtv_bench.locomotion as loco

    assert sorted(loco._EXPORTS) == sorted(loco.__all__)
    for name, module in loco._EXPORTS.items():
        source = importlib.import_module(f"prtv_bench.locomotion.{module}")
        assert getattr(loco, name) is getattr(source, name)
    assert set(loco.__all__) <= set(dir(loco))
    with pytest.raises(AttributeError, match="no attribute 'simulate'"):
        loco.simulate  # noqa: B018 - the attribute access is the test
