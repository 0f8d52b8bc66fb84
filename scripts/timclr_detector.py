"""MYOLOv4 in plain PyTorch, built from a `timclr finetune export` file (schemas/detector-export.md).

    import sys; sys.path.insert(0, "scripts")
    import timclr_detector as td
    model, meta = td.load("detector.pt")          # eval mode, the export's weights
    raw = model(rgb, depth)                        # two maps [B, 3 * (5 + C), H, W]
    rows = td.decode(raw, meta)                    # [B, N, 5 + C] (cx, cy, w, h, obj, cls...)
    dets = td.select(rows[0], **td.nms_preset(meta, "detection"))

It is the same network as liblearn/detect/myolov4.cpp, module for module and name for name, so
the export's state dict loads with strict=True. It serves three ends: a second runtime users can
read, the Python side of benchmarks/detector_vs_python.sh, and the graph scripts/export-onnx and
scripts/export-torchscript trace (ExportGraph). Runs under /usr/bin/python3 (Debian's python3-torch; torchvision for NMS)."""
import math

import torch
import torch.nn as nn
import torch.nn.functional as F

STRIDES = (8, 16)
ANCHORS_PER_SCALE = 3


def channels(base, width):
    """Channels of a block or neck unit at `width` (C++ llround: half away from zero)."""
    return max(1, int(math.floor(base * width + 0.5)))


class BasicBlock(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (self.downsample(x) if self.downsample is not None else x))


class Trunk(nn.Module):
    """ResNet-18 blocks first..last (1 = conv1/bn1/maxpool, 2..5 = layer1..layer4)."""

    def __init__(self, first, last, cin, width):
        super().__init__()
        self.has_stem = first == 1
        base = {1: 64, 2: 64, 3: 128, 4: 256, 5: 512}
        c = cin
        if self.has_stem:
            self.conv1 = nn.Conv2d(cin, channels(64, width), 7, 2, 3, bias=False)
            self.bn1 = nn.BatchNorm2d(channels(64, width))
            c = channels(64, width)
        self.blocks = []
        for b in range(max(2, first), last + 1):
            out = channels(base[b], width)
            layer = nn.Sequential(BasicBlock(c, out, 1 if b == 2 else 2), BasicBlock(out, out, 1))
            self.add_module("layer%d" % (b - 1), layer)
            self.blocks.append(layer)
            c = out

    def forward_blocks(self, x):
        out = []
        if self.has_stem:
            x = F.max_pool2d(F.relu(self.bn1(self.conv1(x))), 3, 2, 1)
            out.append(x)
        for layer in self.blocks:
            x = layer(x)
            out.append(x)
        return out


def cbl(cin, cout, k, stride=1):
    return [nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout), nn.LeakyReLU(0.1)]


