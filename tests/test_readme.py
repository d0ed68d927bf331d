"""The README's Python examples run as pasted: every ```python block, in order, in one namespace
(later blocks use the names of earlier ones), in a fresh directory. The only thing provided is the
recording the CSV example reads, ``session.csv`` (t and the four joints in degrees, written here)."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_readme_has_python_examples():
    blocks = python_blocks(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 4
    assert any("exo.compare([res, res_pid]" in b for b in blocks)


def test_readme_python_examples_run_as_pasted(tmp_path, monkeypatch):
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    t = np.arange(0.0, 4.0, 0.01)
    angles = np.degrees(
        np.column_stack([0.3 + 0.1 * np.sin(t), 0.6 + 0.2 * np.sin(t), 1.0 + 0.0 * t, 0.0 * t])
    )
    np.savetxt(
        "session.csv", np.column_stack([t, angles]), delimiter=",", header="t,SR,SP,EP,WY", comments=""
    )
    namespace: dict = {}
    for k, block in enumerate(python_blocks(README.read_text(encoding="utf-8"))):
        exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)  # noqa: S102
    assert namespace["res_pid"].ok and namespace["res_pid"].controller == "pid_tuned"
    assert (tmp_path / "out" / "compare.png").is_file() and (tmp_path / "run.mcap").is_file()
    assert len(namespace["results"]) == 3
