"""wind-factory: JSBSim wind-trim datasets, an in-house 6-DOF model of the paper's
Eqs. 1-27 as a cross-check, and a 1-D CNN wind estimator.

Packages, from the bottom up: `errors` (the one error family), `versions`, `fileio`,
`xmlfiles`; `jsbsim` (the JSBSim boundary), `model` (the in-house physics), `randomise`,
`dataset`, `sensors`, `estimation` (classical estimators); `runner` (where tasks run);
`trim` (every trim method), `factory` (datasets of trims), `flight` (time-domain flights).
Nothing here imports the learning side (`cnn`, `evaluation`, `shift`): tests/test_layering.py.
"""

__version__ = "0.1.0"
