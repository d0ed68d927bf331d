"""Fixtures shared by several test files."""

from __future__ import annotations

import pytest

# pytest-xdist (`-n auto --dist loadgroup` in pyproject.toml): each test file runs whole on one
# worker, so that a module-scoped fixture (a simulation, a recording, a Dask cluster) is built
# once, as without xdist; the two files that read the session's `exo reproduce` output share one
# group, so that it too is written once (a session fixture runs once per worker).
REPRODUCE_GROUP = {"test_reproduce.py", "test_report.py"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            name = item.path.name
            item.add_marker(pytest.mark.xdist_group("reproduce" if name in REPRODUCE_GROUP else name))


# What `exo reproduce --out OUT` leaves in OUT (no probe file left): the report, Table 2, the
# hardware study and the tuned rows, each as Markdown and JSON, and the figures.
REPRODUCE_FILES = [
    "coupled.md",
    "figures",
    "hardware.json",
    "hardware.md",
    "modes.md",
    "report.md",
    "table2.json",
    "table2.md",
    "tuned.json",
    "tuned.md",
]


@pytest.fixture(scope="session")
def reproduce_out(tmp_path_factory):
    """One `exo reproduce --duration 2 --quiet` run (Table 2, every scenario with every controller,
    the figures and report.md), shared by test_reproduce.py and test_report.py."""
    import exo.cli

    out = tmp_path_factory.mktemp("repro") / "out" / "nested"  # parents are created
    rc = exo.cli.main(["reproduce", "--out", str(out), "--duration", "2", "--quiet"])
    assert rc == 0
    return out


@pytest.fixture(scope="session")
def reproduce_files():
    """:data:`REPRODUCE_FILES`."""
    return REPRODUCE_FILES
