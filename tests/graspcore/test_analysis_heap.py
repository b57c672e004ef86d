"""The analysis keeps its grids in the heap: no page faults per analysis once one has run
(``graspcore.analysis._raise_heap_threshold``)."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# a fresh interpreter: this one has freed large blocks already, which raises glibc's threshold
_CHILD = """
import json, resource
import numpy as np
from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.formats import load_contour

part = load_contour("samples/ellipse.json")
base = np.array(part.control_points)
step = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
faults = []
for k in range(5):  # a drag: control point 0 moved, a new contour analysed each time
    pts = base.copy()
    pts[0] = base[0] * 1.05 + step * np.array([np.cos(k / 6), np.sin(k / 6)])
    contour = Contour.from_control_points(pts, part.degree)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    analyze(contour, grid=256)
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(json.dumps(faults))
"""


@pytest.mark.skipif(sys.platform != "linux" or platform.libc_ver()[0] != "glibc", reason="glibc's malloc thresholds")
def test_repeated_analyses_fault_no_pages() -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], capture_output=True, text=True, env=env, cwd=REPO, check=True, timeout=300
    )
    faults = json.loads(out.stdout.strip().splitlines()[-1])
    # the first two runs map their grids, imports and caches; before the threshold was raised
    # each later run faulted 670-1,540 pages in afresh (a refined seed grid and the 256 grid)
    assert max(faults[2:]) < 50, faults
