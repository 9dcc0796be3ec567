"""Classical wind estimators (numpy only; never torch or the learning side):

- `triangle`: `wind_triangle` (alpha = beta = 0, the autopilots' way) and
  `wind_triangle_ideal` (true flow angles);
- `inversion`: `model_inversion`, the wind and the unmeasured alpha, beta that make the
  measured controls and states a trim of the in-house model (batched weighted least squares);
- `orbit`: `orbit_fit`, the horizontal wind from GNSS velocity alone over a full orbit (the
  hodograph's circle) and the pitot's scale against its radius;
- `floor`: `error_covariance` / `floor_rmse`, the first-order error-propagation floor.

May import: numpy, scipy, `wind_factory.errors`, `fileio`, `dataset`, `model` (the in-house
physics the inversion and the floor use), `randomise` and `sensors` (the noise figures).
Not the trims' solvers, the factory, the flights or the learning side.
"""

from .triangle import (
                       IDEAL_COLUMNS,
                       TRIANGLE_COLUMNS,
                       air_velocity_ned,
                       wind_triangle,
                       wind_triangle_frame,
                       wind_triangle_ideal,
                       wind_triangle_ideal_frame,
)

__all__ = ["wind_triangle", "wind_triangle_ideal", "wind_triangle_frame", "wind_triangle_ideal_frame",
           "air_velocity_ned", "TRIANGLE_COLUMNS", "IDEAL_COLUMNS"]
from .floor import error_covariance, floor_rmse
from .inversion import InversionResult, model_inversion
from .orbit import OrbitFit, OrbitFitError, orbit_fit

__all__ += ["model_inversion", "InversionResult", "error_covariance", "floor_rmse"]
__all__ += ["orbit_fit", "OrbitFit", "OrbitFitError"]
