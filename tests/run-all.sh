#!/usr/bin/env bash
# All the tests: Rust (unit, integration, doc), a smoke run of every bench, Python (pytest).
# Expects `pip install "./python[test]"` first (the README's install line).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
cargo bench --workspace -- --test
python3 -m pytest python/tests -q
