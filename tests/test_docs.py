"""The front door: the README stays short, cites the paper, and links only to what exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOI = "10.1103/PhysRevE.80.031306"


def test_readme_is_a_front_door_of_at_most_150_lines():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150


def test_the_paper_is_cited_in_the_readme_the_model_and_citation_cff():
    for name in ("README.md", "docs/model.md", "CITATION.cff"):
        text = (ROOT / name).read_text()
        assert DOI in text and "Ulrich" in text and "031306" in text, name
    citation = (ROOT / "CITATION.cff").read_text()
    assert citation.startswith("cff-version: 1.2.0") and "preferred-citation:" in citation


def test_every_relative_link_in_the_readme_and_docs_exists():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#]+)\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.name}: {target}"


def test_nothing_points_outside_the_repository():
    for path in ROOT.rglob("*.md"):
        if ".venv" in path.parts or "site-packages" in path.parts:
            continue
        assert "../shared" not in path.read_text(), path


def test_the_force_law_table_follows_the_registry():
    """docs/model.md's table lists every law of `wetmd.kernels.bridge_laws` with its summary,
    in the registry's order, the default first."""
    from wetmd.kernels.bridge_laws import REGISTRY

    from wetmd.scene import Scene

    lines = [line.strip() for line in (ROOT / "docs" / "model.md").read_text().splitlines()]
    start = lines.index("| `md.force_law` | profile |") + 2  # after the header and its rule
    rows = lines[start:lines.index("", start)]
    expected = [f"| `{name}`" + (" (default)" if name == Scene.default()["md"]["force_law"] else "")
                + f" | {law.SUMMARY} |" for name, law in REGISTRY.items()]
    assert rows == expected


def test_every_study_readme_states_its_command_inputs_cost_and_verdict():
    for folder in sorted(p for p in (ROOT / "validation").iterdir() if p.is_dir()):
        text = (folder / "README.md").read_text()
        for row in ("command", "inputs", "cost", "verdict"):
            assert re.search(rf"^\| {row} \| .+ \|$", text, re.M), f"{folder.name}: no {row} row"


def test_studies_keep_their_runs_in_the_run_cache_not_a_temporary_folder():
    for script in (ROOT / "validation").rglob("*.py"):
        text = script.read_text()
        assert "/tmp" not in text and "sys.path.insert" not in text, script.relative_to(ROOT)
        assert 'matplotlib.use("Agg")' not in text, f"{script.relative_to(ROOT)}: use wetmd.study.pyplot"


def test_the_readmes_md_against_event_driven_row_is_its_reports():
    """The front page's numbers for md_vs_ed are those of its reports (each film's
    comparison.json): T's window mean and t0 with their paired 95 % intervals, in per cent."""
    import json

    line = next(row for row in (ROOT / "README.md").read_text().splitlines()
                if row.startswith("| MD against event-driven to t0"))
    cells = []
    for criterion in ("T, mean over the window", "t0"):
        for film in ("thin", "thick"):
            report = json.loads((ROOT / "validation" / "md_vs_ed" / f"report-{film}" / "comparison.json").read_text())
            assert report["verdict"] == "agree"
            check = next(c for c in report["checks"] if c["name"] == criterion)
            low, high = (100 * v for v in check["interval"])
            cells.append(f"{100 * check['mean']:+.1f} [{low:+.1f}, {high:+.1f}] %".replace("+0.0", "0.0"))
    assert f"T {cells[0]} / {cells[1]}, t0 {cells[2]} / {cells[3]}" in line, cells


def test_the_readmes_full_md_past_t0_row_is_its_report():
    """The front page's past-t0 numbers for full_md are those of its report.json: the
    default law's T at 3 t0 with its paired standard error per (film, d_c) and its extra
    bridges, the realistic laws' ranges of T per film and of their missing bridges, in per cent."""
    import json

    line = next(row for row in (ROOT / "README.md").read_text().splitlines()
                if row.startswith("| the same past t0"))
    rows = [r for r in json.loads((ROOT / "validation" / "full_md" / "report.json").read_text()) if r["t_end_t0"] > 1]
    well = {(r["film"], r["rupture_distance"]): r for r in rows if r["force_law"] == "well"}
    realistic = [r for r in rows if r["force_law"] in ("constant", "willett", "rabinovich")]

    def bridges(r):
        return 100 * r["bridges_per_particle_diff"] / r["bridges_per_particle_diff_ed"]

    def temperature(r):
        return 100 * r["T_diff_3t0"]

    cases = [(("thin", 1.07), "thin"), (("thick", 1.07), "thick"), (("thin", 1.035), "at 1.035")]
    default = ", ".join(f"{temperature(well[key]):+.1f} ± {100 * well[key]['T_diff_3t0_se']:.1f} % {name}"
                        for key, name in cases)
    more = sorted(bridges(r) for r in well.values())
    assert f"T at 3 t0 {default}, {more[0]:.1f}-{more[-1]:.1f} % more bridges" in line
    ranges = []
    for film in ("thin", "thick"):
        t = sorted(temperature(r) for r in realistic if r["film"] == film)
        ranges.append(f"{t[-1]:.1f} to {t[0]:.1f} % {film}")
    fewer = sorted(-bridges(r) for r in realistic)
    assert f"T {', '.join(ranges)}, {fewer[0]:.1f}-{fewer[-1]:.1f} % fewer bridges" in line, (ranges, fewer)


def test_the_readmes_many_body_row_is_its_report():
    """The front page's numbers for validation/many_body are its report's: the default's T
    (per cent), bridges and coordination (per particle), each with its 95 % interval."""
    import json

    line = next(row for row in (ROOT / "README.md").read_text().splitlines()
                if row.startswith("| the MD's many-body limit"))
    rows = json.loads((ROOT / "validation" / "many_body" / "report.json").read_text())
    default = next(r for r in rows if r["is_default"])
    low, high = (100 * v for v in default["T_diff_3t0_ci"])
    assert f"T {100 * default['T_diff_3t0']:+.1f} [{low:+.1f}, {high:+.1f}] %" in line
    for key, what in (("bridges_diff", "bridges"), ("coordination_diff", "bonds per particle")):
        low, high = default[f"{key}_ci"]
        assert f"{default[key]:+.3f} [{low:+.3f}, {high:+.3f}] {what}" in line, key
