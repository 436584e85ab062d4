#!/usr/bin/python3
"""Converts a torchvision ResNet18/34 state_dict (.pth, e.g. resnet34-b627a593.pth) into the
archive `dnd train --init-weights` reads (model/network.h LoadEncoderWeights): a TorchScript
module whose buffers are the tensors, named as torchvision's with "." replaced by "__"; the
classifier (fc.*) is dropped. Needs only torch (no torchvision).

  /usr/bin/python3 model/bench/export_resnet_weights.py resnet34-b627a593.pth resnet34_imagenet.pt

--random-resnet 18|34 writes randomly initialised weights of that layout instead (for testing).
"""
import argparse
import sys

import torch


class Holder(torch.nn.Module):
    def __init__(self, state):
        super().__init__()
        for name, tensor in state.items():
            self.register_buffer(name.replace(".", "__"), tensor.detach().clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("input", nargs="?", help="torchvision state_dict (.pth)")
    parser.add_argument("output")
    parser.add_argument("--random-resnet", type=int, choices=[18, 34])
    a = parser.parse_args()
    if a.random_resnet:
        sys.path.insert(0, __file__.rsplit("/", 1)[0])
        import speed
        state = speed.ResNetEncoder(a.random_resnet, 64).state_dict()
    else:
        state = torch.load(a.input, map_location="cpu")
        if "state_dict" in state:
            state = state["state_dict"]
    state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    torch.jit.save(torch.jit.script(Holder(state)), a.output)
    print(f"wrote {len(state)} tensors to {a.output}")


if __name__ == "__main__":
    main()
