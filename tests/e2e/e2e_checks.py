"""Shared by the scripts that drive the real binaries (tests/e2e/service_test.py,
tests/e2e/crash_campaign.py, tests/bench/service_bench.py): checks that print ok/FAIL and are
counted, a free loopback port, and SQLite's integrity check of a data directory. Standard library only.
"""
import os
import socket
import sqlite3
import sys

failures = []


def expect(cond, what):
    """Print the check's outcome (a failure on stderr) and remember the failures."""
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr, flush=True)
    else:
        print("ok:", what, flush=True)


def finish():
    """Exit 1 naming the count of failed checks, or print "all passed"."""
    if failures:
        print(f"{len(failures)} failure(s)", file=sys.stderr)
        sys.exit(1)
    print("all passed")


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def integrity(data):
    """PRAGMA integrity_check of DATA/qdstar.sqlite ("ok" when healthy)."""
    con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"), timeout=30)
    try:
        return con.execute("pragma integrity_check").fetchone()[0]
    finally:
        con.close()
