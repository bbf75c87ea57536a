#!/usr/bin/env python3
"""The layering check can fail: a small tree with one violation of each kind is refused, file:line
and all, and the same tree without them passes."""
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import check_includes  # noqa: E402


def write(root, rel, text):
    f = root / rel
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(text)


def main():
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        write(root, "engine/core/include/core/a.hpp", '#include <vector>\n#include <omp.h>\n#include <Eigen/Core>\n'
              '#include "core/b.hpp"\n#include "results/results.hpp"\n')
        write(root, "common/term/t.cpp", '#include "term/t.hpp"\n')
        write(root, "client/c.cpp", '#include "qdstar/v1/service.pb.h"\n#include "term/t.hpp"\n')
        clean = check_includes.check(root)
        assert clean == [], clean
        write(root, "engine/sim/x.cpp", '#include <fstream>\n#include <nlohmann/json.hpp>\n#include <sqlite3.h>\n'
              '#include "storage/store.hpp"\n#include "qdstar/v1/scene.pb.h"\n#include "results/results_json.hpp"\n')
        write(root, "common/files/f.cpp", '#include "sim/run.hpp"\n')
        write(root, "client/d.cpp", '\n#include "storage/store.hpp"\n#include "sph/kernel.hpp"\n')
        found = check_includes.check(root)
        where = sorted(p.split(": ")[0] for p in found)
        want = sorted([f"engine/sim/x.cpp:{n}" for n in range(1, 7)] + ["common/files/f.cpp:1", "client/d.cpp:2",
                                                                          "client/d.cpp:3"])
        assert where == want, "\n".join(found)
    print("ok: the check refuses 9 violations and passes the clean tree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
