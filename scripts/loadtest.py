#!/usr/bin/env python
"""Load test of the explorer on loopback (see app/loadtest.py).

Usage: ``python scripts/loadtest.py --clients 20 --seconds 60 --rate 20``
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from app.loadtest import main

if __name__ == "__main__":
    raise SystemExit(main())
