#!/usr/bin/env python3
"""Reads snapshots written by qdstar_storage the way users' tools do (h5py), and checks that the
XDMF sidecar points at datasets that exist with the advertised shapes.

usage: h5py_read_snapshot.py WRITER_EXECUTABLE WORK_DIR
"""
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np


def main() -> int:
    writer, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    subprocess.run([writer, work], check=True)

    with h5py.File(os.path.join(work, "snapshot_0001.hdf5"), "r") as f:
        h = f["Header"].attrs
        assert list(h["NumPart_ThisFile"]) == [10, 0, 0, 0, 0, 0], h["NumPart_ThisFile"]
        assert list(h["NumPart_Total"]) == [10, 0, 0, 0, 0, 0]
        assert list(h["NumPart_Total_HighWord"]) == [0] * 6
        assert list(h["MassTable"]) == [0.0] * 6
        assert float(h["Time"]) == 0.5
        assert float(h["BoxSize"]) == 1.0 and np.ndim(h["BoxSize"]) == 0
        assert int(h["NumFilesPerSnapshot"]) == 1
        assert int(h["Dimension"]) == 3
        for key in ("Redshift", "Omega0", "OmegaLambda", "HubbleParam", "Flag_Entropy_ICs"):
            assert key in h, key
        u = f["Units"].attrs
        assert float(u["UnitLength_in_cm"]) == 100.0
        assert float(u["UnitMass_in_g"]) == 1000.0
        assert float(u["UnitVelocity_in_cm_per_s"]) == 100.0
        assert float(u["UnitTime_in_s"]) == 1.0
        p = f["PartType0"]
        assert p["Coordinates"].shape == (10, 3) and p["Coordinates"].dtype == np.float64
        assert p["Velocities"].shape == (10, 3)
        assert np.allclose(p["Coordinates"][:, 0], np.arange(10) / 10.0)
        assert np.allclose(p["Velocities"][:], [1.0, 0.0, -1.0])
        for name in ("Density", "Pressure", "InternalEnergy", "Masses", "SmoothingLength"):
            assert p[name].shape == (10,) and p[name].dtype == np.float64, name
        assert np.allclose(p["Pressure"][:], 2.0 + np.arange(10) / 10.0)
        assert p["ParticleIDs"].dtype == np.uint64
        assert list(p["ParticleIDs"][:]) == list(range(100, 110))
        assert p["MaterialIDs"].dtype == np.int32
        assert list(f["Xdmf/VertexIndices"][:]) == list(range(10))
        scene = f["Provenance"].attrs["scene"]
        scene = scene.decode() if isinstance(scene, bytes) else scene
        assert scene == '{"sedov":{}}', scene

    tree = ET.parse(os.path.join(work, "snapshots.xdmf"))
    grids = tree.getroot().findall("./Domain/Grid/Grid")
    assert len(grids) == 2, len(grids)
    times = [float(g.find("Time").get("Value")) for g in grids]
    assert times == [0.0, 0.5], times
    for grid in grids:
        topo = grid.find("Topology")
        assert topo.get("TopologyType") == "Polyvertex"
        for item in grid.iter("DataItem"):
            fname, path = item.text.strip().split(":")
            dims = tuple(int(d) for d in item.get("Dimensions").split())
            with h5py.File(os.path.join(work, fname), "r") as f:
                assert f[path].shape == dims, (fname, path, f[path].shape, dims)
    shutil.rmtree(work, ignore_errors=True)
    print("h5py read the snapshots and the XDMF series")
    return 0


if __name__ == "__main__":
    sys.exit(main())
