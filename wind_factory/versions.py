"""The versions of this package and of the libraries its results depend on (a dataset's
metadata records them; a remote worker must match them). Imports nothing of the project
but its version."""

from __future__ import annotations

import platform

from . import __version__


def versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"wind_factory": __version__, "python": platform.python_version()}
    for mod in ("jsbsim", "numpy", "scipy", "polars"):
        try:
            out[mod] = getattr(__import__(mod), "__version__", None)
        except Exception:
            out[mod] = None
    return out
