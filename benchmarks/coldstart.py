"""First start on a fresh machine: ``python -m benchmarks.coldstart [--json OUT] [--keep]``.

What a new user does, timed: a copy of the checkout (its tracked and not-ignored files, no build
artefacts) in an empty temporary folder, a new virtual environment (``python -m venv``), the
README's install (``pip install -e .``, build isolation on, ``--no-cache-dir``, packages from
the index), then

- ``graspcore --help``;
- the first ``graspcore analyze samples/ellipse.json`` (nothing cached: no bytecode of the
  checkout, no kernel cache);
- a warm ``graspcore analyze samples/ellipse.json`` (median of three).

Each command's wall time (``perf_counter``) and CPU time (user + system of the child, from
``getrusage``) are printed and, with ``--json``, written as a JSON object. On a machine shared
with other work the wall time is the noisier of the two.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = "samples/ellipse.json"


def _timed(cmd: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, subprocess.CompletedProcess[str]]:
    """Run ``cmd``; (wall s, CPU s of the child, the completed process). Raises on failure."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return wall, cpu, proc


def _copy_checkout(dest: Path) -> None:
    """The checkout's tracked and untracked-but-not-ignored files (no .so, no caches)."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT, capture_output=True, check=True,
    ).stdout.split(b"\0")  # fmt: skip
    for rel in filter(None, listed):
        src = ROOT / os.fsdecode(rel)
        if not src.is_file():
            continue  # deleted in the work tree
        target = dest / os.fsdecode(rel)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)


def run(keep: bool = False) -> dict[str, object]:
    """Make the fresh install and time it and the first commands; returns the figures."""
    base = Path(tempfile.mkdtemp(prefix="graspcore-coldstart-"))
    try:
        src, venv = base / "checkout", base / "venv"
        _copy_checkout(src)
        # the machine's own pip configuration (index, mirrors) stays; this checkout must not leak in
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        env["PIP_NO_CACHE_DIR"] = "1"
        env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
        wall_venv, _, _ = _timed([sys.executable, "-m", "venv", str(venv)], base, env)
        bindir = venv / "bin"
        env["PATH"] = f"{bindir}{os.pathsep}{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(venv)
        pip = [str(bindir / "python"), "-m", "pip", "install", "--no-cache-dir"]
        wall_install, cpu_install, _ = _timed([*pip, "-e", "."], src, env)
        graspcore = str(bindir / "graspcore")
        help_wall, help_cpu, _ = _timed([graspcore, "--help"], src, env)
        first_wall, first_cpu, first = _timed([graspcore, "analyze", SAMPLE], src, env)
        warm = [_timed([graspcore, "analyze", SAMPLE], src, env)[:2] for _ in range(3)]
        help_warm = [_timed([graspcore, "--help"], src, env)[:2] for _ in range(3)]
        return {
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_avg": os.getloadavg(),
            "venv_s": wall_venv,
            "install_wall_s": wall_install,
            "install_cpu_s": cpu_install,
            "help_first_wall_s": help_wall,
            "help_first_cpu_s": help_cpu,
            "help_warm_wall_s": statistics.median(w for w, _ in help_warm),
            "help_warm_cpu_s": statistics.median(c for _, c in help_warm),
            "analyze_first_wall_s": first_wall,
            "analyze_first_cpu_s": first_cpu,
            "analyze_warm_wall_s": statistics.median(w for w, _ in warm),
            "analyze_warm_cpu_s": statistics.median(c for _, c in warm),
            "seeds_listed": sum(1 for line in first.stdout.splitlines() if line[:4].strip().isdigit()),
            "folder": str(base) if keep else None,
        }
    finally:
        if not keep:
            shutil.rmtree(base, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.coldstart", description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="OUT", help="write the figures as JSON")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (its path is printed)")
    args = parser.parse_args(argv)
    res = run(keep=args.keep)
    wall, cpu = res["install_wall_s"], res["install_cpu_s"]
    print(f"fresh venv + pip install -e . (no caches): {wall:.1f} s wall, {cpu:.1f} s cpu")
    for name, key in (("graspcore --help (first)", "help_first"), ("graspcore --help (warm)", "help_warm"),
                      (f"first graspcore analyze {SAMPLE}", "analyze_first"),
                      (f"warm graspcore analyze {SAMPLE}", "analyze_warm")):  # fmt: skip
        print(f"{name}: {res[key + '_wall_s']:.2f} s wall, {res[key + '_cpu_s']:.2f} s cpu")
    print(f"({res['cpus']} CPUs, load {res['load_avg'][0]:.2f}; {res['seeds_listed']} seeds listed)")  # type: ignore[index]
    if res["folder"]:
        print(f"kept: {res['folder']}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
