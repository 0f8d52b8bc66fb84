#!/usr/bin/python3
"""PyTorch references for liblearn, run by tests/learn/reference_test.cpp.

  reference.py backbone DIR   writes DIR/resnet18.pth (torch.save of a torchvision resnet18
                              state_dict: an OrderedDict), DIR/input.pt and DIR/blocks.pt (C1..C5
                              of torchvision's network in eval mode)
  reference.py losses FILE    FILE was written by the C++ side (q, k, z1, z2, tau, lambdas and
                              its loss values); recomputes every loss here and exits 1 on a miss
  reference.py lars FILE      FILE holds the C++ LARS trajectory; replays it in Python
  reference.py export FILE    FILE is a `timclr pretrain export`: loads it with torch.load and
                              into torchvision's resnet18 (strict=False, no unexpected key; the
                              only missing keys are fc and the blocks after unimodal_at)
  reference.py encoder FILE   FILE holds a C++ TimCLR query side (encoder + MoCo v3 heads, eval
                              mode, random BN statistics), its inputs and its q^RGBD, q^RGB, q^D:
                              rebuilds the paper's layout from torchvision's blocks (C1-C3 per
                              modality, concat + 1x1 conv, C4-C5) and moco-v3's _build_mlp, and
                              compares the three to 1e-5
  reference.py detection FILE FILE holds boxes, the C++ CIoU and NMS results: recomputes the
                              CIoU loss with torchvision.ops.complete_box_iou_loss and NMS with
                              torchvision.ops.batched_nms (distinct scores: its order on ties is
                              not specified)
"""
import sys

import torch
import torch.nn.functional as F
import torchvision


def backbone(out):
    torch.manual_seed(7)
    net = torchvision.models.resnet18()
    # Non-trivial BN buffers so that loading them is tested too.
    for m in net.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.2, 0.2)
            m.running_var.uniform_(0.5, 1.5)
            m.weight.data.uniform_(0.5, 1.5)
            m.bias.data.uniform_(-0.1, 0.1)
    net.eval()
    torch.save(net.state_dict(), out + "/resnet18.pth")  # an OrderedDict, as real checkpoints
    x = torch.randn(2, 3, 64, 64)
    torch.save({"x": x}, out + "/input.pt")
    with torch.no_grad():
        c1 = net.maxpool(net.relu(net.bn1(net.conv1(x))))
        c2 = net.layer1(c1)
        c3 = net.layer2(c2)
        c4 = net.layer3(c3)
        c5 = net.layer4(c4)
    torch.save({"c1": c1, "c2": c2, "c3": c3, "c4": c4, "c5": c5}, out + "/blocks.pt")


def l_cl(q, k, tau):
    q = F.normalize(q, dim=1)
    k = F.normalize(k, dim=1)
    logits = q @ k.t() / tau
    return F.cross_entropy(logits, torch.arange(q.shape[0])) * 2 * tau


def nt_xent(z1, z2, tau):
    z = F.normalize(torch.cat([z1, z2]), dim=1)
    n = z1.shape[0]
    sim = z @ z.t() / tau
    sim.fill_diagonal_(float("-inf"))
    target = torch.cat([torch.arange(n, 2 * n), torch.arange(0, n)])
    return F.cross_entropy(sim, target)


def barlow(z1, z2, lam):
    bn = torch.nn.BatchNorm1d(z1.shape[1], affine=False).double().train()
    c = bn(z1).t() @ bn(z2) / z1.shape[0]
    on = (torch.diagonal(c) - 1).pow(2).sum()
    off = (c - torch.diag(torch.diagonal(c))).pow(2).sum()
    return on + lam * off


def detection(path):
    import torchvision.ops as ops
    d = torch.load(path)
    a, b = d["a"].double(), d["b"].double()  # cx, cy, w, h

    def xyxy(t):
        return torch.cat([t[:, :2] - t[:, 2:] / 2, t[:, :2] + t[:, 2:] / 2], 1)

    want = ops.complete_box_iou_loss(xyxy(a), xyxy(b), reduction="none", eps=1e-7)
    err = (want - (1 - d["ciou"].double())).abs().max().item()
    print(f"1 - CIoU vs torchvision.ops.complete_box_iou_loss: max |diff| {err:.3g} over {len(a)} pairs")
    keep = ops.batched_nms(d["boxes"], d["scores"], d["classes"], float(d["iou"]))
    same = keep.tolist() == d["keep"].tolist()
    print(f"NMS: C++ kept {len(d['keep'])}, torchvision kept {len(keep)}, {'same' if same else 'DIFFERENT'} order")
    sys.exit(0 if err < 1e-5 and same else 1)


