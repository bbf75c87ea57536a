#!/usr/bin/env python3
"""The dependency direction of the tree, checked on every #include (a unit test).

CMake enforces the project's own layering: each folder is a target with its own include directory,
so an engine folder cannot include a folder it does not link, and nothing in engine/ can reach
server/, storage/ or proto/ headers. What CMake cannot see are system headers that happen to be
installed. This test refuses them where they break the brief:
  - engine/: only the standard library, OpenMP and Eigen; no file or stream I/O (<fstream>,
    <filesystem>, <iostream>), no gRPC, protobuf, SQLite, HDF5 or JSON; of common/, only the
    plain result structs (results/results.hpp).
  - common/: no engine, server, storage or proto headers.
  - client/: no engine, server or storage headers (only proto and common/).
Usage: check_includes.py SOURCE_ROOT. Prints each violation as file:line and exits 1 if any.
"""
import pathlib
import re
import sys

ENGINE_DIRS = {"core", "eos", "riemann", "neighbors", "sph", "gravity", "scene", "analysis", "sim"}
COMMON_DIRS = {"cli", "term", "files", "hdf5", "results"}
SERVER_HEADERS = {"storage"}
FORBIDDEN_IN_ENGINE = {"fstream", "filesystem", "iostream", "ostream", "istream"}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def prefix(path):
    return path.split("/", 1)[0] if "/" in path else ""


def check(root):
    problems = []

    def scan(folder, rule):
        for f in sorted((root / folder).rglob("*")):
            if f.suffix not in (".hpp", ".cpp", ".h", ".cc"):
                continue
            for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if m:
                    why = rule(m.group(1), m.group(2))
                    if why:
                        problems.append(f"{f.relative_to(root)}:{n}: {m.group(2)}: {why}")

    def engine_rule(kind, path):
        if kind == "<":
            if path == "omp.h" or path.startswith("Eigen/"):
                return None
            if "/" in path or path.endswith(".h"):
                return "the engine uses only the standard library, OpenMP and Eigen"
            if path in FORBIDDEN_IN_ENGINE:
                return "the engine does no file or stream I/O"
            return None
        p = prefix(path)
        if p in ENGINE_DIRS:
            return None
        if path == "results/results.hpp":
            return None
        return "not an engine header (the engine knows nothing of the server, storage, proto or JSON)"

    def common_rule(kind, path):
        p = prefix(path)
        if kind == '"' and (p in ENGINE_DIRS or p in SERVER_HEADERS or p == "qdstar"):
            return "common/ does not use the engine, the server or the proto"
        return None

    def client_rule(kind, path):
        p = prefix(path)
        if kind == '"' and (p in ENGINE_DIRS or p in SERVER_HEADERS):
            return "the client uses only the proto and common/"
        return None

    scan("engine", engine_rule)
    scan("common", common_rule)
    scan("client", client_rule)
    return problems


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    problems = check(root)
    for p in problems:
        print(p)
    print(f"{len(problems)} include(s) break the layering")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
