"""The flight README prints what results/flight_goals.json holds (written by
benchmarks/flight_goals.sh through evaluation.flight_goals), and the paths it prints exist.

Each table of the README's results follows a marker ``<!-- results/flight_goals.json KIND KEY
-->``. The RMSE tables are parsed on their own (method in backticks, condition from the
header, "north / east / down" per cell) and every number compared with the JSON to the
printed precision (3 decimals); every marked table also equals the one
``evaluation.flight_goals.markdown`` renders from the JSON; and no 3-decimal figure of the
results section stands outside a marked table. A README edited by one digit fails (test).
"""
import json
import re
from pathlib import Path

import pytest

from evaluation.flight_goals import CONDITION_TITLES, HORIZONTAL_ONLY, markdown

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "wind_factory" / "flight" / "README.md"
RESULT = ROOT / "results" / "flight_goals.json"
MARKER = re.compile(r"<!-- results/flight_goals\.json (\w+)(?: (\S+))? -->")
RESULTS_HEADING = "## Results"


def blocks(text: str) -> dict[tuple[str, str | None], list[str]]:
    """Marker -> the lines from it to the end of the table that follows it."""
    out = {}
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = MARKER.fullmatch(line.strip())
        if not m:
            continue
        j = i + 1
        while j < len(lines) and not lines[j].startswith("|"):
            j += 1
        while j < len(lines) and lines[j].startswith("|"):
            j += 1
        out[(m.group(1), m.group(2))] = lines[i:j]
    return out


def rmse_problems(block: list[str], truth: str, res: dict) -> list[str]:
    """Independent of the renderer: every cell of an RMSE table against the JSON."""
    rows = [r for r in block if r.startswith("|")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    by_title = {v: k for k, v in CONDITION_TITLES.items()}
    conds = [by_title[h] for h in header[2:]]
    problems, seen = [], set()
    for r in rows[2:]:
        cells = [c.strip() for c in r.strip("|").split("|")]
        m = re.fullmatch(r"`([^`]+)`", cells[0])
        for k, cell in zip(conds, cells[2:], strict=True):
            c = res["conditions"][k]
            if m:
                seen.add(m.group(1))
                want = c["rmse_mps"][truth][m.group(1)]
            elif cells[0].startswith("mean-wind oracle"):
                want = c["mean_wind_oracle_rmse_mps"]
            else:
                problems.append(f"unknown row {cells[0]!r}")
                continue
            got = [x.strip() for x in cell.split("/")]
            for name, g in zip(("north", "east", "down"), got, strict=True):
                if g == "-" and name == "down" and m and m.group(1) in HORIZONTAL_ONLY:
                    continue
                if g != f"{want[name]:.3f}":
                    problems.append(f"{truth} {k} {cells[0]} {name}: README {g}, JSON {want[name]:.3f}")
    missing = set(res["conditions"][conds[0]]["rmse_mps"][truth]) - seen
    problems += [f"{truth}: method {m} missing from the table" for m in sorted(missing)]
    return problems


def problems_of(text: str, res: dict) -> list[str]:
    found = blocks(text)
    expected = blocks(markdown(res))
    problems = [f"table {k} missing" for k in expected if k not in found]
    for k, b in found.items():
        if k not in expected:
            problems.append(f"table {k}: nothing in the JSON renders it")
        elif [x.rstrip() for x in b] != [x.rstrip() for x in expected[k]]:
            problems.append(f"table {k} differs from the JSON's rendering")
        if k[0] == "rmse":
            problems += rmse_problems(b, k[1], res)
    section = text[text.index(RESULTS_HEADING):]
    inside = {ln for b in found.values() for ln in b}
    for ln in section.splitlines():
        if ln not in inside and re.search(r"\d\.\d{3}\b", ln):
            problems.append(f"a 3-decimal figure outside the result tables: {ln.strip()[:80]!r}")
    return problems


@pytest.fixture(scope="module")
def res():
    return json.loads(RESULT.read_text())


def test_readme_tables_equal_the_result_file(res):
    assert problems_of(README.read_text(), res) == []


def test_a_drifted_figure_fails(res):
    """The check can fail: one table digit changed, one figure typed in prose, one table gone."""
    text = README.read_text()
    b = blocks(text)[("rmse", "true_wind")]
    row = next(r for r in b if r.startswith("| `wind_triangle`"))
    num = re.search(r"\d\.\d{3}", row).group(0)
    other = f"{(float(num) + 0.001):.3f}"
    drifted = text.replace(row, row.replace(num, other, 1))
    assert any("wind_triangle" in p for p in problems_of(drifted, res))
    assert problems_of(text + "\nThe triangle scores 0.123 here.\n", res)
    assert problems_of(text.replace("<!-- results/flight_goals.json rmse true_wind_steady -->", ""), res)


def test_the_result_file_says_what_was_run(res):
    """The result names its run's size (flights, epochs) and holds the issue's goal run."""
    assert res["run"]["test_flights"] >= 1 and res["run"]["windowed_epochs"] >= 1
    c = res["conditions"]["light_typical"]
    assert c["flights"] == res["run"]["test_flights"] and c["noise"] == "typical"
    assert {"wind_triangle", "windowed_cnn"} <= set(c["rmse_mps"]["true_wind"])


#: the files a run writes into its own --out folder (named in the README as what comes out)
RUN_OUTPUTS = {"report.json", "report.md", "segments.parquet", "wind.png", "pieces.png"}


def test_paths_printed_in_the_flight_readme_exist():
    """Every file or folder the flight README prints in backticks (a name with a file
    extension or ending in /) is there, relative to the repository, the README, the package
    or scripts/ and benchmarks/; placeholders (capitals, angle brackets, *), run outputs
    under runs/ or reports/ and the names of a run's own output files aside."""
    text = README.read_text()
    missing = []
    bases = (ROOT, README.parent, ROOT / "wind_factory", ROOT / "scripts", ROOT / "benchmarks")
    for p in re.findall(r"`([\w./<>*-]+\.(?:py|toml|json|md|sh|ulg|parquet|xml)|[\w./-]+/)`", text):
        if re.search(r"[<>*]|[A-Z]{3,}", p) or p.startswith(("runs/", "reports/")) or p in RUN_OUTPUTS:
            continue
        if not any((base / p).exists() for base in bases):
            missing.append(p)
    assert missing == []


def test_strict_mode_exits_1_when_a_goal_is_missed(res, tmp_path, capsys):
    """`python -m evaluation.flight_goals --strict`: 1 with a missed goal, 0 once every goal
    of the same result is marked met, 0 without --strict; a missing file is exit 2."""
    from evaluation.flight_goals import main
    assert any(not g["met"] for c in res["conditions"].values() for g in c["goals"])
    assert main(["--json", str(RESULT), "--strict"]) == 1
    assert main(["--json", str(RESULT)]) == 0
    met = json.loads(json.dumps(res))
    for c in met["conditions"].values():
        for g in c["goals"]:
            g["met"] = True
    if "speed" in met:  # the simulation-speed goal counts too
        met["speed"]["met"] = True
    p = tmp_path / "met.json"
    p.write_text(json.dumps(met))
    assert main(["--json", str(p), "--strict"]) == 0
    assert main(["--json", str(tmp_path / "none.json")]) == 2
    assert "flight_goals: error" in capsys.readouterr().err
