"""Mutation testing of the math core with mutmut 3 (not part of CI; see docs/mutation.md).

The configuration is ``[tool.mutmut]`` in pyproject.toml (the whole core and its tests).  This
wrapper can narrow it for a partial run, without editing pyproject.toml, by overriding two keys
of mutmut's configuration reader:

    python tools/mutation.py [--only GLOB ...] [--tests PATH ...] -- run --max-children 1 [MUTANT_GLOB]
    python tools/mutation.py -- results          # or any other mutmut command
    python tools/mutation.py --summary           # killed / survived / timeout per module
    python tools/mutation.py --mutants-dir out/mutants-graphs --only ... -- run ...   # a separate folder

e.g. the linalg module alone, with its own tests::

    python tools/mutation.py --only 'src/uavgames/linalg/*' --tests tests/linalg -- run --max-children 1

Every mutant runs only the tests that reach the mutated function (mutmut's stats run records
them); mutants live under ``out/mutants`` (git-ignored).  ``mutmut browse`` / ``mutmut show NAME``
inspect a survivor.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path


def _override(only: list[str], tests: list[str], mutants_dir: str | None = None) -> None:
    import mutmut.configuration as conf

    real = conf._config_reader

    def reader():
        s = real()

        def get(key, default):
            if key == "only_mutate" and only:
                return only
            if key == "pytest_add_cli_args_test_selection" and tests:
                return tests
            if key == "mutants_dir" and mutants_dir:
                return mutants_dir
            return s(key, default)

        return get

    conf._config_reader = reader


def summary(mutants_dir: Path = Path("out/mutants")) -> dict[str, collections.Counter]:
    """Per module: the status of each mutant (mutmut's own exit-code table) from the ``*.meta`` files."""
    from mutmut.stats import status_by_exit_code

    out: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for meta in sorted(mutants_dir.glob("src/**/*.py.meta")):
        try:
            data = json.loads(meta.read_text())
        except json.JSONDecodeError:  # mutmut is rewriting it (a run in progress): read it once more
            time.sleep(0.5)
            try:
                data = json.loads(meta.read_text())
            except json.JSONDecodeError:
                print(f"note: {meta} is being written by a running mutmut; its module is left out",
                      file=sys.stderr)
                continue
        module = str(meta.relative_to(mutants_dir / "src"))[: -len(".py.meta")].replace("/", ".")
        for _name, code in data.get("exit_code_by_key", {}).items():
            out[module][status_by_exit_code[code]] += 1
    return out


def main(argv: list[str]) -> int:
    if "--" in argv:
        i = argv.index("--")
        ours, theirs = argv[:i], argv[i + 1:]
    else:
        ours, theirs = argv, []
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="*", default=[], help="only_mutate globs (default: pyproject's)")
    p.add_argument("--tests", nargs="*", default=[], help="test selection (default: pyproject's)")
    p.add_argument("--pytest-arg", action="append", default=[],
                   help="one more pytest argument of the test selection, e.g. --pytest-arg=--deselect=TEST_ID")
    p.add_argument("--mutants-dir", default=None,
                   help="mutants folder (default: pyproject's out/mutants); one per partial run keeps each run's "
                        "verdicts, since a changed test selection invalidates the cached ones")
    p.add_argument("--summary", action="store_true", help="print killed/survived/timeout per module")
    a = p.parse_args(ours)
    if a.summary:
        for module, c in sorted(summary(Path(a.mutants_dir or "out/mutants")).items()):
            total = sum(c.values())
            if not total:
                continue
            killed = c["killed"]
            print(f"{module:40s} {total:5d} mutants  killed {killed:5d}  survived {c['survived']:4d}  "
                  f"timeout {c['timeout']:3d}  no tests {c['no tests']:4d}  not checked {c['not checked']:4d}  "
                  f"score {100.0 * killed / total:5.1f} % (of tested: "
                  f"{100.0 * killed / max(killed + c['survived'] + c['timeout'], 1):5.1f} %)")
        return 0
    _override(a.only, a.tests + a.pytest_arg, a.mutants_dir)
    from mutmut.__main__ import cli

    return cli.main(args=theirs, prog_name="mutmut", standalone_mode=False) or 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
