"""The sink's step benchmark analysis (scripts/rockshed/sink_step.py):
paired differences from the sink0 case of the same packing, the spread of
the sink0 cases over the packings, cost ratios; a case not done is kept as
a row and left out of the numbers."""

import math

import pytest

from rockshed import sink_step


def _case(name, rest, pen, steps, status="done"):
    group = "".join(c for c in name.split("_")[0] if c.isalpha())
    frac = float(name.split("_")[0][len(group):])
    c = {"name": name, "group": group, "fraction": frac, "seed": name.split("_")[1], "status": status,
         "reason": "", "steps": steps, "wall_s": steps / 100.0, "sink_time_s": math.nan}
    for key, _, _ in sink_step.MEASURES:
        c[key] = 1.0
    c["rest_time_s"], c["final_penetration_m"] = rest, pen
    return c


def test_paired_differences_and_the_packing_spread():
    cases = [_case("sink0_s1", 1.2, 0.25, 3000), _case("sink0_s2", 1.0, 0.21, 2800),
             _case("sink0.3_s1", 0.9, 0.26, 750), _case("sink0.3_s2", 1.1, 0.20, 700),
             _case("sink0.4_s1", 0, 0, 0, status="failed")]
    rows, spread = sink_step.compare(cases)
    by = {r["name"]: r for r in rows}
    assert by["sink0.3_s1"]["d_rest_time_s"] == pytest.approx(-0.3)
    assert by["sink0.3_s2"]["d_final_penetration_m"] == pytest.approx(-0.01)
    assert by["sink0.3_s2"]["step_ratio"] == pytest.approx(0.25)
    assert spread["rest_time_s"] == pytest.approx(0.1) and spread["final_penetration_m"] == pytest.approx(0.02)
    assert math.isnan(by["sink0.4_s1"]["d_rest_time_s"])      # not done: no numbers
    assert by["sink0_s1"]["d_rest_time_s"] == 0
