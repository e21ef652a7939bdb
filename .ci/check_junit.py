#!/usr/bin/env python3
"""Usage: check_junit.py JUNIT.xml WHAT N

Fail unless the junit file exists and holds at least N tests, none skipped, failed or errored
(pytest exit 5, nothing collected, leaves no test cases: that fails too).
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

path, what, want = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
if not path.exists():
    sys.exit(f"FAIL: no {path}: the {what} tests did not run in the guest")
cases = list(ET.parse(path).getroot().iter("testcase"))
# pytest writes an xfail as <skipped type="pytest.xfail">: a known, documented failure, shown
# but allowed; any other skip means the test did not run
xfailed = [c for c in cases if c.find("skipped") is not None
           and c.find("skipped").get("type") == "pytest.xfail"]
skipped = [c for c in cases if c.find("skipped") is not None and c not in xfailed]
bad = [c for c in cases if c.find("failure") is not None or c.find("error") is not None]
for c in cases:
    state = ("SKIPPED" if c in skipped else "FAILED" if c in bad else
             "xfailed" if c in xfailed else "passed")
    print(f"  {state:8} {c.get('classname')}::{c.get('name')} ({float(c.get('time', 0)):.1f} s)")
if len(cases) < want:
    sys.exit(f"FAIL: {len(cases)} {what} tests collected, expected at least {want}"
             " (pytest exit 5 = none collected)")
if skipped:
    reasons = {c.find('skipped').get('message', '') for c in skipped}
    sys.exit(f"FAIL: {len(skipped)} {what} tests skipped: {'; '.join(reasons)}")
if bad:
    sys.exit(f"FAIL: {len(bad)} {what} tests failed")
print(f"OK: {len(cases)} {what} tests ran in the guest: {len(cases) - len(xfailed)} passed, "
      f"{len(xfailed)} xfailed (documented known failures)")
