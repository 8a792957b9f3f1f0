"""A pytest plugin (-p skips_show) that makes a run with skipped tests exit
with 77, CTest's SKIP_RETURN_CODE (tests/CMakeLists.txt), so that CTest
shows the test as skipped instead of passed. A failure still fails: 77 only
replaces a clean exit. The skipped tests and their reasons are printed last,
so the log of the skipped CTest test says what did not run and why."""

import pytest

SKIP_RETURN_CODE = 77
_skipped = []


def pytest_runtest_logreport(report):
    if report.skipped:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        _skipped.append((report.nodeid, reason))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    if _skipped and exitstatus == 0:
        session.exitstatus = SKIP_RETURN_CODE


def pytest_terminal_summary(terminalreporter):
    if _skipped:
        terminalreporter.write_line(f"skips_show: {len(_skipped)} test(s) skipped, exit status "
                                    f"{SKIP_RETURN_CODE} unless one failed:")
        for nodeid, reason in _skipped:
            terminalreporter.write_line(f"  {nodeid}: {reason}")
