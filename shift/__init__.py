"""Domain shift between two trim datasets, and what it costs the wind CNN (learning side:
it imports `wind_factory` and `cnn`; `wind_factory` never imports it).

Modules, one concern each:

- :mod:`shift.sources`      -- reading, validating and pairing the two datasets
- :mod:`shift.paired`       -- paired differences B - A (same specs, two sources)
- :mod:`shift.convergence`  -- specs only one source trimmed
- :mod:`shift.distribution` -- KS tests and the domain classifier
- :mod:`shift.cost`         -- the CNN trained on each, the 2 x 2 RMSE table, the ratio test
- :mod:`shift.attribution`  -- which input closes the gap
- :mod:`shift.verdict`      -- significance and minimum effects: is it a shift?
- :mod:`shift.report`       -- the report's dataclasses and report.json
- :mod:`shift.markdown`     -- the verdict lines and report.md
- :mod:`shift.figures`      -- the PNG figures
- :mod:`shift.cli`          -- ``wf-domain-shift``

May import: `cnn` and `wind_factory`. Nothing imports it.
"""
