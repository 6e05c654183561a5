"""Compare two ``uavgames reproduce --json`` outputs row by row (exact text).

    uavgames reproduce --json > after.json
    python tools/compare_reproduce.py tests/data/reproduce_rows_801de03.json after.json

Prints every field that differs and exits 1 when any does (0 when the rows are identical).
"""

from __future__ import annotations

import json
import sys


def main(before: str, after: str) -> int:
    a = json.load(open(before))["rows"]
    b = json.load(open(after))["rows"]
    diffs = 0
    if len(a) != len(b):
        print(f"row count differs: {len(a)} vs {len(b)}")
        diffs += 1
    for i, (x, y) in enumerate(zip(a, b)):
        for key in sorted(set(x) | set(y)):
            if x.get(key) != y.get(key):
                diffs += 1
                print(f"row {i} ({x.get('experiment', '?')[:60]}), {key}:\n  before: {x.get(key)}\n  after:  {y.get(key)}")
    print(f"{len(b)} rows compared, {diffs} difference(s)")
    return 1 if diffs else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
