"""Two commits of the Rust core, interleaved: ``riccati::dare`` at n = 2 to 64.

Run: ``python3 benches/rust_two_builds.py BEFORE [AFTER] [--rounds 11]`` (commits or other
revisions; ``AFTER`` defaults to ``HEAD``). For instance ``581b70e`` is the last commit before
the small-problem work (issue 18), whose figures that issue quotes.

Each revision is checked out with ``git worktree add --detach`` in a temporary directory,
``benches/rust_dare_loop.rs`` of *this* checkout is copied into its ``crates/riccati/examples/``
(so both builds time the same program) and built there with ``cargo build --release``. The
two programs then run alternately, ``--rounds`` times per case and in alternating order, each
run timing about ``--target`` seconds of solves: on a shared, noisy machine only such paired
timings compare. Before timing, both builds must solve the same problems and agree on the sum
of ``|X_ij|`` to ``1e-9`` relative, otherwise the case is reported as a mismatch.

Prints, per case, each build's median microseconds per solve and the median (and the range
without the extreme rounds) of the paired ratios before / after.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LOOP = REPO / "benches" / "rust_dare_loop.rs"
CASES = ((2, 1), (4, 1), (8, 1), (4, 2), (8, 4), (16, 4), (32, 8), (64, 16))
LINE = re.compile(r"solved (\d+) of (\d+), checksum (\S+), (\S+) us/solve")


def build(rev: str, tree: Path) -> Path:
    """The loop program built from ``rev``'s sources checked out at ``tree``; its binary."""
    root = tree.parent
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), rev], check=True)
    shutil.copy(LOOP, tree / "crates" / "riccati" / "examples" / "rust_dare_loop.rs")
    target = root / f"target-{tree.name}"
    cmd = ["cargo", "build", "--release", "-p", "riccati", "--example", "rust_dare_loop", "--target-dir", str(target)]
    print(f"building {rev}: {' '.join(cmd)}", file=sys.stderr, flush=True)
    subprocess.run(cmd, cwd=tree, check=True)
    binary = root / f"rust_dare_loop-{tree.name}"
    shutil.copy(target / "release" / "examples" / "rust_dare_loop", binary)
    return binary


def run(binary: Path, n: int, m: int, reps: int) -> tuple[int, float, float]:
    """``(solved, checksum, us per solve)`` of one run."""
    out = subprocess.run([str(binary), str(n), str(m), str(reps)], check=True, capture_output=True, text=True)
    hit = LINE.search(out.stdout)
    if hit is None:
        raise RuntimeError(f"{binary} printed {out.stdout!r}")
    return int(hit[1]), float(hit[3]), float(hit[4])


def compare(binaries: list[Path], n: int, m: int, rounds: int, target: float) -> str:
    """One case's table row."""
    probes = [run(b, n, m, 1) for b in binaries]
    (s0, c0, _), (s1, c1, _) = probes
    if s0 != s1 or abs(c0 - c1) > 1e-9 * max(abs(c0), abs(c1)):
        return f"| {n} | {m} | mismatch: solved {s0} vs {s1}, checksums {c0:.12e} vs {c1:.12e} | | |"
    # Each build times about `target` seconds per run (64 problems per repetition).
    reps = [max(1, round(target / (64e-6 * us))) for _, _, us in probes]
    times: list[list[float]] = [[], []]
    for k in range(rounds):
        order = (0, 1) if k % 2 == 0 else (1, 0)
        for i in order:
            times[i].append(run(binaries[i], n, m, reps[i])[2])
    ratios = sorted(a / b for a, b in zip(*times))
    inner = ratios[1:-1] if len(ratios) > 2 else ratios
    before, after = (statistics.median(t) for t in times)
    return (
        f"| {n} | {m} | {before:.3f} us | {after:.3f} us | {statistics.median(ratios):.2f}x "
        f"({inner[0]:.2f}-{inner[-1]:.2f}) | {s0}/64 |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before")
    p.add_argument("after", nargs="?", default="HEAD")
    p.add_argument("--rounds", type=int, default=11)
    p.add_argument("--target", type=float, default=0.05, help="seconds of solves per run")
    args = p.parse_args()
    if args.rounds < 1 or not args.target > 0:
        p.error("--rounds must be at least 1 and --target positive")
    root = Path(tempfile.mkdtemp(prefix="rust_two_builds-"))
    trees = []
    try:
        binaries = []
        for label, rev in (("before", args.before), ("after", args.after)):
            trees.append(root / label)
            binaries.append(build(rev, trees[-1]))
        print(f"`riccati::dare`, {args.before} (before) vs {args.after} (after), {args.rounds} rounds\n")
        print("| n | m | before | after | before / after | solved |")
        print("|---:|---:|---:|---:|---:|---:|")
        for n, m in CASES:
            print(compare(binaries, n, m, args.rounds, args.target), flush=True)
    finally:
        for tree in trees:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False)
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