def close(name, got, want, tol):
    err = abs(float(got) - float(want))
    ok = err <= tol * max(1.0, abs(float(want)))
    print(f"{name}: C++ {float(got):.9g} PyTorch {float(want):.9g} |diff| {err:.3g} {'ok' if ok else 'MISMATCH'}")
    return ok


def losses(path):
    d = torch.load(path)
    tau, lam = float(d["tau"]), float(d["lambda_offdiag"])
    q1, q2, k1, k2 = d["q1"].double(), d["q2"].double(), d["k1"].double(), d["k2"].double()
    # The TimCLR terms, each the symmetric L_CL of docs/method.md, on the same tensors.
    qr1, qr2, kr1, kr2 = d["qr1"].double(), d["qr2"].double(), d["kr1"].double(), d["kr2"].double()
    qd1, qd2, kd1, kd2 = d["qd1"].double(), d["qd2"].double(), d["kd1"].double(), d["kd2"].double()
    l_rgbd = l_cl(q1, k2, tau) + l_cl(q2, k1, tau)
    l_rgb_d = l_cl(qr1, kd2, tau) + l_cl(qr2, kd1, tau)
    l_d_rgb = l_cl(qd1, kr2, tau) + l_cl(qd2, kr1, tau)
    lr, lrd, ldr = float(d["lambda_rgbd"]), float(d["lambda_rgb_d"]), float(d["lambda_d_rgb"])
    ok = all([
        close("L_CL", d["l_cl"], l_cl(q1, k2, tau), 1e-5),
        close("L_RGBD", d["l_rgbd"], l_rgbd, 1e-5),
        close("L_RGB,D", d["l_rgb_d"], l_rgb_d, 1e-5),
        close("L_D,RGB", d["l_d_rgb"], l_d_rgb, 1e-5),
        close("L_MCL", d["l_mcl"], lr * l_rgbd + lrd * l_rgb_d + ldr * l_d_rgb, 1e-5),
        close("NT-Xent", d["nt_xent"], nt_xent(d["z1"].double(), d["z2"].double(), tau), 1e-5),
        close("Barlow Twins", d["barlow"], barlow(d["z1"].double(), d["z2"].double(), lam), 1e-5),
    ])
    sys.exit(0 if ok else 1)


def lars(path):
    # MoCo v3's LARS (moco/optimizer.py), rewritten here from its description.
    d = torch.load(path)
    lr, wd, mom, trust = (float(d[k]) for k in ("lr", "wd", "momentum", "trust"))
    steps = int(d["steps"])
    ok = True
    for name in ("w", "b"):
        p = d[name + "_0"].double().clone()
        buf = torch.zeros_like(p)
        for t in range(steps):
            g = d[f"{name}_grad_{t}"].double()
            dp = g
            if p.ndim > 1:
                dp = dp + wd * p
                pn, un = torch.norm(p), torch.norm(dp)
                q = torch.where(pn > 0, torch.where(un > 0, trust * pn / un, torch.ones_like(pn)), torch.ones_like(pn))
                dp = dp * q
            buf = buf * mom + dp
            p = p - lr * buf
            got = d[f"{name}_{t + 1}"].double()
            err = (got - p).abs().max().item()
            print(f"LARS {name} step {t + 1}: max |C++ - Python| {err:.3g}")
            ok = ok and err <= 1e-6
    sys.exit(0 if ok else 1)


def mocov3_mlp(layers, dim_in, hidden, dim_out, last_bn):
    """moco-v3's _build_mlp, as moco/builder.py writes it."""
    mlp = []
    for l in range(layers):
        d1 = dim_in if l == 0 else hidden
        d2 = dim_out if l == layers - 1 else hidden
        mlp.append(torch.nn.Linear(d1, d2, bias=False))
        if l < layers - 1:
            mlp.append(torch.nn.BatchNorm1d(d2))
            mlp.append(torch.nn.ReLU(inplace=True))
        elif last_bn:
            mlp.append(torch.nn.BatchNorm1d(d2, affine=False))
    return torch.nn.Sequential(*mlp)


def sub_state(d, prefix):
    return {k[len(prefix):]: v for k, v in d.items() if k.startswith(prefix)}


