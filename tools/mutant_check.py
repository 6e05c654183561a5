"""Check given test files against chosen mutants of a mutmut folder, without a new mutmut run.

mutmut drops its cached verdicts when the test selection changes, so after writing a new test the
quick question "does it kill these survivors?" is answered here: each mutant runs in a fresh
``python -m pytest`` process (``MUTANT_UNDER_TEST=NAME``, the way mutmut's trampoline reads it once
at import), from inside the mutants folder, with the test files copied in from the repository.
No fork of a process that has imported cvxpy or a thread pool, so no fork artefacts (the "timeouts"
of the delay LMI tests under mutmut were those).

    python tools/mutant_check.py out/mutants-roots tests/delay/test_roots_oracles.py < names.txt
    python tools/mutation.py --mutants-dir out/mutants-roots -- results | python tools/mutant_check.py ...

Names are read from stdin, one per line (a ``mutmut results`` line ``name: survived`` is accepted).
The real code (no mutant) must pass the tests first, or nothing is reported.

``--in-process`` runs every mutant in ONE pytest process (``set_mutant_under_test`` between
``pytest.main`` calls): no import cost per mutant (cvxpy, scipy), so several times faster for
pure-function code, but a mutant that corrupts module state can leak into the next one; a
per-mutant alarm stops a hung mutant (``timeout``).  Prints one line per
mutant, ``killed`` / ``survived`` / ``timeout``, and a count at the end; ``--json`` prints them as
strict JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path


def _run(folder: Path, tests: list[str], name: str, timeout: float) -> str:
    env = dict(os.environ, MUTANT_UNDER_TEST=name, PYTHONPATH="src", OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-n", "0", "-p", "no:cacheprovider", *tests]
    try:
        proc = subprocess.run(cmd, cwd=folder, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout"
    if proc.returncode == 0:
        return "survived"
    if proc.returncode == 1:
        return "killed"
    raise SystemExit(f"pytest exited {proc.returncode} under {name!r} (not a test failure):\n{proc.stdout[-2000:]}"
                     f"{proc.stderr[-2000:]}")


def _worker(tests: list[str], timeout: float) -> int:
    """--in-process: run from inside the mutants folder; names on stdin, ``name: verdict`` on stdout."""
    import signal

    import pytest
    from mutmut.mutation.trampoline import set_mutant_under_test

    def alarm(signum, frame):
        raise KeyboardInterrupt("mutant timeout")

    signal.signal(signal.SIGALRM, alarm)
    for line in sys.stdin:
        name = line.strip()
        set_mutant_under_test(name)
        signal.alarm(max(1, int(timeout)))
        try:
            code = pytest.main(["-x", "-q", "-n", "0", "-p", "no:cacheprovider", "--no-header", "-o",
                                "console_output_style=classic", *tests])
        except KeyboardInterrupt:
            code = 2
        finally:
            signal.alarm(0)
        verdict = {0: "survived", 1: "killed", 2: "timeout"}.get(int(code), f"error {int(code)}")
        print(f"@@ {name}: {verdict}", flush=True)
    return 0


def _in_process(folder: Path, tests: list[str], names: list[str], timeout: float) -> dict[str, str]:
    env = dict(os.environ, MUTANT_UNDER_TEST="", PYTHONPATH="src", OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(folder), *tests, "--timeout", str(timeout)]
    proc = subprocess.Popen(cmd, cwd=folder, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    proc.stdin.write("".join(n + "\n" for n in ["", *names]))
    proc.stdin.close()
    verdicts: dict[str, str] = {}
    for line in proc.stdout:
        if line.startswith("@@ "):
            name, verdict = line[3:].rsplit(": ", 1)
            verdict = verdict.strip()
            if name == "" and verdict != "survived":
                proc.kill()
                raise SystemExit("the tests fail on the real code (no mutant): fix them first")
            if verdict.startswith("error"):
                proc.kill()
                raise SystemExit(f"pytest {verdict} under {name!r} (not a test failure)")
            if name:
                verdicts[name] = verdict
                print(f"{name}: {verdict}", file=sys.stderr, flush=True)
    proc.wait()
    return verdicts


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="a mutants folder written by tools/mutation.py")
    ap.add_argument("tests", nargs="+", help="test files (repository paths), copied into the folder")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per mutant (default 120)")
    ap.add_argument("--json", action="store_true", help="print strict JSON instead of lines")
    ap.add_argument("--in-process", action="store_true", help="one pytest process for all mutants (see above)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return _worker(args.tests, args.timeout)
    if not (args.folder / "src").is_dir():
        raise SystemExit(f"{args.folder} is not a mutants folder (no src/ inside); run tools/mutation.py first")
    for t in args.tests:
        if not Path(t).is_file():
            raise SystemExit(f"no test file {t!r}; give paths relative to the repository root")
        dest = args.folder / t
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(t, dest)
    names = [line.split(":")[0].strip() for line in sys.stdin if line.strip()]
    if args.in_process:
        verdicts = _in_process(args.folder, args.tests, names, args.timeout)
        if not args.json:
            for name, v in verdicts.items():
                print(f"{name}: {v}")
    else:
        if _run(args.folder, args.tests, "", args.timeout) != "survived":
            raise SystemExit("the tests fail on the real code (no mutant): fix them first")
        verdicts = {}
        for name in names:
            verdicts[name] = _run(args.folder, args.tests, name, args.timeout)
            if not args.json:
                print(f"{name}: {verdicts[name]}", flush=True)
    counts = {k: sum(v == k for v in verdicts.values()) for k in ("killed", "survived", "timeout")}
    if args.json:
        print(json.dumps({"verdicts": verdicts, "counts": counts}))
    else:
        print(" ".join(f"{k} {v}" for k, v in counts.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