class Join(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.conv = nn.Conv2d(2 * c, c, 1, bias=False)
        self.bn = nn.BatchNorm2d(c)

    def forward(self, a, b):
        return F.relu(self.bn(self.conv(torch.cat([a, b], 1))))


def colorjet(depth):
    """Depth in [0, 1] [B,1,S,S] -> jet colours [B,3,S,S], 0 (no reading) black."""
    v = depth.clamp(0, 1)
    ch = [(1.5 - (4 * v - c).abs()).clamp(0, 1) for c in (3, 2, 1)]
    return torch.cat(ch, 1) * (depth > 0).to(depth.dtype)


class MYoloV4(nn.Module):
    def __init__(self, modality="rgbd", depth_encoding="raw", width=1.0, fuse_at="c3", classes=1):
        super().__init__()
        self.modality, self.depth_encoding, self.classes = modality, depth_encoding, classes
        self.fuse = int(fuse_at[1])
        use_rgb, use_depth = modality != "depth", modality != "rgb"
        fused = use_rgb and use_depth
        last = 3 if fused and self.fuse == 3 else 4
        if use_rgb:
            self.rgb = Trunk(1, last, 3, width)
        if use_depth:
            self.depth = Trunk(1, last, 3 if depth_encoding == "colorjet" else 1, width)
        c3, c4 = channels(128, width), channels(256, width)
        if fused:
            if self.fuse <= 4:
                self.fusion = Join(c3 if self.fuse == 3 else c4)
            if self.fuse == 3:
                self.rgbd = Trunk(4, 4, c3, width)
            if self.fuse >= 4:
                self.join3 = Join(c3)
            if self.fuse == 5:
                self.join4 = Join(c4)
        n3, n4 = channels(128, width), channels(256, width)
        self.neck = nn.Module()
        self.neck.spp_pre = nn.Sequential(*cbl(c4, n4, 1))
        self.neck.spp_post = nn.Sequential(*cbl(4 * n4, n4, 1))
        self.neck.td_reduce = nn.Sequential(*cbl(n4, n3, 1))
        self.neck.lateral3 = nn.Sequential(*cbl(c3, n3, 1))
        self.neck.td_block = nn.Sequential(*cbl(2 * n3, n3, 1), *cbl(n3, n3, 3))
        self.neck.bu_down = nn.Sequential(*cbl(n3, n4, 3, 2))
        self.neck.bu_block = nn.Sequential(*cbl(2 * n4, n4, 1), *cbl(n4, n4, 3))
        outputs = ANCHORS_PER_SCALE * (5 + classes)
        self.head = nn.Module()
        self.head.p3 = nn.Sequential(*cbl(n3, 2 * n3, 3), nn.Conv2d(2 * n3, outputs, 1))
        self.head.p4 = nn.Sequential(*cbl(n4, 2 * n4, 3), nn.Conv2d(2 * n4, outputs, 1))

    def forward(self, rgb, depth):
        """rgb [B,3,S,S] normalised, depth [B,1,S,S] in [0, 1] (an unused one may be None).
        Returns the heads' raw maps [B, 3 * (5 + C), S/8, S/8] and [B, 3 * (5 + C), S/16, S/16]."""
        if depth is not None and self.depth_encoding == "colorjet":
            depth = colorjet(depth)
        if self.modality == "rgbd":
            r, d = self.rgb.forward_blocks(rgb), self.depth.forward_blocks(depth)
            if self.fuse == 3:
                m3 = self.fusion(r[2], d[2])
                m4 = self.rgbd.forward_blocks(m3)[-1]
            elif self.fuse == 4:
                m3, m4 = self.join3(r[2], d[2]), self.fusion(r[3], d[3])
            else:
                m3, m4 = self.join3(r[2], d[2]), self.join4(r[3], d[3])
        else:
            maps = self.rgb.forward_blocks(rgb) if self.modality == "rgb" else self.depth.forward_blocks(depth)
            m3, m4 = maps[2], maps[3]
        n = self.neck
        x = n.spp_pre(m4)
        p4 = n.spp_post(torch.cat([x, F.max_pool2d(x, 5, 1, 2), F.max_pool2d(x, 9, 1, 4), F.max_pool2d(x, 13, 1, 6)], 1))
        # m3 is twice p4's side (inputs are multiples of 16); a constant factor keeps the ONNX
        # graph free of shape arithmetic, which OpenCV 4.6's importer does not take.
        up = F.interpolate(n.td_reduce(p4), scale_factor=2.0, mode="nearest")
        p3 = n.td_block(torch.cat([n.lateral3(m3), up], 1))
        q4 = n.bu_block(torch.cat([n.bu_down(p3), p4], 1))
        return self.head.p3(p3), self.head.p4(q4)


class ExportGraph(nn.Module):
    """The detector with only the inputs its modality uses (in the order rgb, depth), so an
    exported graph (scripts/export-onnx, scripts/export-torchscript) has no dead input."""

    def __init__(self, model):
        super().__init__()
        self.model = model
        self.inputs = [n for n, used in (("rgb", model.modality != "depth"), ("depth", model.modality != "rgb"))
                       if used]

    def forward(self, *inputs):
        if self.model.modality == "rgbd":
            return self.model(inputs[0], inputs[1])
        if self.model.modality == "rgb":
            return self.model(inputs[0], None)
        return self.model(None, inputs[0])


def metadata(state):
    """The export's metadata (schemas/detector-export.md), format_version 1 to 3."""
    meta = dict(state["__metadata__"])
    for key in ("fuse-at", "depth-encoding"):  # format_version 3: the flags' names, as config.json
        if key in meta:
            meta[key.replace("-", "_")] = meta[key]
    if isinstance(meta.get("anchors"), str):  # format_version 1: "w,h,w,h,..." and "8,16"
        v = [float(x) for x in meta["anchors"].split(",")]
        meta["anchors"] = [v[i:i + 2] for i in range(0, len(v), 2)]
    if isinstance(meta.get("strides"), str):
        meta["strides"] = [int(x) for x in meta["strides"].split(",")]
    return meta


def build(meta):
    return MYoloV4(meta["modality"], meta["depth_encoding"], float(meta["width"]), meta["fuse_at"],
                   len(meta["categories"]["ids"]))


def load(path):
    """(model in eval mode with the export's weights, metadata)."""
    state = torch.load(path, map_location="cpu")
    meta = metadata(state)
    model = build(meta)
    weights = {k: v for k, v in state.items() if k != "__metadata__"}
    model.load_state_dict(weights, strict=True)
    return model.eval(), meta


def decode(raw, meta):
    """Raw maps -> [B, N, 5 + C] rows: cx, cy, w, h in input pixels, objectness and class
    probabilities (sigmoids). Rows run scale by scale, then anchor, y, x (the C++ order)."""
    anchors = torch.tensor(meta["anchors"], dtype=torch.float32).view(len(STRIDES), ANCHORS_PER_SCALE, 2)
    parts = []
    for s, y in enumerate(raw):
        b, _, h, w = y.shape
        m = y.view(b, ANCHORS_PER_SCALE, -1, h, w).permute(0, 1, 3, 4, 2).sigmoid()
        gy = torch.arange(h, dtype=m.dtype).view(1, 1, h, 1)
        gx = torch.arange(w, dtype=m.dtype).view(1, 1, 1, w)
        stride = meta["strides"][s]
        cx = (m[..., 0] * 2 - 0.5 + gx) * stride
        cy = (m[..., 1] * 2 - 0.5 + gy) * stride
        size = (m[..., 2:4] * 2) ** 2 * anchors[s].view(1, ANCHORS_PER_SCALE, 1, 1, 2)
        parts.append(torch.cat([cx[..., None], cy[..., None], size, m[..., 4:]], 4).reshape(b, -1, m.shape[-1]))
    return torch.cat(parts, 1)


def nms_preset(meta, name):
    """score_threshold, iou_threshold, max_detections of a preset ("evaluation" or "detection")."""
    p = meta.get("nms", {}).get(name) if isinstance(meta.get("nms"), dict) else None
    if p is None:
        p = {"evaluation": {"score_threshold": 0.001, "iou_threshold": 0.65, "max_detections": 100},
             "detection": {"score_threshold": 0.25, "iou_threshold": 0.45, "max_detections": 300}}[name]
    return {k: p[k] for k in ("score_threshold", "iou_threshold", "max_detections")}


def select(rows, score_threshold, iou_threshold, max_detections):
    """One image's rows -> [K, 6] (x1, y1, x2, y2, score, class) by descending score: score =
    objectness x class probability, NMS per class (torchvision's rule), as liblearn/detect/nms.hpp."""
    import torchvision
    scores = rows[:, 4:5] * rows[:, 5:]
    hit = (scores > score_threshold).nonzero()
    if hit.numel() == 0:
        return torch.zeros(0, 6)
    r, c = hit[:, 0], hit[:, 1]
    score = scores[r, c]
    xy, wh = rows[r, 0:2], rows[r, 2:4]
    boxes = torch.cat([xy - wh / 2, xy + wh / 2], 1)
    keep = torchvision.ops.batched_nms(boxes, score, c, iou_threshold)[:max_detections]
    return torch.cat([boxes[keep], score[keep, None], c[keep, None].float()], 1)
