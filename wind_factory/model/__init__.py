"""The in-house flight model: the paper's Eqs. 1-27 (with their errors corrected) as pure
functions of state, controls, wind and airframe.

`atmosphere` (US76), `frames` (rotations, the wind triangle's vectors), `airframe` (the
numbers read from the aircraft's XML files by `wind_factory.xmlfiles`, the one reader the
JSBSim boundary shares: one source of truth), `aerodynamics`, `propulsion` (the thrust-law family),
`dynamics` (the 6-DOF accelerations in a steady wind), `scalar` (the same physics on Python
floats for single-spec solvers).

May import: numpy, scipy, the standard library, `wind_factory.errors`, `wind_factory.xmlfiles`
and the JSBSim boundary's pure parts (`wind_factory.jsbsim.units`, `.properties`,
`.location`, `.errors`; never the ``jsbsim`` library itself). Nothing above it: not the trims, the
factory, the flights or the learning side.
"""
