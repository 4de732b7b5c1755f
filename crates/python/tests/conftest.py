"""Shared fixtures: the repository's models and the command-line binary to compare with."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
MODELS = ROOT / "models"


def model(name: str) -> str:
    return str(MODELS / f"{name}.ron")


def cli_path() -> str:
    """The command-line binary: $QUASISTATIC_CLI, or the workspace's debug build (built here if
    it is missing)."""
    binary = os.environ.get("QUASISTATIC_CLI")
    if binary:
        return binary
    subprocess.run(
        ["cargo", "build", "--locked", "--quiet", "-p", "quasistatic-cli", "--bin", "quasistatic"],
        cwd=ROOT, check=True,
    )
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--locked"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return os.path.join(json.loads(meta.stdout)["target_directory"], "debug", "quasistatic")


@pytest.fixture(scope="session")
def cli():
    """Runs `quasistatic ARGS --json` and returns (exit code, parsed JSON), with the binary of
    `cli_path`."""
    binary = cli_path()

    def run(*args):
        p = subprocess.run([binary, *args, "--json"], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode in (0, 3, 4), p.stderr
        return p.returncode, json.loads(p.stdout)

    return run
