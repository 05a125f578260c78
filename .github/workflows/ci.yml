# CI on GitHub: the checks of .ci/run (formatting, the README's test command,
# clippy, the install command) on Linux and macOS, and the Slurm test
# (scripts/test-slurm.sh: a single-node Slurm, a 4-task array sweep, a
# cancelled and requeued task) on Linux. .ci/run is the reference: keep the
# steps below in step with it. The toolchain is pinned to the one .ci/run
# runs on, so that a new clippy lint does not fail here first.
name: ci

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: never
  RUST_TOOLCHAIN: "1.95.0"

jobs:
  checks:
    strategy:
      fail-fast: false
      matrix:
        os: [ubuntu-latest, macos-latest]
    runs-on: ${{ matrix.os }}
    steps:
      - uses: actions/checkout@v5
      - name: toolchain
        run: |
          rustup toolchain install "$RUST_TOOLCHAIN" --profile minimal --component rustfmt,clippy
          rustup default "$RUST_TOOLCHAIN"
      - uses: Swatinem/rust-cache@v2
      - name: cargo fmt --check
        run: cargo fmt --all -- --check
      - name: cargo test --release
        run: cargo test --release
      - name: cargo clippy --release --all-targets -- -D warnings
        run: cargo clippy --release --all-targets -- -D warnings
      - name: cargo install --locked --path . (a relink of the release build)
        run: scripts/test-install.sh

  slurm:
    runs-on: ubuntu-latest
    timeout-minutes: 45
    steps:
      - uses: actions/checkout@v5
      - name: toolchain
        run: |
          rustup toolchain install "$RUST_TOOLCHAIN" --profile minimal
          rustup default "$RUST_TOOLCHAIN"
      - uses: Swatinem/rust-cache@v2
      - name: build
        run: cargo build --release --locked --bin psps
      - name: scripts/test-slurm.sh (apt-get install slurm-wlm munge, array sweep, cancel + requeue)
        run: sudo env "PATH=$PATH" PSPS_BIN="$PWD/target/release/psps" scripts/test-slurm.sh
