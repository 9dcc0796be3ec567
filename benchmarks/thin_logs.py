"""Simulated flight logs made to look like a user's: thinned to a lower rate (every k-th
sample) with every control column dropped (`flight.log.CONTROL_COLUMNS`: the commands, the
throttle and the deflections), for issue 20's goal that the loiter figures of the methods
that need no controls hold on such logs (benchmarks/loiter_10hz.sh).

    python benchmarks/thin_logs.py --log IN_DIR_OR_FILE --out OUT_DIR [--every 5] [--flights N] \\
        [--overwrite]

Each log keeps its own metadata (the simulator's, so that ``estimate_wind --noise`` still knows
a noise-free simulated log), with ``rate_hz`` the new rate and a ``thinned`` entry saying what
was done (source file, its rate, the step, the columns dropped). The samples kept are those
whose index counts from the end of each step (rows k-1, 2k-1, ...: a 50-Hz log starting at
0.02 s keeps 0.1 s, 0.2 s, ...). Only a noise-free log is thinned: noise added before thinning
would be the 50-Hz draws, not those a 10-Hz sensor gives.
"""
from __future__ import annotations

import sys
from pathlib import Path

import polars as pl

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from wind_factory.cliargs import Parser, command, positive_int  # noqa: E402
from wind_factory.errors import InputError  # noqa: E402
from wind_factory.flight import log as flog  # noqa: E402


def thin(df: pl.DataFrame, every: int) -> pl.DataFrame:
    """Every ``every``-th row of each flight (rows every-1, 2 every-1, ... in time order),
    without `flog.CONTROL_COLUMNS`."""
    parts = [f.gather_every(every, offset=every - 1) for _, f in flog.flights(df)]
    out = pl.concat(parts) if len(parts) > 1 else parts[0]
    return out.drop([c for c in flog.CONTROL_COLUMNS if c in out.columns])


def thin_file(src: Path, dst: Path, every: int) -> Path:
    meta = flog.read_log_metadata(src)
    if meta.get("noise") != "none":
        raise InputError(f"{src}: carries noise {meta.get('noise')!r}: only a noise-free log is thinned")
    if "thinned" in meta:
        raise InputError(f"{src}: already thinned ({meta['thinned']})")
    df = flog.read_log(src)
    out = thin(df, every)
    rate = float(meta["rate_hz"])
    meta = {k: v for k, v in meta.items() if k != "log_version"}
    meta["rate_hz"] = rate / every
    meta["thinned"] = {"source": src.name, "source_rate_hz": rate, "every": every,
                       "dropped_columns": [c for c in flog.CONTROL_COLUMNS if c in df.columns]}
    return flog.write_log(out, dst, meta, without_controls=True)


def build_parser() -> Parser:
    p = Parser(prog="thin_logs", description="Simulated logs thinned to a lower rate, controls dropped.")
    p.add_argument("--log", required=True, help="a noise-free simulated log or a folder of them")
    p.add_argument("--out", required=True, help="folder to write the thinned logs to (same file names)")
    p.add_argument("--every", type=positive_int, default=5, help="keep every k-th sample (default 5)")
    p.add_argument("--flights", type=positive_int, default=None,
                   help="thin only the first N log files of the folder (sorted by name; default all)")
    p.add_argument("--overwrite", action="store_true", help="replace logs already in --out")
    return p


@command("thin_logs")
def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    files = flog.log_files(a.log)[:a.flights]
    out = Path(a.out)
    if Path(a.log).resolve() == out.resolve() or any(f.parent.resolve() == out.resolve() for f in files):
        raise InputError(f"--out {out}: is the input folder; thinned logs go elsewhere")
    clash = [f.name for f in files if (out / f.name).exists()]
    if clash and not a.overwrite:
        raise InputError(f"--out {out}: {clash[0]} exists ({len(clash)} in all); pass --overwrite")
    for f in files:   # check every input first: nothing written for a bad one
        meta = flog.read_log_metadata(f)
        if meta.get("noise") != "none" or "thinned" in meta:
            thin_file(f, out / f.name, a.every)   # raises its one-line error
    for f in files:
        thin_file(f, out / f.name, a.every)
    print(f"thin_logs: {len(files)} log(s) -> {out} (every {a.every}th sample, controls dropped)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
