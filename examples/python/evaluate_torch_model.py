#!/usr/bin/python3
"""Trains a tiny PyTorch depth network on a split's train frames and evaluates it with
dnd.Evaluator on the test frames after every epoch, in memory (no prediction files).

  PYTHONPATH=build/python /usr/bin/python3 examples/python/evaluate_torch_model.py \
      --split SPLIT [--epochs 3]

The network maps the RGB image to log depth (two 3x3 convolutions); it is a demonstration of
the loop, not a method. Prints Abs Rel and RMSE of F+B, F and B per epoch; exits non-zero when
the evaluation fails (dnd.Error, with the message `dnd eval` would print).
"""
import argparse
import os
import sys

import numpy as np
import torch

import dnd

try:
    import cv2
except ImportError:  # python3-opencv reads the RGB images
    sys.exit("error: this example needs python3-opencv (cv2) to read the split's RGB images")


def load_rgb(split_dir, frame):
    bgr = cv2.imread(os.path.join(split_dir, frame["rgb"]), cv2.IMREAD_COLOR)
    if bgr is None:
        raise dnd.Error("%s: cannot read rgb %s" % (frame["id"], frame["rgb"]))
    rgb = bgr[:, :, ::-1].astype(np.float32) / 255.0
    return torch.from_numpy(np.ascontiguousarray(rgb.transpose(2, 0, 1)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--split", required=True)
    parser.add_argument("--epochs", type=int, default=3)
    parser.add_argument("--protocol", default="dnd")
    args = parser.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(1)

    split = dnd.read_split(args.split)
    frames = {f["id"]: f for f in split["frames"]}
    train = [f for f in split["frames"] if f["partition"] == "train" and f.get("gt")]
    test = [f for f in split["frames"] if f["partition"] == "test" and f.get("gt")]
    if not test:
        sys.exit("error: %s: no test frame with ground truth" % args.split)
    train = train or test[:1]  # a split without train frames still shows the loop

    net = torch.nn.Sequential(torch.nn.Conv2d(3, 8, 3, padding=1), torch.nn.ReLU(),
                              torch.nn.Conv2d(8, 1, 3, padding=1))
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-2)
    evaluator = dnd.Evaluator(args.split, args.protocol, kind="metric_depth", name="tiny_cnn",
                              bootstrap=0)
    gt = {f["id"]: torch.from_numpy(dnd.read_depth(os.path.join(args.split, f["gt"])))
          for f in train}
    for epoch in range(args.epochs):
        net.train()
        for _ in range(20):
            for f in train:
                valid = gt[f["id"]] > 0
                log_pred = net(load_rgb(args.split, f)[None])[0, 0]
                loss = ((log_pred - torch.log(gt[f["id"]].clamp(min=1e-3)))[valid] ** 2).mean()
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
        net.eval()
        evaluator.clear()
        with torch.no_grad():
            for f in test:
                depth = torch.exp(net(load_rgb(args.split, frames[f["id"]])[None]))[0, 0]
                evaluator.add(f["id"], depth.numpy())
        result = evaluator.result()
        line = ["epoch %d: loss %.4f" % (epoch + 1, loss.item())]
        for region in ("FB", "F", "B"):
            mean = result["regions"][region]["mean"]
            line.append("%s abs_rel %.3f rmse %.3f m" % (region, mean["abs_rel"], mean["rmse_m"]))
        print(", ".join(line), flush=True)
    print("evaluated %d test frames per epoch with dnd.Evaluator" % result["counts"]["evaluated"])


if __name__ == "__main__":
    try:
        main()
    except dnd.Error as error:
        sys.exit("error: %s" % error)
