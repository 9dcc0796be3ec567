"""README's opening figures (the main job's build time and converged count) are those of
results/default_build.json, written by benchmarks/default_build.py: a figure that drifts from
its result fails here (and the check is shown to fail on a drifted figure)."""

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "results" / "default_build.json"
PATTERN = re.compile(r"the build itself takes about (\d+) s on\s+the (\d+) cores of our test machine "
                     r"\(load average ([\d.]+)\), ([\d,]+) of ([\d,]+) converged")


def readme_figures(text: str) -> dict:
    m = PATTERN.search(text)
    assert m is not None, "README's main-job sentence not found"
    return {"wall_s": int(m.group(1)), "cores": int(m.group(2)), "load": float(m.group(3)),
            "converged": int(m.group(4).replace(",", "")), "samples": int(m.group(5).replace(",", ""))}


def matches(fig: dict, res: dict) -> bool:
    return (fig["wall_s"] == round(res["wall_s"]) and fig["cores"] == res["cores"]
            and abs(fig["load"] - res["load_average_1min_before"]) < 0.05
            and fig["converged"] == res["converged"] and fig["samples"] == res["samples"])


def test_readme_main_job_figures_come_from_the_result_file():
    res = json.loads(RESULT.read_text())
    assert res["command"] == "scripts/build_dataset.py --workers 2"
    fig = readme_figures((ROOT / "README.md").read_text())
    assert matches(fig, res), (fig, res)


def test_a_drifted_figure_fails():
    res = json.loads(RESULT.read_text())
    fig = readme_figures((ROOT / "README.md").read_text())
    assert not matches({**fig, "converged": fig["converged"] - 1}, res)
    assert not matches({**fig, "wall_s": fig["wall_s"] + 1}, res)


def test_result_files_carry_no_developer_paths():
    """A result file names commands and files relative to the repository (or the goal
    script's OUT folder), never a developer's machine."""
    bad = [(p.name, w) for p in sorted((ROOT / "results").glob("*.json"))
           for w in ("/work/", "/tmp/", "/root/", "/home/", "/Users/") if w in p.read_text()]
    assert bad == []
