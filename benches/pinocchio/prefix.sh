#!/usr/bin/env bash
# Prints the install prefix of Pinocchio's pip wheel (its headers, libraries and
# example-robot-data), or fails saying what to install.
set -euo pipefail
prefix=$(python3 -c "import sys,pathlib
for p in map(pathlib.Path, sys.path):
    d = p / 'cmeel.prefix'
    if (d / 'include/pinocchio').is_dir(): print(d); break")
[ -n "$prefix" ] || { echo "Pinocchio's wheel not found: pip install pin cmeel-eigen cmeel-urdfdom-headers" >&2; exit 1; }
echo "$prefix"
