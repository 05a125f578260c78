# A sweep of delta schedules sharded over a CI matrix, then merged.
# Each matrix job runs one shard (`psps sweep --shard K/N`, a stable hash
# partition of the grid), uploads its folder as an artifact; the merge job
# downloads them all and runs `psps merge`.
#
# Trigger it by hand (Actions > sweep > Run workflow), optionally with another
# grid file and shard count. Keep `shards` in step with the matrix below.
name: sweep

on:
  workflow_dispatch:
    inputs:
      grid:
        description: "grid file (TOML) in the repository"
        default: "scenes/sweeps/feeding-2d-schedules.toml"
        required: true

env:
  CARGO_TERM_COLOR: never
  SHARDS: 4

jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v5
      - uses: actions/cache@v5
        with:
          path: |
            ~/.cargo/registry
            ~/.cargo/git
            target
          key: psps-${{ runner.os }}-${{ hashFiles('Cargo.lock') }}
      - name: build
        run: cargo build --release --bin psps
      - name: sweep shard ${{ matrix.shard }}/${{ env.SHARDS }}
        run: |
          ./target/release/psps sweep --grid "${{ inputs.grid }}" \
            --shard ${{ matrix.shard }}/${{ env.SHARDS }} --out out/shard-${{ matrix.shard }}
      - uses: actions/upload-artifact@v6
        with:
          name: shard-${{ matrix.shard }}
          path: out/shard-${{ matrix.shard }}

  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v5
      - uses: actions/cache@v5
        with:
          path: |
            ~/.cargo/registry
            ~/.cargo/git
            target
          key: psps-${{ runner.os }}-${{ hashFiles('Cargo.lock') }}
      - name: build
        run: cargo build --release --bin psps
      - uses: actions/download-artifact@v7
        with:
          path: out/shards
      - name: merge
        run: ./target/release/psps merge out/shards/shard-* --out out/merged
      - uses: actions/upload-artifact@v6
        with:
          name: merged
          path: out/merged
