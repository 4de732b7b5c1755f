"""The closed-loop drives' fixture: the command-line binary, found as the tests find it
(`tests/conftest.py`'s `cli_path`)."""

import importlib.util
import pathlib

import pytest

_spec = importlib.util.spec_from_file_location(
    "quasistatic_tests_conftest", pathlib.Path(__file__).resolve().parents[1] / "tests" / "conftest.py")
_tests = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tests)


@pytest.fixture(scope="session")
def cli_binary():
    return _tests.cli_path()