def encoder(path):
    d = torch.load(path)
    layers, hidden, out = (int(d[k]) for k in ("proj_layers", "mlp_hidden", "proj_dim"))
    rgb, depth = torchvision.models.resnet18(), torchvision.models.resnet18()
    depth.conv1 = torch.nn.Conv2d(1, 64, 7, 2, 3, bias=False)
    fused = torchvision.models.resnet18()  # its layer3 and layer4 take the 128-channel fused C3
    fusion = torch.nn.Sequential(torch.nn.Conv2d(256, 128, 1, bias=False), torch.nn.BatchNorm2d(128),
                                 torch.nn.ReLU(inplace=True))
    for net, prefix in ((rgb, "encoder.rgb."), (depth, "encoder.depth.")):
        res = net.load_state_dict(sub_state(d, prefix), strict=False)
        assert not res.unexpected_keys, res.unexpected_keys
        assert all(k.startswith(("fc.", "layer3.", "layer4.")) for k in res.missing_keys), res.missing_keys
    res = fused.load_state_dict(sub_state(d, "encoder.rgbd."), strict=False)
    assert not res.unexpected_keys and all(k.startswith(("fc.", "conv1", "bn1", "layer1", "layer2"))
                                           for k in res.missing_keys), res
    fusion.load_state_dict({"0.weight": d["encoder.fusion.conv.weight"],
                            **{"1." + k: v for k, v in sub_state(d, "encoder.fusion.bn.").items()}})
    heads = {}
    for r, dim in (("rgbd", 512), ("rgb", 128), ("depth", 128)):
        proj = mocov3_mlp(layers, dim, hidden, out, True)
        pred = mocov3_mlp(layers, out, hidden, out, False)
        proj.load_state_dict(sub_state(d, f"projector_{r}.net."))
        pred.load_state_dict(sub_state(d, f"predictor_{r}.net."))
        heads[r] = torch.nn.Sequential(proj, pred)
    for m in (rgb, depth, fused, fusion, *heads.values()):
        m.eval()

    def c3(net, x):  # the unimodal backbone: ResNet-18 C1-C3
        return net.layer2(net.layer1(net.maxpool(net.relu(net.bn1(net.conv1(x))))))

    with torch.no_grad():
        r3, d3 = c3(rgb, d["in_rgb"]), c3(depth, d["in_depth"])
        f = fused.layer4(fused.layer3(fusion(torch.cat([r3, d3], 1))))
        want = {"rgbd": heads["rgbd"](f.mean((2, 3))), "rgb": heads["rgb"](r3.mean((2, 3))),
                "depth": heads["depth"](d3.mean((2, 3)))}
    ok = True
    for r, w in want.items():
        got = d["q_" + r]
        err = ((got - w).abs().max() / max(1.0, w.abs().max().item())).item()
        print(f"q^{r}: {tuple(got.shape)} max |C++ - PyTorch| / scale {err:.3g}")
        ok = ok and got.shape == w.shape and err <= 1e-5
    sys.exit(0 if ok else 1)


def export(path):
    d = torch.load(path)
    assert isinstance(d, dict), type(d)
    meta = d["__metadata__"]
    print("metadata:", meta)
    for trunk in ("rgb", "depth"):
        sd = {k[len(trunk) + 1:]: v for k, v in d.items() if k.startswith(trunk + ".")}
        net = torchvision.models.resnet18(width_per_group=64)
        if trunk == "depth":
            net.conv1 = torch.nn.Conv2d(1, 64, 7, 2, 3, bias=False)
        res = net.load_state_dict(sd, strict=False)
        print(trunk, "missing:", res.missing_keys, "unexpected:", res.unexpected_keys)
        # c3: conv1 .. layer2; c5: conv1 .. layer4 (format_version 1 spelled it unimodal_at)
        last = int(meta.get("unimodal-at", meta.get("unimodal_at"))[1])
        after = tuple(f"layer{k}." for k in range(last, 5))
        if res.unexpected_keys or not {"fc.weight", "fc.bias"} <= set(res.missing_keys) or \
                not all(k.startswith(("fc.",) + after) for k in res.missing_keys):
            sys.exit(1)
    for key in ("fusion.conv.weight", "rgbd.layer3.0.conv1.weight"):
        if key not in d:
            print("missing", key)
            sys.exit(1)
    sys.exit(0)


if __name__ == "__main__":
    {"detection": detection, "backbone": backbone, "losses": losses, "lars": lars, "export": export,
     "encoder": encoder}[sys.argv[1]](sys.argv[2])
