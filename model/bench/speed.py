#!/usr/bin/python3
"""Side-by-side speed of the DnD network in PyTorch Python (the same layers as model/network.cc).

Measures what `dnd train --speed-test WxH` measures in C++: train steps (forward, an L1 loss
against random sparse depth on the 4 output scales, backward, Adam) in images/s, and inference
at --infer-size with batch 1 in ms/image. Run with Debian's python3 + python3-torch:

  /usr/bin/python3 model/bench/speed.py --size 256x192 --batch 4 --steps 10 --threads 2
"""
import argparse
import json
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class BasicBlock(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False),
                                            nn.BatchNorm2d(cout))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (self.downsample(x) if self.downsample is not None else x))


def res_layer(cin, cout, blocks, stride):
    return nn.Sequential(BasicBlock(cin, cout, stride),
                         *[BasicBlock(cout, cout, 1) for _ in range(blocks - 1)])


class ResNetEncoder(nn.Module):
    def __init__(self, layers, base):
        super().__init__()
        blocks = [2, 2, 2, 2] if layers == 18 else [3, 4, 6, 3]
        self.conv1 = nn.Conv2d(3, base, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(base)
        self.layer1 = res_layer(base, base, blocks[0], 1)
        self.layer2 = res_layer(base, 2 * base, blocks[1], 2)
        self.layer3 = res_layer(2 * base, 4 * base, blocks[2], 2)
        self.layer4 = res_layer(4 * base, 8 * base, blocks[3], 2)
        self.channels = [base, base, 2 * base, 4 * base, 8 * base]

    def forward(self, x):
        f = [F.relu(self.bn1(self.conv1(x)))]
        x = F.max_pool2d(f[-1], 3, 2, 1)
        f.append(self.layer1(x))
        f.append(self.layer2(f[-1]))
        f.append(self.layer3(f[-1]))
        f.append(self.layer4(f[-1]))
        return f


class DepthEncoder(nn.Module):
    def __init__(self, base):
        super().__init__()
        c0, c1 = base // 4, base // 2
        self.block1 = nn.Sequential(nn.Conv2d(2, c0, 3, 2, 1, bias=False), nn.BatchNorm2d(c0), nn.ReLU())
        self.block2 = nn.Sequential(nn.Conv2d(c0, c1, 3, 2, 1, bias=False), nn.BatchNorm2d(c1), nn.ReLU())
        self.res1 = BasicBlock(c1, base, 2)
        self.res2 = BasicBlock(base, 2 * base, 2)
        self.res3 = BasicBlock(2 * base, 4 * base, 2)
        self.channels = [c0, c1, base, 2 * base, 4 * base]

    def forward(self, x):
        f = [self.block1(x)]
        f.append(self.block2(f[-1]))
        f.append(self.res1(f[-1]))
        f.append(self.res2(f[-1]))
        f.append(self.res3(f[-1]))
        return f


def conv_elu(cin, cout):
    return nn.Sequential(nn.ReflectionPad2d(1), nn.Conv2d(cin, cout, 3), nn.ELU())


class Decoder(nn.Module):
    def __init__(self, enc, base):
        super().__init__()
        dec = [max(8, base // 4), max(8, base // 2), base, 2 * base, 4 * base]
        self.up0 = nn.ModuleList([None] * 5)
        self.up1 = nn.ModuleList([None] * 5)
        for i in range(4, -1, -1):
            self.up0[i] = conv_elu(enc[4] if i == 4 else dec[i + 1], dec[i])
            self.up1[i] = conv_elu(dec[i] + (enc[i - 1] if i > 0 else 0), dec[i])
        self.disp = nn.ModuleList([nn.Sequential(nn.ReflectionPad2d(1), nn.Conv2d(dec[s], 1, 3))
                                   for s in range(4)])

    def forward(self, f):
        out = [None] * 4
        x = f[4]
        for i in range(4, -1, -1):
            x = self.up0[i](x)
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            if i > 0:
                x = torch.cat([x, f[i - 1]], 1)
            x = self.up1[i](x)
            if i < 4:
                out[i] = torch.sigmoid(self.disp[i](x))
        return out


class DndNet(nn.Module):
    def __init__(self, layers=34, base=64, min_depth=0.1, max_depth=20.0):
        super().__init__()
        self.rgb_encoder = ResNetEncoder(layers, base)
        self.depth_encoder = DepthEncoder(base)
        enc = [a + b for a, b in zip(self.rgb_encoder.channels, self.depth_encoder.channels)]
        self.decoder = Decoder(enc, base)
        self.min_inv, self.max_inv = 1.0 / max_depth, 1.0 / min_depth
        self.max_depth = max_depth
        self.register_buffer("mean", torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1))

    def forward(self, rgb, sparse):
        f = self.rgb_encoder((rgb - self.mean) / self.std)
        valid = (sparse > 0).float()
        g = self.depth_encoder(torch.cat([sparse * valid / self.max_depth, valid], 1))
        f = [torch.cat([a, b], 1) for a, b in zip(f, g)]
        return [self.min_inv + (self.max_inv - self.min_inv) * s for s in self.decoder(f)]


def parse_size(text):
    w, h = text.split("x")
    return int(w), int(h)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="256x192")
    parser.add_argument("--infer-size", default="1024x768")
    parser.add_argument("--batch", type=int, default=4)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--infer-runs", type=int, default=5)
    parser.add_argument("--resnet", type=int, default=34)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    a = parser.parse_args()
    if a.threads > 0:
        torch.set_num_threads(a.threads)
    w, h = parse_size(a.size)
    dev = torch.device(a.device)
    torch.manual_seed(0)
    net = DndNet(a.resnet).to(dev)
    adam = torch.optim.Adam(net.parameters(), lr=1e-4)
    rgb = torch.rand(a.batch, 3, h, w, device=dev)
    sparse = (torch.rand(a.batch, 1, h, w) * 10 * (torch.rand(a.batch, 1, h, w) < 0.01).float()).to(dev)
    valid = (sparse > 0).float()

    def sync():
        if dev.type == "cuda":
            torch.cuda.synchronize()

    def step():
        """One step; returns the seconds of forward + loss, backward and the Adam update."""
        t = time.perf_counter()
        adam.zero_grad()
        loss = 0
        for inv in net(rgb, sparse):
            depth = 1.0 / F.interpolate(inv, size=(h, w), mode="bilinear", align_corners=False) \
                if inv.shape[-1] != w else 1.0 / inv
            loss = loss + ((depth - sparse).abs() * valid).sum() / valid.sum().clamp_min(1e-12)
        sync()
        forward_s = time.perf_counter() - t
        t = time.perf_counter()
        loss.backward()
        sync()
        backward_s = time.perf_counter() - t
        t = time.perf_counter()
        adam.step()
        sync()
        return forward_s, backward_s, time.perf_counter() - t

    # The median step time (not the mean), as `dnd train --speed-test` measures it.
    net.train()
    step()
    phases = [step() for _ in range(a.steps)]
    seconds = [sum(p) for p in phases]
    ips = a.batch / statistics.median(seconds)
    iw, ih = parse_size(a.infer_size)
    net.eval()
    with torch.no_grad():
        x = torch.rand(1, 3, ih, iw, device=dev)
        s = torch.zeros(1, 1, ih, iw, device=dev)
        net(x, s)
        seconds = []
        for _ in range(a.infer_runs):
            t = time.perf_counter()
            _ = 1.0 / net(x, s)[0]
            if dev.type == "cuda":
                torch.cuda.synchronize()
            seconds.append(time.perf_counter() - t)
        ms = 1000 * statistics.median(seconds)
    params = sum(p.numel() for p in net.parameters())
    print(f"speed (Python PyTorch {torch.__version__}, {a.device}, {torch.get_num_threads()} threads, "
          f"{params} parameters): "
          f"ResNet{a.resnet} train {w}x{h} batch {a.batch}: {ips:.3f} images/s (median of {a.steps} steps); "
          f"inference {iw}x{ih} batch 1: {ms:.1f} ms/image (median of {a.infer_runs} runs)")
    med = [1000 * statistics.median(p[k] for p in phases) for k in range(3)]
    print(f"  median ms per train step: forward+loss {med[0]:.1f}, backward {med[1]:.1f}, adam {med[2]:.1f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"torch": torch.__version__, "threads": torch.get_num_threads(),
                       "train_images_per_s": ips, "infer_ms_per_image": ms,
                       "size": a.size, "infer_size": a.infer_size, "batch": a.batch,
                       "steps": a.steps, "resnet": a.resnet}, f)


if __name__ == "__main__":
    main()
