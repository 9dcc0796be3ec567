"""The flight README's turns-and-orbits tables are those `evaluation.loiter_tables` renders
from results/loiter_goals.json and results/loiter_cnn.json (each after its marker), and their
numbers are the JSON's to the printed precision: a README figure that drifts from its result
fails (shown below on a figure changed by one digit)."""

import json
import re
from pathlib import Path

from evaluation.loiter_tables import CNN, GOALS, markdown

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "wind_factory" / "flight" / "README.md"
MARKER = re.compile(r"<!-- results/loiter_(goals|cnn)\.json (\w+) -->")


def marked_blocks(text: str) -> dict[str, list[str]]:
    """Marker -> its lines up to the end of the table that follows it."""
    lines, out = text.splitlines(), {}
    for i, line in enumerate(lines):
        if MARKER.fullmatch(line.strip()):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("|"):
                j += 1
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out[line.strip()] = lines[i:j]
    return out


def problems(readme: str) -> list[str]:
    want = marked_blocks(markdown(json.loads(GOALS.read_text()), json.loads(CNN.read_text())))
    have = marked_blocks(readme)
    return [k for k in want if have.get(k) != want[k]] + [k for k in have if k not in want]


def test_the_readme_tables_are_the_result_files():
    res = json.loads(CNN.read_text())
    text = README.read_text()
    assert len(marked_blocks(text)) == 3
    assert problems(text) == []
    # independent of the renderer: the per-orbit RMSE rows against the JSON
    rows = marked_blocks(text)["<!-- results/loiter_cnn.json rmse -->"]
    for r in rows:
        m = re.fullmatch(r"\| `(\w+)` \| ([\d.]+) \| ([\d.]+) \| ([\d.-]+) \|", r)
        if m:
            got = res["rmse_per_orbit_mps"][m.group(1)]
            assert float(m.group(2)) == round(got["north"], 3) and float(m.group(3)) == round(got["east"], 3)


def test_a_drifted_figure_fails():
    text = README.read_text()
    drifted = text.replace("| `orbit_fit` | 0.281 |", "| `orbit_fit` | 0.282 |", 1)
    assert drifted != text and problems(drifted) != []
