#!/usr/bin/env bash
# The project's test command (README): installs what the tests need, builds, runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
# Formatting is part of the contract (rustfmt.toml): unformatted code fails the run before anything is built.
if ! cargo fmt --all --check >/dev/null; then
    echo "unformatted code: run 'cargo fmt --all' ($(cargo fmt --all --check 2>/dev/null | grep -c "^Diff in") places)" >&2
    exit 1
fi
bash scripts/setup-venv.sh
# ecospy's native library links oneTBB (libtbb.so.12), which Debian ships as libtbb12.
if ! ldconfig -p | grep -q 'libtbb\.so\.12'; then
    echo "libtbb12 missing: installing it (apt)" >&2
    apt-get update -qq && apt-get install -y -qq libtbb12
fi
# The fmi crate (the independent importer of the FMI tests) runs bindgen, which loads libclang.
if ! bash scripts/has-libclang.sh; then
    echo "libclang missing: installing libclang-dev (apt)" >&2
    apt-get update -qq && apt-get install -y -qq libclang-dev
fi
# The HTML report is rendered in headless Chromium (orchestrator/tests/report_render.rs).
if ! command -v chromium >/dev/null 2>&1; then
    apt-get update -qq && apt-get install -y -qq chromium
fi
# A cold debug build of the workspace needs about 10 GB; say so before the linker dies of a full disk.
target_dir="${CARGO_TARGET_DIR:-target}"
mkdir -p "$target_dir"
free_kb=$(df -Pk "$target_dir" | awk 'NR==2 {print $4}')
if [ "${free_kb:-0}" -lt $((12 * 1024 * 1024)) ]; then
    echo "warning: only $((free_kb / 1024)) MB free under $target_dir; a cold build needs about 12 GB" >&2
fi
cargo test --workspace --no-fail-fast 2>&1
