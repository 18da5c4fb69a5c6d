#!/usr/bin/env bash
# Build the release artifacts into dist/: one abi3 wheel (CPython >= 3.9) for manylinux2014
# (glibc 2.17, x86_64), its library stripped, and the sdist. The tools are the pinned ones of
# requirements-wheels.txt (maturin, and zig from the ziglang package), installed into
# target/wheel-tools on first use. Prints the artifacts' names and sizes.
#
#   scripts/build-wheels.sh            # dist/advrob-VERSION-cp39-abi3-manylinux_2_17_x86_64...whl
#                                      # and dist/advrob-VERSION.tar.gz
# Environment: PYTHON (for the tools' venv, default python3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
say() { printf 'build-wheels: %s\n' "$*" >&2; }
tools="$root/target/wheel-tools"
want="$(sha256sum requirements-wheels.txt | cut -d' ' -f1)"
if [ "$(cat "$tools/.requirements.sha" 2>/dev/null)" != "$want" ]; then
    say "installing maturin and zig (requirements-wheels.txt) into target/wheel-tools"
    rm -rf "$tools"
    "${PYTHON:-python3}" -m venv "$tools"
    "$tools/bin/python" -m pip install --quiet --progress-bar off -r requirements-wheels.txt
    echo "$want" > "$tools/.requirements.sha"
fi
rm -rf dist
# An explicit --target keeps zig's build apart from the extension .venv uses (target/release).
say "building the manylinux2014 abi3 wheel (release, zig; about 3 minutes on 2 cores the first time)"
PATH="$tools/bin:$PATH" maturin build --release --strip --zig --compatibility manylinux2014 \
    --target x86_64-unknown-linux-gnu --out dist --color never
say "building the sdist"
PATH="$tools/bin:$PATH" maturin sdist --out dist
say "built:"
ls -l dist >&2
