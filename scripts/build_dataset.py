#!/usr/bin/env python
"""Build the trim dataset: ``python scripts/build_dataset.py --workers 2`` (see --help).

Thin wrapper around `wind_factory.factory.cli.script` (console script ``wf-build-dataset``).
The import is inside the main guard: a spawned worker process runs this file again as
``__mp_main__``, and imports only what its trims need (not the command line, the builder
or polars).
"""
import sys
from pathlib import Path

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from wind_factory.factory.cli import script

    raise SystemExit(script())
