#!/usr/bin/python3
"""Tests of the dnd Python module (ctest label "python"; run with Debian's /usr/bin/python3).

Environment (set by python/CMakeLists.txt): PYTHONPATH=build/python, DND_BIN (the dnd binary),
DND_PYTHON_TEST_DATA (writes a synthetic split and a prediction folder), TMPDIR.
"""
import json
import os
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import dnd

# RESULT.json fields that name where things are or when they ran, not what was measured.
UNCOMPARED = ("provenance",)


def comparable(result):
    out = {k: v for k, v in result.items() if k not in UNCOMPARED}
    out["split"] = {k: v for k, v in result["split"].items() if k != "path"}
    out["prediction"] = {k: v for k, v in result["prediction"].items() if k != "path"}
    return out


class DndModuleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.root = cls.tmp.name
        subprocess.run([os.environ["DND_PYTHON_TEST_DATA"], cls.root], check=True)
        cls.split = os.path.join(cls.root, "split")
        cls.pred_dir = os.path.join(cls.root, "pred")
        cls.frames = dnd.read_split(cls.split)["frames"]
        cls.test_ids = [f["id"] for f in cls.frames if f["partition"] == "test"]
        cls.preds = {i: dnd.read_depth(os.path.join(cls.pred_dir, i + ".tiff"))
                     for i in cls.test_ids}

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_read_split(self):
        split = dnd.read_split(self.split)
        self.assertEqual(split["info"]["dataset"], "synthetic_eval")
        self.assertEqual(len(split["frames"]), 5)
        self.assertEqual(len(split["hash"]), 64)
        self.assertEqual(self.test_ids, ["f0", "f1", "f2", "f3"])
        self.assertEqual(split["frames"][0]["camera"]["width"], 64)
        with self.assertRaisesRegex(dnd.Error, "nowhere"):
            dnd.read_split(os.path.join(self.root, "nowhere"))

    def test_depth_round_trip(self):
        depth = self.preds["f0"]
        self.assertEqual(depth.dtype, np.float32)
        self.assertEqual(depth.shape, (48, 64))
        for ext in ("tiff", "npy", "exr"):
            path = os.path.join(self.root, "copy." + ext)
            dnd.write_depth(path, depth)
            np.testing.assert_array_equal(dnd.read_depth(path), depth)
        path = os.path.join(self.root, "copy.png")
        dnd.write_depth(path, depth, format="png16", scale=1000)
        back = dnd.read_depth(path, scale=1000)
        np.testing.assert_allclose(back[depth > 0], depth[depth > 0], atol=6e-4)
        with self.assertRaisesRegex(dnd.Error, "2-D"):
            dnd.write_depth(path, np.zeros((2, 3, 4)))
        with self.assertRaisesRegex(dnd.Error, "missing.tiff"):
            dnd.read_depth(os.path.join(self.root, "missing.tiff"))

    def test_evaluate_equals_cli(self):
        out = os.path.join(self.root, "RESULT.json")
        subprocess.run([os.environ["DND_BIN"], "eval", "--split", self.split, "--pred",
                        self.pred_dir, "--out", out], check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            cli = json.load(f)
        result = dnd.evaluate(self.split, self.preds, name="noisy")
        self.assertEqual(comparable(result), comparable(cli))
        self.assertEqual(result["counts"]["evaluated"], 4)
        self.assertEqual(result["counts"]["no_mask"], 1)
        # The comparison can fail: other predictions give other numbers.
        other = dnd.evaluate(self.split, {i: p * 1.1 for i, p in self.preds.items()}, name="noisy")
        self.assertNotEqual(comparable(other)["regions"], comparable(cli)["regions"])

    def test_evaluator_equals_evaluate(self):
        evaluator = dnd.Evaluator(self.split, "dnd", name="noisy")
        for frame_id, pred in self.preds.items():
            evaluator.add(frame_id, pred.astype(np.float64))  # converted to float32
        self.assertEqual(len(evaluator), 4)
        self.assertEqual(comparable(evaluator.result()),
                         comparable(dnd.evaluate(self.split, self.preds, name="noisy")))
        with self.assertRaisesRegex(dnd.Error, "frame 'nope' is not in the split"):
            evaluator.add("nope", self.preds["f0"])

    def test_ground_truth_equals_files(self):
        # Ground truth decoded once gives the same dict, bit for bit, call after call.
        gt = dnd.GroundTruth(self.split, threads=2)
        self.assertEqual(len(gt), 4)
        self.assertEqual(gt.hash, dnd.read_split(self.split)["hash"])
        for options in (dict(), dict(bootstrap=0, depth_bins=[], threads=1)):
            files = comparable(dnd.evaluate(self.split, self.preds, name="noisy", **options))
            for _ in range(2):
                self.assertEqual(comparable(dnd.evaluate(gt, self.preds, name="noisy", **options)),
                                 files)
        evaluator = dnd.Evaluator(gt, name="noisy")
        for frame_id, pred in self.preds.items():
            evaluator.add(frame_id, pred)
        self.assertEqual(comparable(evaluator.result()),
                         comparable(dnd.evaluate(self.split, self.preds, name="noisy")))
        other = dnd.evaluate(gt, {i: p * 1.1 for i, p in self.preds.items()}, name="noisy")
        self.assertNotEqual(comparable(other)["regions"], files["regions"])

    def test_ground_truth_errors(self):
        gt = dnd.GroundTruth(self.split)
        extra = dict(self.preds)
        extra["f9"] = self.preds["f0"]
        with self.assertRaisesRegex(dnd.Error, "frame 'f9' is not in the split"):
            dnd.evaluate(gt, extra)
        with self.assertRaisesRegex(dnd.Error, "frame 'f9' is not in the split"):
            dnd.Evaluator(gt).add("f9", self.preds["f0"])
        wrong = dict(self.preds)
        wrong["f2"] = np.ones((10, 10), np.float32)
        with self.assertRaisesRegex(dnd.Error, r"^frame f2: prediction is 10x10 but ground truth "
                                               r"is 64x48"):
            dnd.evaluate(gt, wrong)
        with self.assertRaisesRegex(dnd.Error, "nowhere"):
            dnd.GroundTruth(os.path.join(self.root, "nowhere"))

    def test_errors_name_the_frame(self):
        wrong = dict(self.preds)
        wrong["f1"] = np.ones((10, 10), np.float32)
        with self.assertRaisesRegex(dnd.Error, r"^frame f1: prediction is 10x10 but ground truth "
                                               r"is 64x48 \(pass --resize"):
            dnd.evaluate(self.split, wrong)
        wrong["f1"] = np.ones((48, 64, 3), np.float32)
        with self.assertRaisesRegex(dnd.Error, r"frame f1: prediction must be a 2-D \(H, W\) "
                                               r"array, got shape \(48, 64, 3\)"):
            dnd.evaluate(self.split, wrong)
        missing = {i: p for i, p in self.preds.items() if i != "f3"}
        with self.assertRaisesRegex(dnd.Error, "no prediction for 1 of 4 test frames.*f3"):
            dnd.evaluate(self.split, missing)
        result = dnd.evaluate(self.split, missing, allow_missing=True)
        self.assertEqual(result["missing_frame_ids"], ["f3"])
        with self.assertRaisesRegex(dnd.Error, "unknown prediction kind 'depth'"):
            dnd.evaluate(self.split, self.preds, kind="depth")
        with self.assertRaisesRegex(dnd.Error, "protocol"):
            dnd.evaluate(self.split, self.preds, protocol="no_such_protocol")

    def test_cli_message_is_the_same(self):
        wrong_dir = os.path.join(self.root, "wrong_pred")
        os.makedirs(wrong_dir, exist_ok=True)
        with open(os.path.join(wrong_dir, "pred.json"), "w") as f:
            json.dump({"kind": "metric_depth"}, f)
        for i, p in self.preds.items():
            dnd.write_depth(os.path.join(wrong_dir, i + ".tiff"), p[:10, :10] if i == "f1" else p)
        cli = subprocess.run([os.environ["DND_BIN"], "eval", "--split", self.split, "--pred",
                              wrong_dir, "--out", os.path.join(self.root, "R2.json")],
                             capture_output=True, text=True)
        self.assertNotEqual(cli.returncode, 0)
        wrong = dict(self.preds)
        wrong["f1"] = self.preds["f1"][:10, :10]
        with self.assertRaises(dnd.Error) as caught:
            dnd.evaluate(self.split, wrong)
        self.assertIn("error: " + str(caught.exception), cli.stderr)

    def test_gil_released_during_evaluation(self):
        # Another Python thread keeps running while one evaluation runs.
        ticks = []
        done = threading.Event()

        def tick():
            while not done.is_set():
                ticks.append(time.perf_counter())
                time.sleep(0.001)

        thread = threading.Thread(target=tick)
        thread.start()
        start = time.perf_counter()
        for _ in range(5):
            dnd.evaluate(self.split, self.preds, bootstrap=20000, threads=1)
        end = time.perf_counter()
        done.set()
        thread.join()
        inside = [t for t in ticks if start < t < end]
        # With the GIL held the whole time, the thread could only tick between the calls.
        self.assertGreater(len(inside), 10, "the other thread did not run during evaluation")


if __name__ == "__main__":
    unittest.main()
