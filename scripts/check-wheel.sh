#!/usr/bin/env bash
# Check the wheel in dist/ (scripts/build-wheels.sh) as a user gets it: its tag is manylinux2014
# abi3, its library is stripped and needs no glibc symbol newer than 2.17, and it carries the
# example configuration; then, for each Python given (default: the oldest and the newest CPython
# found, 3.9 or newer), in a clean venv outside the repository:
#   - the wheel alone: `advrob --version`, `python -m advrob --help`, the README's first example
#     (its first ```python block), and the default command saying in one line which extra it needs;
#   - with the figures extra: `advrob reproduce --quick --figure 2 --out DIR`.
#
#   scripts/check-wheel.sh [PYTHON...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
say() { printf 'check-wheel: %s\n' "$*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

shopt -s nullglob
wheels=("$root"/dist/advrob-*.whl)
sdists=("$root"/dist/advrob-*.tar.gz)
[ ${#wheels[@]} -eq 1 ] || fail "expected one wheel in dist/, found ${#wheels[@]} (run scripts/build-wheels.sh)"
[ ${#sdists[@]} -eq 1 ] || fail "expected one sdist in dist/, found ${#sdists[@]}"
wheel="${wheels[0]}"
name="$(basename "$wheel")"
case "$name" in
    *-cp39-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64.whl | *-cp39-abi3-manylinux_2_17_x86_64.manylinux2014_x86_64.whl) ;;
    *) fail "wheel tag of $name is not cp39-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64" ;;
esac

work="$(mktemp -d /tmp/advrob-wheel-check.XXXXXX)"
trap 'rm -rf "$work"' EXIT
python3 -m zipfile -e "$wheel" "$work/unpacked"
so=("$work"/unpacked/advrob/_core*.so)
[ ${#so[@]} -eq 1 ] || fail "no advrob/_core*.so in the wheel"
if readelf -S "${so[0]}" | grep -qE '\.symtab|\.debug_'; then
    fail "the library in the wheel is not stripped"
fi
newest="$(objdump -T "${so[0]}" | grep -oE 'GLIBC_[0-9.]+' | sort -uV | tail -1)"
[ "$(printf '%s\n%s\n' "$newest" GLIBC_2.17 | sort -V | tail -1)" = GLIBC_2.17 ] \
    || fail "the library needs $newest, newer than manylinux2014's GLIBC_2.17"
[ -f "$work/unpacked/advrob/configs/sweep_integrator.toml" ] || fail "the wheel lacks advrob/configs/sweep_integrator.toml"
say "$name: $(du -k "$wheel" | cut -f1) kB; library $(du -k "${so[0]}" | cut -f1) kB, stripped, newest glibc symbol $newest; example config included"

pythons=("$@")
if [ ${#pythons[@]} -eq 0 ]; then
    # Every CPython >= 3.9 on PATH or under pyenv, by version; the oldest and the newest.
    found=()
    for p in /root/.pyenv/versions/3.*/bin/python3 "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.*/bin/python3 /usr/bin/python3.* /usr/local/bin/python3.* "$(command -v python3 || true)"; do
        [ -x "$p" ] || continue
        v="$("$p" -c 'import sys; print("%d.%d" % sys.version_info[:2]) if sys.version_info >= (3, 9) else None' 2>/dev/null)" || continue
        [ -n "$v" ] && [ "$v" != None ] && found+=("$v $p")
    done
    mapfile -t sorted < <(printf '%s\n' "${found[@]}" | sort -V -u -k1,1)
    [ ${#sorted[@]} -gt 0 ] || fail "no CPython 3.9 or newer found"
    pythons=("${sorted[0]#* }")
    [ ${#sorted[@]} -gt 1 ] && pythons+=("${sorted[-1]#* }")
fi

# The README's first example, as a script.
awk '/^```python/{on=1; next} on && /^```/{exit} on' "$root/README.md" > "$work/readme_example.py"
[ -s "$work/readme_example.py" ] || fail "no \`\`\`python block in README.md"

for py in "${pythons[@]}"; do
    version="$("$py" --version 2>&1)"
    say "$version ($py): a clean venv outside the repository"
    venv="$work/venv-${version##* }"
    "$py" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --progress-bar off "$wheel"
    cd "$work"
    out="$("$venv/bin/advrob" --version)"
    [ "$out" = "advrob $(echo "$name" | cut -d- -f2)" ] || fail "advrob --version printed '$out'"
    "$venv/bin/python" -m advrob --help > /dev/null
    "$venv/bin/python" "$work/readme_example.py"
    status=0
    "$venv/bin/advrob" > "$work/default.out" 2> "$work/default.err" < /dev/null || status=$?
    if [ "$status" -ne 2 ] || [ "$(wc -l < "$work/default.err")" -ne 1 ] \
        || ! grep -q "pip install 'advrob\[figures\]'" "$work/default.err"; then
        cat "$work/default.err" >&2
        fail "without extras, advrob should exit 2 with one line naming advrob[figures] (status $status)"
    fi
    say "$version: wheel alone: --version, python -m advrob, README example ok; 'advrob' says: $(cat "$work/default.err")"
    "$venv/bin/python" -m pip install --quiet --progress-bar off "$wheel[figures]"
    start=$SECONDS
    "$venv/bin/advrob" reproduce --quick --figure 2 --no-progress --out "$work/fig-${version##* }"
    ls "$work/fig-${version##* }"/figure2_*.png > /dev/null || fail "no figure2_*.png written"
    say "$version: with advrob[figures]: reproduce --quick --figure 2 ok ($((SECONDS - start)) s)"
    cd "$root"
done
say "ok: $name on ${#pythons[@]} Python version(s)"
