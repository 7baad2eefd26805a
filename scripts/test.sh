#!/usr/bin/env bash
# pumaga's whole test suite, from a fresh clone: formatting and clippy lints, Rust tests of
# every crate, then the Python wheel built by maturin, installed into a fresh virtual
# environment, and its pytest suite.
# Usage: scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# Lints first (they take a minute): formatting and clippy, warnings as errors, where the
# toolchain has the components.
if cargo fmt --version >/dev/null 2>&1; then
    echo "== cargo fmt --check"
    cargo fmt --all -- --check
else
    echo "== rustfmt is not installed here: formatting not checked"
fi
if cargo clippy --version >/dev/null 2>&1; then
    echo "== cargo clippy (warnings are errors)"
    cargo clippy --workspace --all-targets --locked -- -D warnings
else
    echo "== clippy is not installed here: lints not checked"
fi

# The property tests (proptest) draw their cases from a fixed seed here, so that a run is
# reproducible; `cargo test` without it explores fresh cases.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261222}"
echo "== cargo test --workspace (proptest seed $PROPTEST_RNG_SEED)"
cargo test --workspace --locked

echo "== Python: fresh virtual environment, wheel build, pytest"
rm -rf .venv
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.7,<2" "pytest>=7" "numpy>=1.21" "matplotlib>=3.5" \
    "meshcat>=0.3.2" "mypy>=1.8" "ray>=2.9" "distributed>=2023.1"
# The viewer's browser test (python/tests/test_viz.py) needs a headless Chromium (WebGL by
# SwiftShader); install it where we can, else that test is skipped.
if ! command -v chromium >/dev/null 2>&1 && ! command -v chromium-browser >/dev/null 2>&1 \
        && ! command -v google-chrome >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== installing chromium for the viewer's browser test"
        (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
            || echo "== chromium could not be installed: the browser test will be skipped"
    else
        echo "== no chromium here: the viewer's browser test will be skipped"
    fi
fi
rm -rf target/wheels
.venv/bin/maturin build --release --quiet --out target/wheels
.venv/bin/python -m pip install --quiet --force-reinstall target/wheels/pumaga-*.whl
# Run from outside the source tree so that the installed package, not python/, is tested.
(cd python/tests && ../../.venv/bin/python -m pytest -q .)
