"""``python -m derive [--check]``: regenerate ``generated/`` or check it is current."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from derive.codegen import ROOT, render, stale


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m derive",
        description="Derive the 7-DOF platform model (and its variant with a seated "
                    "occupant) with SymPy and emit generated/.",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 naming the files in generated/ that are stale",
    )
    parser.add_argument(
        "--generated",
        metavar="DIR",
        help="check or write the files in DIR instead of generated/ (for tests)",
    )
    args = parser.parse_args(argv)
    files = render()
    out_of_date = stale(files, args.generated)
    if args.generated is not None:
        files = {Path(args.generated) / p.name: t for p, t in files.items()}
    if args.check:
        if out_of_date:
            names = ", ".join(_shown(p) for p in out_of_date)
            print(f"generated/ is stale: run python -m derive ({names})", file=sys.stderr)
            return 1
        print(f"generated/ is up to date ({len(files)} files)")
        return 0
    for path in out_of_date:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(files[path])
        print(f"wrote {_shown(path)}")
    if not out_of_date:
        print(f"generated/ already up to date ({len(files)} files)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
