#!/usr/bin/python3
"""Writes a stability classifier and a grasp VAE in plain PyTorch, scripted to TorchScript, that
keep graspflow's model contract (learn/include/graspflow/learn/models.h), so that
`graspflow refine --classifiers stability --stability-model S.pt` and
`graspflow sample --sampler vae --model V.pt` run them. A template for models trained in Python:
the weights here are untrained (seeded), the point is the contract.

  /usr/bin/python3 tools/torch_models.py --stability S.pt --vae V.pt [--num-points 1024]
      [--latent 2] [--seed 0]

The contract (float32, metres, O = the object frame of the cloud and the grasps, G = the grasp
frame):
  stability (kind "graspflow.stability"):
    forward(points[P,3], grasps[B,4,4] X_OG) -> logits[B], differentiable in grasps
  VAE (kind "graspflow.vae"):
    forward(points[P,3], z[B,L]) -> X_OG[B,4,4] (rotation orthonormal)
    encode(points[P,3], grasps[B,4,4]) -> [B,2L] (mean, log variance)
  attributes: kind (str), contract_version (int, 1), num_points (int, P), provenance (str, YAML),
  and latent_size (int, L) on the VAE.
"""
import argparse
import sys
from typing import List

import torch
from torch import Tensor, nn

STABILITY_KIND = "graspflow.stability"
VAE_KIND = "graspflow.vae"
CONTRACT_VERSION = 1


def provenance(model: str, seed: int) -> str:
    return (
        f"written_by: tools/torch_models.py\nmodel: {model}\ntrained: false\n"
        f"seed: {seed}\ntorch: {torch.__version__}\npython: {sys.version.split()[0]}\n"
    )


def mlp(widths: List[int], last_linear: bool) -> nn.Sequential:
    layers: List[nn.Module] = []
    for i in range(len(widths) - 1):
        layers.append(nn.Linear(widths[i], widths[i + 1]))
        if not (last_linear and i + 2 == len(widths)):
            layers.append(nn.SiLU())  # smooth: the pose gradient refine takes is continuous
    return nn.Sequential(*layers)


class Stability(nn.Module):
    """Logit of "held in the shake test" from the cloud seen in the grasp frame: points are
    weighted by a Gaussian about the hand (palm and fingers), a per-point MLP is pooled with those
    weights, a head MLP gives the logit (SiLU activations). Smooth in the grasp, so autograd gives
    the pose gradient refine uses."""

    def __init__(self, num_points: int, seed: int, contract_version: int = CONTRACT_VERSION):
        super().__init__()
        self.kind = STABILITY_KIND
        self.contract_version = contract_version
        self.num_points = num_points
        self.provenance = provenance("stability", seed)
        self.scale = 0.1  # metres: coordinates are divided by it
        self.register_buffer("centre", torch.tensor([0.0, 0.0, 0.06]))
        self.register_buffer("axes", torch.tensor([0.11, 0.035, 0.07]))
        self.point = mlp([3, 32, 64], last_linear=False)
        self.head = mlp([64 + 3, 32, 1], last_linear=True)

    def forward(self, points: Tensor, grasps: Tensor) -> Tensor:
        R = grasps[:, :3, :3]
        t = grasps[:, :3, 3]
        # (B,P,3): the cloud in each grasp's frame G, p_G = R^T (p_O - t).
        local = torch.matmul(points.unsqueeze(0) - t.unsqueeze(1), R)
        w = torch.exp(-(((local - self.centre) / self.axes) ** 2).sum(-1))  # (B,P)
        h = self.point(local / self.scale)  # (B,P,64)
        pooled = (w.unsqueeze(-1) * h).sum(1) / (w.sum(1, keepdim=True) + 1e-6)
        x = torch.cat([pooled, local.mean(1) / self.scale], dim=1)
        return self.head(x).squeeze(-1)


