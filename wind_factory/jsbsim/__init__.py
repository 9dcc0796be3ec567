"""The JSBSim boundary: the only package of wind-factory that touches JSBSim. Everything that
crosses it is SI and radians; JSBSim's property names and imperial units stay inside.

Modules (only `fdmexec` and `loadcheck` import ``jsbsim``; the others load without it):

- `units`       JSBSim's constants and its XML loader's unit table (`xml_value_si`)
- `properties`  the typed property registry `P` (engines via `P.engine(i, leaf)`), get/put
- `errors`      `AircraftLoadError`
- `location`    the one aircraft resolver (`locate_aircraft`, `available_aircraft`)
- `outputs`     the aircraft's files without its own <output> elements (a cached copy
                `open_fdm` loads), the project's cache folder (`cache_dir`)
- `fdmexec`     `open_fdm` (quiet, no files), `last_error`, the `suspended` context
                manager (integration suspended, trim status on), JSBSim's own trim
- `state`       frozen-state evaluation with the reset discipline (`FrozenState`, `evaluate`)
- `engines`     what the engines are (from their files), start-up, true steady state
- `actuators`   the dead width (hysteresis) of each control path, measured in time
- `fixed_wing`  whether the model is a powered fixed-wing airplane this package can trim
- `flight`      `FlightFDM`: one FGFDMExec flying one time-domain flight (turbulence, steady wind)
- `loadcheck`   ``python -m wind_factory.jsbsim.loadcheck ...``: does JSBSim load a file (a
                fresh process: JSBSim may abort on a bad file)

Nothing is imported here, so that ``wind_factory.jsbsim.units`` and friends stay free of
``jsbsim`` (the airframe reader uses them).

May import: the standard library, the ``jsbsim`` library (only in `fdmexec` and the
subprocess `loadcheck`), `wind_factory.errors` and `wind_factory.xmlfiles`. Nothing of the
project's physics, trims, factory, flights or learning side.
"""
