"""Fails if a tracked Rust or Python source line is longer than 100 characters (not bytes)."""

import pathlib
import subprocess
import sys

LIMIT = 100
root = pathlib.Path(__file__).resolve().parent.parent
files = subprocess.run(
    ["git", "ls-files", "*.rs", "*.py", "*.pyi"],
    cwd=root,
    capture_output=True,
    text=True,
    check=True,
).stdout.split()
long = [
    f"{name}:{number}: {len(line)} characters"
    for name in files
    for number, line in enumerate((root / name).read_text("utf-8").splitlines(), 1)
    if len(line) > LIMIT
]
print("\n".join(long) or f"every line of {len(files)} files is at most {LIMIT} characters")
sys.exit(1 if long else 0)
