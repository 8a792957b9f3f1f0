"""Numbers as captions and reports print them, and what a caption lists."""

from rockshed import plotting
from rockshed.plotting import fmt, non_default, run_caption


def test_integers_are_printed_whole():
    assert fmt(32452843.0) == "32452843"      # a seed one can rerun, not 3.245e+07
    assert fmt(32452843) == "32452843"
    assert fmt(5870) == "5870"
    assert fmt(1e7) == "1e+07"                # exact in four digits: kept short
    assert fmt(0.7) == "0.7" and fmt(2.5e-4) == "0.00025"
    assert fmt(1.23456789) == "1.235" and fmt(1.23456789, 6) == "1.23457"
    assert fmt(True) == "True" and fmt("fast") == "fast"


def test_caption_lists_only_parameters_off_their_defaults():
    d = plotting.deck_defaults()
    assert d["h"]["default"] == 10 and d["seed"]["group"] == "bed"
    params = {k: v["default"] for k, v in d.items()}
    params.update(h=1.0, kn=5e6, seed=49979687.0, seed_psd=49979693.0)
    assert non_default(params) == {"h": 1.0, "kn": 5e6}
    cap = run_caption({"case": "h01", "parameters": params, "seed": 49979687, "particles": 5870})
    assert cap.startswith("case h01: h = 1 m, kn = 5e+06 N/m (the other parameters at their defaults")
    assert cap.endswith("packing seed 49979687, 5870 spheres")
    assert "mu_soil" not in cap and "seed_psd" not in cap
    base = {k: v["default"] for k, v in d.items()}
    assert "all parameters at their defaults" in run_caption({"case": "ref", "parameters": base})
