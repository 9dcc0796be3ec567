#!/usr/bin/env python
"""The robustness report (airframe randomisation, issue 13): a thin wrapper around
``evaluation.robustness.main`` (``wf-robustness``)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from evaluation.robustness import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