class Vae(nn.Module):
    """A conditional VAE: a max-pooled PointNet code of the cloud conditions an encoder (grasp ->
    mean and log variance of z) and a decoder (z -> two rotation columns, Gram-Schmidt to an
    orthonormal rotation, and a translation relative to the cloud's mean)."""

    def __init__(self, num_points: int, latent_size: int, seed: int,
                 contract_version: int = CONTRACT_VERSION):
        super().__init__()
        self.kind = VAE_KIND
        self.contract_version = contract_version
        self.num_points = num_points
        self.latent_size = latent_size
        self.provenance = provenance("vae", seed)
        self.scale = 0.1
        self.cloud = mlp([3, 32, 64], last_linear=False)
        self.encoder = mlp([64 + 9, 64, 2 * latent_size], last_linear=True)
        self.decoder = mlp([64 + latent_size, 64, 9], last_linear=True)

    def cloud_code(self, points: Tensor):
        mean = points.mean(0)
        return self.cloud((points - mean) / self.scale).amax(0), mean

    def forward(self, points: Tensor, z: Tensor) -> Tensor:
        code, mean = self.cloud_code(points)
        b = z.size(0)
        x = self.decoder(torch.cat([code.unsqueeze(0).expand(b, -1), z], dim=1))
        a, c = x[:, 0:3], x[:, 3:6]
        e1 = a / (a * a).sum(1, keepdim=True).sqrt().clamp_min(1e-8)
        c = c - (e1 * c).sum(1, keepdim=True) * e1
        e2 = c / (c * c).sum(1, keepdim=True).sqrt().clamp_min(1e-8)
        e3 = torch.cross(e1, e2, dim=1)
        R = torch.stack([e1, e2, e3], dim=2)  # columns
        t = x[:, 6:9] * self.scale + mean
        top = torch.cat([R, t.unsqueeze(2)], dim=2)
        bottom = torch.zeros(b, 1, 4, dtype=top.dtype, device=top.device)
        bottom[:, 0, 3] = 1.0
        return torch.cat([top, bottom], dim=1)

    @torch.jit.export
    def encode(self, points: Tensor, grasps: Tensor) -> Tensor:
        code, mean = self.cloud_code(points)
        b = grasps.size(0)
        t = (grasps[:, :3, 3] - mean) / self.scale
        r = grasps[:, :3, :2].reshape(b, 6)
        return self.encoder(torch.cat([code.unsqueeze(0).expand(b, -1), t, r], dim=1))


def scripted_stability(num_points: int, seed: int, contract_version: int = CONTRACT_VERSION):
    torch.manual_seed(seed)
    return torch.jit.script(Stability(num_points, seed, contract_version).eval())


def scripted_vae(num_points: int, latent_size: int, seed: int,
                 contract_version: int = CONTRACT_VERSION):
    torch.manual_seed(seed + 1)
    return torch.jit.script(Vae(num_points, latent_size, seed, contract_version).eval())


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Write graspflow-contract stability and VAE models (TorchScript) from PyTorch.")
    parser.add_argument("--stability", metavar="S.pt", help="write the stability classifier here")
    parser.add_argument("--vae", metavar="V.pt", help="write the grasp VAE here")
    parser.add_argument("--num-points", type=int, default=1024,
                        help="cloud size the models take (graspflow observe: 1024)")
    parser.add_argument("--latent", type=int, default=2, help="VAE latent size")
    parser.add_argument("--seed", type=int, default=0, help="torch.manual_seed of the weights")
    args = parser.parse_args()
    if not args.stability and not args.vae:
        parser.error("nothing to write: give --stability and/or --vae")
    if args.num_points <= 0 or args.latent <= 0:
        parser.error("--num-points and --latent must be positive")
    if args.stability:
        torch.jit.save(scripted_stability(args.num_points, args.seed), args.stability)
    if args.vae:
        torch.jit.save(scripted_vae(args.num_points, args.latent, args.seed), args.vae)
    return 0


if __name__ == "__main__":
    sys.exit(main())
