"""Logs as they come (issue 20): which estimator a log can feed (`requirements`), generic
CSV / Parquet logs with an optional linear mapping (`generic`), resampling onto one time grid
(`resample`), ArduPilot DataFlash logs (`dataflash`), and the one entry point that reads any
of them (`sources.load_any`), with the rule that a log's own noise is never doubled."""
