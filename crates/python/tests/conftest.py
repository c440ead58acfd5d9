"""Shared fixtures: the repository root and the CLI binary the results are compared with."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli():
    """Runs the `aaslip` binary (AASLIP_CLI, else target/release/aaslip) and returns
    (exit code, stdout, stderr)."""
    exe = os.environ.get("AASLIP_CLI") or str(ROOT / "target" / "release" / "aaslip")
    if not os.path.exists(exe):
        pytest.fail(f"the CLI {exe} is not built: cargo build --release -p aaslip (or set AASLIP_CLI)")

    def run(*args, check=True):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"aaslip {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr}")
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    def run(*args):
        _, out, _ = cli(*args, "--json")
        return json.loads(out)

    return run
