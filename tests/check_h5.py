#!/usr/bin/python3
"""Reads graspflow outputs with h5py alone, as a user would, and checks names, shapes, dtypes
and values. Usage:
  check_h5.py shard FILE EXPECTED.json     compares a shard against values dumped by the test
                                           (its "layout": graspflow schema shard --format json)
  check_h5.py acronym FILE                 checks ACRONYM's layout and invariants
"""
import json
import sys

import h5py
import numpy as np


def check_shard(path, expected_path):
    expected = json.load(open(expected_path))
    with h5py.File(path, "r") as f:
        n = expected["count"]
        # The columns as dataset/src/grasp_fields.cc declares them (graspflow schema shard --format json).
        for column in expected["layout"]["columns"]:
            name = column["name"]
            assert f[name].shape == (n, *column["row_dims"]), (name, f[name].shape)
            assert f[name].dtype == np.dtype(column["dtype"]), (name, f[name].dtype)
        assert len(expected["layout"]["columns"]) == 16
        # Robust labels: successes of replicas run; held needs a success, no run no success.
        successes, trials = f["replica_successes"][:], f["replica_trials"][:]
        assert ((0 <= successes) & (successes <= trials)).all()
        assert (successes[f["label"][:] == 1] > 0).all()
        assert (trials[(f["outcome"][:] == 2) | (f["outcome"][:] == 3)] == 0).all()
        np.testing.assert_array_equal(f["label"][:], expected["label"])
        np.testing.assert_array_equal(f["outcome"][:], expected["outcome"])
        np.testing.assert_array_equal(f["object_index"][:], expected["object_index"])
        np.testing.assert_allclose(f["transforms"][:], np.array(expected["transforms"]),
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(f["final_width"][:], expected["final_width"], rtol=0, atol=1e-15)
        names = [s.decode() if isinstance(s, bytes) else s for s in f["objects/name"][:]]
        assert names == expected["object_names"], names
        assert f.attrs["schema"] == "graspflow.shard"
        assert int(f.attrs["schema_version"]) == 1
        assert int(f.attrs["seed"]) == expected["seed"]
        assert "timestep_s" in f.attrs["config"]
        assert f.attrs["mujoco_version"].startswith("2.")
        outcome_names = f.attrs["outcome_names"].split(",")
        assert outcome_names[0] == "held"
        # label is exactly outcome == held
        assert np.array_equal(f["label"][:] == 1, f["outcome"][:] == 0)
        R = f["transforms"][:, :3, :3]
        assert np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3)).max() < 1e-9


def check_acronym(path):
    with h5py.File(path, "r") as f:
        T = f["grasps/transforms"][:]
        n = T.shape[0]
        assert T.shape == (n, 4, 4) and T.dtype == np.float64 and n > 0
        success = f["grasps/qualities/flex/object_in_gripper"][:]
        assert success.shape == (n,) and success.dtype == np.int64
        assert set(np.unique(success)) <= {0, 1}
        # graspflow's addition beside the label: the share of its replicas held.
        fraction = f["grasps/qualities/flex/success_fraction"][:]
        assert fraction.shape == (n,) and fraction.dtype == np.float64
        assert ((0 <= fraction) & (fraction <= 1)).all() and (fraction[success == 1] > 0).all()
        for key in ["closing_linear", "closing_angular", "shaking_linear", "shaking_angular"]:
            d = f["grasps/qualities/flex/object_motion_during_" + key]
            assert d.shape == (n,) and d.dtype == np.float64
        gtype = f["gripper/type"][()]
        assert (gtype.decode() if isinstance(gtype, bytes) else gtype) == "panda"
        assert f["gripper/configuration"][:].tolist() == [0.04]
        mesh = f["object/file"][()]
        mesh = mesh.decode() if isinstance(mesh, bytes) else mesh
        assert mesh.endswith(".obj"), mesh
        for key in ["scale", "density", "friction", "mass", "volume"]:
            assert f["object/" + key].shape == (), key
            assert float(f["object/" + key][()]) > 0, key
        assert f["object/com"].shape == (3,)
        inertia = f["object/inertia"][:]
        assert inertia.shape == (3, 3) and np.allclose(inertia, inertia.T)
        assert np.all(np.linalg.eigvalsh(inertia) > 0)
        # acronym_tools.load_grasps reads exactly these two:
        assert f["grasps/transforms"][()].shape == (n, 4, 4)
        assert f["grasps/qualities/flex/object_in_gripper"][()].shape == (n,)
        assert "MuJoCo" in f.attrs["simulator"]


if __name__ == "__main__":
    if sys.argv[1] == "shard":
        check_shard(sys.argv[2], sys.argv[3])
    elif sys.argv[1] == "acronym":
        check_acronym(sys.argv[2])
    else:
        sys.exit("unknown check " + sys.argv[1])
    print("ok")
