"""Reports: offline Markdown/HTML whose image links resolve."""

import re

import synthetic
from rockshed.report import run_report, sweep_report


def links(md):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)


def test_run_report(cli_run):
    d, _ = cli_run
    paths = run_report(d, experiments_dir=None, html_too=True)
    md = paths[0].read_text()
    assert "# Run report: case" in md and "| peak_slab_force_N |" in md and "No experimental series" in md
    found = links(md)
    assert len(found) == 7
    for link in found:
        assert (d / link).is_file(), link
    html = paths[1].read_text()
    assert html.count("<img ") == 7 and "http" not in html


def test_sweep_report(tmp_path):
    for seed in (1, 2):
        for h in (4.0, 10.0):
            imp = synthetic.Impact(h=h, T=0.02, rest=0.002, params={"h": h})
            synthetic.make_run(tmp_path / f"h{h:g}_s{seed}", imp, seed=seed, slab_frames=False, sensors=False)
    (tmp_path / "h7_s1").mkdir()
    (tmp_path / "h7_s1" / "FAILED").write_text("deck error\n")
    paths = sweep_report(tmp_path, me_kpa=[5000.0])
    md = paths[0].read_text()
    assert "h7_s1: failed (deck error)" in md and "Table 2, generated" in md
    for link in links(md):
        assert (tmp_path / link).is_file(), link
    assert "figures/influence_h.png" in md and "figures/peak_force_vs_drop_height.png" in md
    assert (tmp_path / "summary.csv").is_file() and (tmp_path / "table2.md").is_file()


def test_sweep_report_links_every_case_report(tmp_path):
    for h in (4.0, 10.0):
        imp = synthetic.Impact(h=h, T=0.02, rest=0.002, params={"h": h})
        synthetic.make_run(tmp_path / f"h{h:g}", imp, slab_frames=False, sensors=False)
    (tmp_path / "h7").mkdir()
    (tmp_path / "h7" / "FAILED").write_text("deck error\n")
    paths = sweep_report(tmp_path, html_too=True)
    md = paths[0].read_text()
    found = dict(re.findall(r"(?<!!)\[([^\]]*)\]\(([^)]+)\)", md))
    # the synthetic cases lack gauges and slab frames: two warnings each
    assert found == {"h4 (2 warnings)": "h4/report.md", "h10 (2 warnings)": "h10/report.md"}
    for link in found.values():
        assert (tmp_path / link).read_text().startswith("# Run report: h")
    assert "- h7: failed, no report" in md
    html = paths[1].read_text()
    for case in ("h4", "h10"):
        assert f"<a href='{case}/report.html'>" in html and (tmp_path / case / "report.html").is_file()
