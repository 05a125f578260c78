# Release binaries: on a version tag (v*), build `psps` for Linux x86_64 and
# aarch64 and macOS x86_64 and aarch64, and attach one archive per target
# (the binary, scenes/, assets/, README.md, and a .sha256) to the GitHub
# release of that tag, made here if it does not exist yet.
#
#   git tag v0.1.0 && git push origin v0.1.0     # the tag must equal Cargo.toml's version
#
# A user unpacks an archive and runs `./psps run` inside the folder: the scene
# files and the bundled assets are found relative to the working directory.
# Linux builds run on Ubuntu 22.04 (glibc 2.35), so the binaries also run on
# Debian 12 and other distributions of that age or newer; aarch64 builds on
# GitHub's arm64 runner natively. Both macOS targets build on the arm64 runner
# (Apple's toolchain cross-compiles to x86_64), and only the native one is run.
name: release

on:
  push:
    tags: ["v*"]

permissions:
  contents: write

env:
  CARGO_TERM_COLOR: never
  RUST_TOOLCHAIN: "1.95.0" # as in ci.yml: the toolchain .ci/run runs on

jobs:
  release:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v5
      - name: the tag matches the version in Cargo.toml
        run: |
          version=$(cargo metadata --no-deps --format-version 1 |
            jq -r '.packages[] | select(.name == "psps-bench") | .version')
          if [ "v$version" != "$GITHUB_REF_NAME" ]; then
            echo "::error::tag $GITHUB_REF_NAME but Cargo.toml says version $version"
            exit 1
          fi
      - name: create the release
        env:
          GH_TOKEN: ${{ github.token }}
        run: |
          gh release view "$GITHUB_REF_NAME" >/dev/null 2>&1 ||
            gh release create "$GITHUB_REF_NAME" --verify-tag --title "$GITHUB_REF_NAME" --generate-notes

  build:
    needs: release
    strategy:
      fail-fast: false
      matrix:
        include:
          - target: x86_64-unknown-linux-gnu
            os: ubuntu-22.04
            native: true
          - target: aarch64-unknown-linux-gnu
            os: ubuntu-22.04-arm
            native: true
          - target: x86_64-apple-darwin
            os: macos-latest
            native: false
          - target: aarch64-apple-darwin
            os: macos-latest
            native: true
    runs-on: ${{ matrix.os }}
    steps:
      - uses: actions/checkout@v5
      - name: toolchain
        run: |
          rustup toolchain install "$RUST_TOOLCHAIN" --profile minimal --target ${{ matrix.target }}
          rustup default "$RUST_TOOLCHAIN"
      - uses: Swatinem/rust-cache@v2
        with:
          key: ${{ matrix.target }}
      - name: build
        run: cargo build --release --locked --bin psps --target ${{ matrix.target }}
      - name: package
        id: package
        shell: bash
        run: |
          name="psps-${GITHUB_REF_NAME}-${{ matrix.target }}"
          mkdir "$name"
          cp "target/${{ matrix.target }}/release/psps" README.md "$name/"
          cp -R scenes assets "$name/"
          tar czf "$name.tar.gz" "$name"
          shasum -a 256 "$name.tar.gz" >"$name.tar.gz.sha256"
          echo "name=$name" >>"$GITHUB_OUTPUT"
      - name: smoke test (the unpacked archive, from another folder)
        if: matrix.native
        shell: bash
        run: |
          dir="$RUNNER_TEMP/unpacked"
          mkdir -p "$dir"
          tar xzf "${{ steps.package.outputs.name }}.tar.gz" -C "$dir"
          cd "$dir/${{ steps.package.outputs.name }}"
          ./psps --help
          ./psps run --scene feeding-2d --out "$RUNNER_TEMP/smoke"
          test -s "$RUNNER_TEMP/smoke/summary.json"
      - name: attach to the release
        env:
          GH_TOKEN: ${{ github.token }}
        run: |
          gh release upload "$GITHUB_REF_NAME" --clobber \
            "${{ steps.package.outputs.name }}.tar.gz" "${{ steps.package.outputs.name }}.tar.gz.sha256"
