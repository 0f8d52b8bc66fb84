#!/usr/bin/python3
"""The same TimCLR step as bench_pretrain_step, in PyTorch from Python (torchvision's ResNet-18
blocks, MoCo v3 MLPs, momentum encoder, L_MCL, backward, LARS as MoCo v3 writes it).
  pretrain_step.py [--size 224] [--batch 32] [--steps 10] [--warmup 2] [--device cpu] [--threads N]
                   [--unimodal-at fusion|c5] [--precision fp32|bf16|fp16]
--unimodal-at fusion (the paper, timclr's default): q^RGB, q^D pool the C3 maps of C1-C3 backbones;
c5: the backbones run on to their own C5 (timclr's --unimodal-at c5 ablation).
--precision bf16|fp16: the forward passes under torch.autocast, the losses in float32 outside it
(as timclr runs them), and with fp16 a torch.cuda.amp.GradScaler (moco-v3's main_moco.py)."""
import argparse
import copy
import time

import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

p = argparse.ArgumentParser()
p.add_argument("--size", type=int, default=224)
p.add_argument("--batch", type=int, default=32)
p.add_argument("--steps", type=int, default=10)
p.add_argument("--warmup", type=int, default=2)
p.add_argument("--device", default="cpu")
p.add_argument("--threads", type=int, default=0)
p.add_argument("--unimodal-at", default="fusion", choices=["fusion", "c5"])
p.add_argument("--precision", default="fp32", choices=["fp32", "bf16", "fp16"])
a = p.parse_args()
if a.threads:
    torch.set_num_threads(a.threads)


def trunk(in_ch):
    r = torchvision.models.resnet18()
    if in_ch != 3:
        r.conv1 = nn.Conv2d(in_ch, 64, 7, 2, 3, bias=False)
    return r


def mlp(layers, i, h, o, last_bn):
    mods = []
    for l in range(layers):
        last = l == layers - 1
        out = o if last else h
        mods.append(nn.Linear(i, out, bias=False))
        if not last:
            mods += [nn.BatchNorm1d(out), nn.ReLU(inplace=True)]
        elif last_bn:
            mods.append(nn.BatchNorm1d(out, affine=False))
        i = out
    return nn.Sequential(*mods)


class Encoder(nn.Module):
    def __init__(self):
        super().__init__()
        self.rgb, self.depth = trunk(3), trunk(1)
        if a.unimodal_at != "c5":  # C1-C3 backbones: the blocks after C3 do not exist
            for t in (self.rgb, self.depth):
                t.layer3, t.layer4, t.fc = nn.Identity(), nn.Identity(), nn.Identity()
        self.fconv = nn.Conv2d(256, 128, 1, bias=False)
        self.fbn = nn.BatchNorm2d(128)
        r = torchvision.models.resnet18()
        self.l3, self.l4 = r.layer3, r.layer4

    @staticmethod
    def blocks(t, x, full):
        c1 = t.maxpool(t.relu(t.bn1(t.conv1(x))))
        c3 = t.layer2(t.layer1(c1))
        return c3, t.layer4(t.layer3(c3)) if full else c3

    def forward(self, rgb, depth):
        full = a.unimodal_at == "c5"
        r3, r5 = self.blocks(self.rgb, rgb, full)
        d3, d5 = self.blocks(self.depth, depth, full)
        f = F.relu(self.fbn(self.fconv(torch.cat([r3, d3], 1))))
        f = self.l4(self.l3(f))
        return {"rgbd": f.mean((2, 3)), "rgb": r5.mean((2, 3)), "depth": d5.mean((2, 3))}


