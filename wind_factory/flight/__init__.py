"""Time-domain flights (issue 12): missions, an autopilot, JSBSim simulation with Dryden
turbulence, the log schema, steady-segment detection, wind EKFs, a PX4 ULog reader.
Physics side: never imports the learning side (cnn, torch).

May import: `wind_factory.jsbsim`, `model`, `trim` (a leg's starting trim), `sensors`,
`estimation`, `runner` (many flights are tasks of one runner), `factory.aircraft` (the
aircraft resolution the factory uses too), `errors`, `fileio`, `cliargs`. Never the
learning side.
"""
