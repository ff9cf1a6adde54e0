#!/usr/bin/env python3
"""Counts test cases in catkin's JUnit XML results (gtest and rostest), prints one line per
test, and ends with 'N passed, N failed'. Exit status 1 if anything failed, errored, or if no
test ran at all (a silently missing test binary must not look green)."""
import glob
import os
import sys
import xml.etree.ElementTree as ET


def main():
    results_dir = sys.argv[1]
    log = sys.argv[2] if len(sys.argv) > 2 else None
    files = sorted(glob.glob(os.path.join(results_dir, '**', '*.xml'), recursive=True))
    passed, failed = 0, 0
    for path in files:
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            print('ERROR  %s: unreadable result file (%s)' % (path, exc))
            failed += 1
            continue
        # gtest writes <testsuites><testsuite><testcase>; rostest nests the same way.
        cases = root.iter('testcase')
        suite = os.path.basename(path)
        found = False
        for case in cases:
            found = True
            name = '%s.%s' % (case.get('classname', ''), case.get('name', ''))
            bad = case.find('failure') is not None or case.find('error') is not None
            skipped = case.find('skipped') is not None or case.get('status') == 'notrun'
            if skipped:
                print('SKIP   %s [%s]' % (name, suite))
                failed += 1  # nothing may be skipped silently
            elif bad:
                print('FAIL   %s [%s]' % (name, suite))
                for tag in ('failure', 'error'):
                    for el in case.findall(tag):
                        msg = (el.get('message') or el.text or '').strip().splitlines()
                        for line in msg[:8]:
                            print('         ' + line)
                failed += 1
            else:
                print('ok     %s [%s] %ss' % (name, suite, case.get('time', '?')))
                passed += 1
        if not found:
            # A result file with no test case: a test binary that crashed or never ran.
            errors = int(root.get('errors', '0') or 0) + int(root.get('failures', '0') or 0)
            print('ERROR  %s: no test case recorded (errors=%d)' % (suite, errors))
            failed += 1
    if log and os.path.exists(log):
        # A test runner that crashed stops make before the tests after it: they leave no result
        # file, so the count above cannot see them.
        import re
        broken = [l.strip() for l in open(log, errors='replace') if re.search(r'make(\[\d+\])?: \*\*\* .*Error', l)]
        for l in broken[:5]:
            print('ERROR  run_tests stopped: %s' % l)
        failed += 1 if broken else 0
    if not files:
        print('ERROR  no test results found in %s' % results_dir)
        if log and os.path.exists(log):
            print(''.join(open(log).readlines()[-40:]))
        failed += 1
    if failed and log and os.path.exists(log):
        print('(full test log: %s)' % log)
    print('%d passed, %d failed' % (passed, failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
