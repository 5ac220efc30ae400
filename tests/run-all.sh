#!/usr/bin/env bash
# All the tests: style (rustfmt, clippy, ruff, lines ≤ 100), Rust (unit, integration, doc), a
# smoke run of every bench, Python (pytest).
# Expects `pip install "./python[test]"` first (the README's install line).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings
python3 -m ruff format --check .
python3 -m ruff check .
python3 tests/line_length.py
cargo test --workspace
cargo bench --workspace -- --test
python3 -m pytest python/tests -q
