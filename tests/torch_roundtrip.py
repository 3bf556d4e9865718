#!/usr/bin/python3
"""The Python side of tests/torch_interop_test.cc (graspflow <-> PyTorch).

  torch_roundtrip.py check DIR PROVENANCE
      Loads DIR/stability.pt and DIR/vae.pt with torch.jit.load, checks their contract
      attributes (and that each provenance contains PROVENANCE), runs them on the inputs graspflow
      wrote (DIR/*.bin, float64 little-endian, shapes in DIR/shapes.txt) and asserts that the
      outputs equal graspflow's (StabilityModel::evaluate logits, VaeModel::decode poses) to 1e-5.
      Also runs encode and checks its shape (B, 2L) and that it is finite.
  torch_roundtrip.py bad DIR
      Writes models graspflow must refuse: DIR/version2.pt (a stability model with
      contract_version 2) and DIR/no_kind.pt (a scripted module without the 'kind' attribute).

Exit status 0 when every check holds; the failing check is printed otherwise.
"""
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import torch_models  # noqa: E402

TOLERANCE = 1e-5


def read(folder, name, shapes):
    return np.fromfile(os.path.join(folder, name + ".bin"), dtype="<f8").reshape(shapes[name])


def check_attributes(m, path, kind, num_points, provenance):
    for name, typ in (("kind", str), ("contract_version", int), ("num_points", int),
                      ("provenance", str)):
        assert hasattr(m, name), f"{path}: no attribute '{name}'"
        assert isinstance(getattr(m, name), typ), f"{path}: '{name}' is not {typ.__name__}"
    assert m.kind == kind, f"{path}: kind {m.kind!r}, expected {kind!r}"
    assert m.contract_version == 1, f"{path}: contract_version {m.contract_version}"
    assert m.num_points == num_points, f"{path}: num_points {m.num_points}, cloud {num_points}"
    assert provenance in m.provenance, f"{path}: provenance {m.provenance!r} lacks {provenance!r}"


def max_difference(a, b, path, what):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, f"{path}: {what} shape {a.shape}, graspflow's {b.shape}"
    assert np.all(np.isfinite(a)), f"{path}: {what} not finite"
    d = float(np.max(np.abs(a - b)))
    print(f"{path}: {what}: {a.shape[0]} rows, max |PyTorch - graspflow| = {d:.3g}")
    assert d <= TOLERANCE, f"{path}: {what} differ by {d} > {TOLERANCE}"
    return d


def check(folder, provenance):
    shapes = {}
    with open(os.path.join(folder, "shapes.txt")) as f:
        for line in f:
            name, *dims = line.split()
            shapes[name] = tuple(int(d) for d in dims)
    cloud = read(folder, "cloud", shapes)
    grasps = read(folder, "grasps", shapes)
    logits = read(folder, "logits", shapes)
    z = read(folder, "z", shapes)
    poses = read(folder, "poses", shapes)
    P, B, L = cloud.shape[0], grasps.shape[0], z.shape[1]
    points = torch.from_numpy(cloud).float()

    path = os.path.join(folder, "stability.pt")
    s = torch.jit.load(path)
    check_attributes(s, path, "graspflow.stability", P, provenance)
    X = torch.from_numpy(grasps).float().requires_grad_(True)
    d = s(points, X)
    max_difference(d.detach().numpy(), logits, path, "forward logits")
    d.sum().backward()
    assert X.grad is not None and torch.isfinite(X.grad).all() and X.grad.abs().sum() > 0, \
        f"{path}: forward is not differentiable in grasps"

    path = os.path.join(folder, "vae.pt")
    v = torch.jit.load(path)
    check_attributes(v, path, "graspflow.vae", P, provenance)
    assert isinstance(v.latent_size, int) and v.latent_size == L, \
        f"{path}: latent_size {v.latent_size}, z has {L}"
    with torch.no_grad():
        Xz = v(points, torch.from_numpy(z).float())
        R = Xz[:, :3, :3].double()
        ortho = float((R.transpose(1, 2) @ R - torch.eye(3, dtype=torch.float64)).abs().max())
        assert ortho < 1e-5, f"{path}: decoded rotations not orthonormal ({ortho})"
        assert float(torch.det(R).min()) > 0, f"{path}: decoded rotation with det < 0"
        max_difference(Xz.numpy(), poses, path, "forward poses")
        e = v.encode(points, torch.from_numpy(poses).float())
        assert tuple(e.shape) == (B, 2 * L), f"{path}: encode shape {tuple(e.shape)}"
        assert torch.isfinite(e).all(), f"{path}: encode not finite"
    print(f"{folder}: PyTorch {torch.__version__} reproduces graspflow to {TOLERANCE}")


def bad(folder):
    torch.jit.save(torch_models.scripted_stability(64, 0, contract_version=2),
                   os.path.join(folder, "version2.pt"))
    torch.jit.save(torch.jit.script(torch.nn.Linear(3, 1)), os.path.join(folder, "no_kind.pt"))


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "check":
        check(sys.argv[2], sys.argv[3])
    elif len(sys.argv) == 3 and sys.argv[1] == "bad":
        bad(sys.argv[2])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except AssertionError as e:
        print(f"torch_roundtrip.py: FAILED: {e}", file=sys.stderr)
        sys.exit(1)
