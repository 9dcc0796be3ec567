"""Airframe parameters set at run time (`wind_factory.randomise`): the properties an airframe
declares and the payload point mass (`properties.PAYLOAD`), written in SI through the
registry before a trim, and put back to the airframe's own values after it.

JSBSim's reset (FGFDMExec::ResetToInitialConditions, which every case's `state.set_ic`
starts with) puts every ``<property value=...>`` back to its declared value, so the
parameters are written again after each reset (`write_parameters`, called by `set_ic`);
the point mass's properties are tied to FGMassBalance and survive a reset, so
`parameters_set` writes the airframe's values back when the trim is done."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

from ..errors import InputError
from .properties import P, get, has, put


class ParameterError(InputError):
    """A parameter the loaded model does not have."""


def write_parameters(fdm, params: tuple[tuple[str, float], ...]) -> None:
    """Write (path, SI value) pairs."""
    for path, value in params:
        put(fdm, P.parameter(path), value)


@contextmanager
def parameters_set(fdm, params: tuple[tuple[str, float], ...], nominal: dict[str, float]) -> Iterator[None]:
    """``params`` ((path, SI value) pairs) written to ``fdm`` for the block, the airframe's
    values (read once into ``nominal``, the caller's cache) written back after it. The mass
    balance is recomputed by the next run_ic()/run(), which every trim starts with."""
    if not params:
        yield
        return
    props = []
    for path, value in params:
        prop = P.parameter(path)
        if path not in nominal:
            if not has(fdm, prop):
                raise ParameterError(f"the model has no property {prop.name!r} (parameter {path!r})")
            nominal[path] = get(fdm, prop)
        put(fdm, prop, value)
        props.append((path, prop))
    try:
        yield
    finally:
        for path, prop in props:
            put(fdm, prop, nominal[path])
