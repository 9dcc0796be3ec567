"""The in-house flight model: the paper's Eqs. 1-27 (with their errors corrected) as pure
functions of state, controls, wind and airframe.

`atmosphere` (US76), `frames` (rotations, the wind triangle's vectors), `xmlfiles` (the one
reader of the aircraft's XML files) and `airframe` (the numbers read from them: one source
of truth shared with JSBSim), `aerodynamics`, `propulsion` (the thrust-law family),
`dynamics` (the 6-DOF accelerations in a steady wind), `scalar` (the same physics on Python
floats for single-spec solvers).

May import: numpy, scipy, the standard library, `wind_factory.errors` and the JSBSim
boundary's unit constants and property registry (`wind_factory.jsbsim.units`,
`.properties`; never the ``jsbsim`` library itself). Nothing above it: not the trims, the
factory, the flights or the learning side.
"""
