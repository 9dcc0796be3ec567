#!/usr/bin/env python
"""Cross-check the trim methods: see wind_factory/trim/crosscheck.py."""
from wind_factory.trim.crosscheck import main

if __name__ == "__main__":
    raise SystemExit(main())
