#!/usr/bin/env bash
# Create the repo's virtual environment (.venv) and build the extension into it, saying what it
# does on stderr. Idempotent and quiet when nothing changed: pip runs only when
# requirements-dev.txt changed, maturin only when the Rust sources, a Cargo file or
# pyproject.toml changed (a hash of them is kept in .venv/.extension.sha), so a second run
# costs a few hundredths of a second.
#
# Environment: PYTHON (the interpreter for .venv, default python3; 3.11 or newer, which the
# pinned tools need); ADVROB_PROFILE (the Cargo profile of the extension: release, the default,
# for ./run.sh; ./test.sh asks for ci, whose dependencies its Rust tests share). The last build of
# each profile is kept in .venv, so going back and forth between ./run.sh and ./test.sh copies a
# library instead of rebuilding it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/.venv"
python="${PYTHON:-python3}"
say() { printf 'bootstrap: %s\n' "$*" >&2; }

# What the extension is built from: Rust sources, Cargo files, pyproject.toml (maturin's config).
# riccati-fixed is in it: riccati's nalgebra feature (on in the extension) uses it.
profile="${ADVROB_PROFILE:-release}"
case "$profile" in
    release | ci) ;;
    *) say "error: ADVROB_PROFILE must be release or ci, got '$profile'"; exit 1 ;;
esac
source_hash() {
    {
        find crates/riccati/src crates/riccati-fixed/src crates/advrob-py/src -type f -name '*.rs' \
            | LC_ALL=C sort | xargs sha256sum
        sha256sum Cargo.toml Cargo.lock crates/riccati/Cargo.toml crates/riccati-fixed/Cargo.toml \
            crates/advrob-py/Cargo.toml pyproject.toml
        echo "profile $profile"
    } | sha256sum | cut -d' ' -f1
}
req_stamp="$venv/.requirements-dev.sha"
ext_stamp="$venv/.extension.sha"
ext_lib="$root/python/advrob/_core.abi3.so"
# The last build of this profile, kept beside its hash.
kept_lib="$venv/.extension-$profile.so"
kept_stamp="$venv/.extension-$profile.sha"
req_want="$(sha256sum requirements-dev.txt | cut -d' ' -f1)"
ext_want="$(source_hash)"
have_ext() { [ -f "$ext_lib" ]; }
if [ -x "$venv/bin/python" ] && [ "$(cat "$req_stamp" 2>/dev/null)" = "$req_want" ]; then
    if [ "$(cat "$ext_stamp" 2>/dev/null)" = "$ext_want" ] && have_ext; then
        exit 0  # nothing changed since the last build
    fi
    if [ "$(cat "$kept_stamp" 2>/dev/null)" = "$ext_want" ] && [ -f "$kept_lib" ] && have_ext; then
        # The package is installed (editable) already; only the library differs.
        cp "$kept_lib" "$ext_lib"
        echo "$ext_want" > "$ext_stamp"
        say "advrob._core: the kept $profile build of these sources"
        exit 0
    fi
fi

# 1. The tools: Rust first, since the build needs it and the Python step takes a minute.
msrv="$(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)"
if ! command -v cargo >/dev/null 2>&1 || ! command -v rustc >/dev/null 2>&1; then
    say "error: needs the Rust toolchain (cargo and rustc $msrv or newer): install it with rustup (https://rustup.rs), then run this again"
    exit 1
fi
rust="$(rustc --version | cut -d' ' -f2)"
if [ "$(printf '%s\n%s\n' "$msrv" "$rust" | sort -V | head -1)" != "$msrv" ]; then
    say "error: rustc $rust is older than the $msrv this workspace needs: run 'rustup update stable', then run this again"
    exit 1
fi
if ! command -v "$python" >/dev/null 2>&1 \
    || ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    say "error: needs Python 3.11 or newer with venv as '$python' (the pinned tools in requirements-dev.txt need 3.11; set PYTHON=/path/to/python3.x to use another)"
    exit 1
fi
say "[1/3] tools: rustc $rust (>= $msrv), $("$python" --version 2>&1)"

# 2. The virtual environment and the pinned Python tools.
if [ ! -x "$venv/bin/python" ]; then
    say "[2/3] creating .venv"
    "$python" -m venv "$venv"
fi
if [ "$(cat "$req_stamp" 2>/dev/null)" != "$req_want" ]; then
    count="$(grep -cE '^[A-Za-z0-9]' requirements-dev.txt)"
    say "[2/3] installing the $count pinned tools of requirements-dev.txt and their dependencies into .venv (a few minutes the first time: 3m32s measured on 2 busy cores; log in .venv/pip.log)"
    log="$venv/pip.log"
    {
        "$venv/bin/python" -m pip install --progress-bar off --upgrade pip \
            && "$venv/bin/python" -m pip install --progress-bar off -r requirements-dev.txt
    } >"$log" 2>&1 < /dev/null &
    pid=$!
    # Progress: one line per package pip starts on, while it works.
    tail -n +1 -F --pid="$pid" "$log" 2>/dev/null | {
        n=0
        while IFS= read -r line; do
            case "$line" in Collecting\ *) n=$((n + 1)); printf '  %3d %s\n' "$n" "${line#Collecting }" >&2 ;; esac
        done
    } &
    reader=$!
    if ! wait "$pid"; then
        wait "$reader" 2>/dev/null || true
        say "error: pip failed; the end of .venv/pip.log:"
        tail -20 "$log" >&2
        exit 1
    fi
    wait "$reader" 2>/dev/null || true
    echo "$req_want" > "$req_stamp"
    say "[2/3] $(grep -o '^Successfully installed.*' "$log" | wc -w | awk '{print ($1 > 2 ? $1 - 2 : 0)}') packages installed"
else
    say "[2/3] .venv: the pinned tools are installed"
fi

# 3. The extension: maturin develop builds the library and installs advrob (editable).
if [ "$(cat "$ext_stamp" 2>/dev/null)" != "$ext_want" ] || ! have_ext; then
    say "[3/3] building the Rust extension advrob._core (profile $profile; the first build takes minutes, 10m52s measured on 2 busy cores; a small change seconds)"
    # pip's "Ignoring X: markers ... don't match" lines (the optional extras) say nothing.
    VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop --profile "$profile" --color never 2>&1 < /dev/null \
        | { grep --line-buffered -v -E '^Ignoring .*: markers' || true; } >&2
    echo "$ext_want" > "$ext_stamp"
    cp "$ext_lib" "$kept_lib"
    echo "$ext_want" > "$kept_stamp"
    say "[3/3] done: advrob is installed in .venv (.venv/bin/advrob, .venv/bin/python)"
fi