class TimCLR(nn.Module):
    def __init__(self):
        super().__init__()
        self.enc = Encoder()
        uni = 512 if a.unimodal_at == "c5" else 128
        dims = {"rgbd": 512, "rgb": uni, "depth": uni}
        self.proj = nn.ModuleDict({k: mlp(2, dims[k], 4096, 256, True) for k in ("rgbd", "rgb", "depth")})
        self.pred = nn.ModuleDict({k: mlp(2, 256, 4096, 256, False) for k in ("rgbd", "rgb", "depth")})
        self.kenc = copy.deepcopy(self.enc)
        self.kproj = copy.deepcopy(self.proj)
        for q in list(self.kenc.parameters()) + list(self.kproj.parameters()):
            q.requires_grad = False


def l_cl(q, k, tau=0.2):
    q, k = F.normalize(q, dim=1), F.normalize(k, dim=1)
    return F.cross_entropy(q @ k.t() / tau, torch.arange(q.shape[0], device=q.device)) * 2 * tau


def step(m, x, opt, scaler):
    q, k = [], []
    with torch.autocast(x[0][0].device.type, dtype=amp_dtype, enabled=amp_dtype is not None):
        for v in range(2):
            reps = m.enc(*x[v])
            q.append({r: m.pred[r](m.proj[r](reps[r])).float() for r in reps})
            with torch.no_grad():
                kr = m.kenc(*x[v])
                k.append({r: m.kproj[r](kr[r]).float() for r in kr})
    loss = 0
    for a_, b_ in (("rgbd", "rgbd"), ("rgb", "depth"), ("depth", "rgb")):
        loss = loss + l_cl(q[0][a_], k[1][b_]) + l_cl(q[1][a_], k[0][b_])
    opt.zero_grad()
    if scaler is None:
        loss.backward()
        opt.step()
    else:
        scaler.scale(loss).backward()
        scaler.step(opt)
        scaler.update()
    with torch.no_grad():
        for qp, kp in zip(list(m.enc.parameters()) + list(m.proj.parameters()),
                          list(m.kenc.parameters()) + list(m.kproj.parameters())):
            kp.mul_(0.99).add_(qp, alpha=0.01)


class LARS(torch.optim.Optimizer):
    def __init__(self, params, lr=0.01, weight_decay=1e-6, momentum=0.9, trust=0.001):
        super().__init__(params, dict(lr=lr, weight_decay=weight_decay, momentum=momentum, trust=trust))

    @torch.no_grad()
    def step(self):
        for g in self.param_groups:
            for p in g["params"]:
                if p.grad is None:
                    continue
                dp = p.grad
                if p.ndim > 1:
                    dp = dp.add(p, alpha=g["weight_decay"])
                    pn, un = torch.norm(p), torch.norm(dp)
                    one = torch.ones_like(pn)
                    dp = dp.mul(torch.where(pn > 0, torch.where(un > 0, g["trust"] * pn / un, one), one))
                st = self.state[p]
                if "mu" not in st:
                    st["mu"] = torch.zeros_like(p)
                st["mu"].mul_(g["momentum"]).add_(dp)
                p.add_(st["mu"], alpha=-g["lr"])


dev = torch.device(a.device)
amp_dtype = {"fp32": None, "bf16": torch.bfloat16, "fp16": torch.float16}[a.precision]
torch.manual_seed(0)
model = TimCLR().to(dev).train()
opt = LARS([p for p in model.parameters() if p.requires_grad])
scaler = torch.cuda.amp.GradScaler() if a.precision == "fp16" else None
x = [(torch.randn(a.batch, 3, a.size, a.size, device=dev), torch.rand(a.batch, 1, a.size, a.size, device=dev))
     for _ in range(2)]
total = 0.0
for s in range(a.warmup + a.steps):
    if dev.type == "cuda":
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    step(model, x, opt, scaler)
    if dev.type == "cuda":
        torch.cuda.synchronize()
    if s >= a.warmup:
        total += time.perf_counter() - t0
print(f"pytorch_pretrain_step timclr size {a.size} batch {a.batch} device {a.device} precision {a.precision} threads "
      f"{torch.get_num_threads()}: {total / a.steps:.3f} s/step, {a.batch * a.steps / total:.2f} pairs/s")
