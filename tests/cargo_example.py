"""The command that runs one of the workspace's Rust examples from the Python tests."""

from __future__ import annotations


def cargo_example(name: str) -> list[str]:
    """``cargo run --quiet --example NAME`` from the workspace root, without ``-p``.

    Without ``-p`` cargo resolves the features of every workspace member, as the README's
    ``cargo test --workspace`` does, so the example is the one that command already built ("Fresh"
    in ``-v``). ``-p exo-sim`` (or ``-p exo-core``) resolved that package's features alone
    (num-traits' differ) and rebuilt nalgebra, exo-core, exo-sim (every joint count) and the
    example in the middle of the Python suite: ≈ 4 min on one core of CI's two. Each example name
    is in one package only (``cargo run`` refuses an ambiguous one)."""
    return ["cargo", "run", "--quiet", "--example", name]
