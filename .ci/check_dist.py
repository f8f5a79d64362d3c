"""Check that the built sdist and wheel carry what they should (run by .ci/run)."""

from __future__ import annotations

import sys
import tarfile
import zipfile
from pathlib import Path


def main(folder):
    folder = Path(folder)
    (wheel,) = folder.glob("skcontact-*.whl")
    (sdist,) = folder.glob("skcontact-*.tar.gz")
    names = zipfile.ZipFile(wheel).namelist()
    required = [
        "skcontact/__init__.py",
        "skcontact/cli.py",
        "skcontact/kernels/_unrolled.py",
        "skcontact/datasets/__init__.py",
        "skcontact/experiments/__init__.py",
    ]
    missing = [r for r in required if r not in names]
    stray = [n for n in names if n.startswith(("tests/", "benchmarks/", "docs/")) or ".pyc" in n]
    if not any(n.endswith("entry_points.txt") for n in names):
        missing.append("entry_points.txt (the skcontact console script)")
    members = tarfile.open(sdist).getnames()
    root = members[0].split("/")[0]
    for r in ["README.md", "LICENSE", "pyproject.toml", "skcontact/__init__.py"]:
        if f"{root}/{r}" not in members:
            missing.append(f"sdist: {r}")
    if missing or stray:
        print(f"missing: {missing}\nunexpected: {stray[:10]}")
        return 1
    print(f"{wheel.name}: {len(names)} files; {sdist.name}: {len(members)} members; contents ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
