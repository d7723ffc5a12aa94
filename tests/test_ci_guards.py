"""The CI guards of the test suite: a missing extra fails under CI instead of skipping files."""

from __future__ import annotations

import pytest
import rrd_helpers
from ci import import_or_fail, in_ci


def test_import_or_fail_fails_for_a_missing_module_and_returns_a_present_one():
    with pytest.raises(pytest.fail.Exception, match="broken install"):
        import_or_fail("mjnav_no_such_module_for_the_ci_guard")
    assert import_or_fail("json").__name__ == "json"


@pytest.mark.parametrize(
    ("value", "expected"), [("true", True), ("1", True), ("", False), ("false", False)]
)
def test_ci_is_read_from_the_env(monkeypatch, value, expected):
    monkeypatch.setenv("CI", value)
    assert in_ci() is expected


def test_under_ci_importorskip_is_the_failing_variant():
    assert (pytest.importorskip is import_or_fail) == in_ci()


def test_a_missing_rerun_cli_warns_locally_and_fails_under_ci(monkeypatch):
    monkeypatch.setattr(rrd_helpers, "RERUN_CLI", None)
    monkeypatch.setenv("CI", "")
    with pytest.warns(UserWarning, match="rerun CLI not found"):
        assert rrd_helpers.rerun_cli_missing() is True
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="rerun CLI"):
        rrd_helpers.rerun_cli_missing()
