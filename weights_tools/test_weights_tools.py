#!/usr/bin/python3
"""Tests of the checkpoint converter (run by ctest as weights_tools.converter).

Needs Debian's python3-torch; reads the official checkpoint committed as weights/raft-small.pth.
"""
import collections
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import convert_checkpoint  # noqa: E402
import roft_weights  # noqa: E402
from torchvision.models.optical_flow import raft_small  # noqa: E402

OFFICIAL = os.path.join(ROOT, "weights", "raft-small.pth")
COMMITTED = os.path.join(ROOT, "weights", "raft-small.safetensors")


class ConverterTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def out(self, name):
        return os.path.join(self.tmp.name, name)

    def test_official_legacy_checkpoint_reproduces_committed_file(self):
        convert_checkpoint.convert(OFFICIAL, self.out("a.safetensors"))
        with open(self.out("a.safetensors"), "rb") as f, open(COMMITTED, "rb") as g:
            self.assertEqual(f.read(), g.read(), "weights/raft-small.safetensors is not the converter's output")
        t, meta = roft_weights.read_safetensors(COMMITTED)
        self.assertEqual(len(t), 106)
        self.assertEqual(sum(v.size for v in t.values()), 990162)
        self.assertEqual(meta["architecture"], "raft-small")
        self.assertEqual(meta["source_layout"], "princeton-vl")
        self.assertEqual(meta["source_sha256"], "c7d41b9cc88442bb8aa911dbb33086dac55a226394b142937ff22d5578717332")

    def test_zip_checkpoint(self):
        # torch.save's zip format (PyTorch >= 1.6; the official file is the legacy format), princeton-vl
        # keys, other values: the official tensors with seeded noise on every convolution kernel (the
        # norms keep their values: princeton-vl stores some twice and the twins must agree), so a
        # converter that read the wrong file or kept stale values would fail.
        sd = torch.load(OFFICIAL, map_location="cpu")
        g = torch.Generator().manual_seed(7)
        noisy = collections.OrderedDict((k, v + torch.randn(v.shape, generator=g) if v.dim() == 4 else v)
                                        for k, v in sd.items())
        torch.save(noisy, self.out("zip.pth"))
        with open(self.out("zip.pth"), "rb") as f:
            self.assertEqual(f.read(2), b"PK", "torch.save did not write the zip format")
        self.assertEqual(convert_checkpoint.convert(self.out("zip.pth"), self.out("c.safetensors")), "raft-small")
        c, meta = roft_weights.read_safetensors(self.out("c.safetensors"))
        o, _ = roft_weights.read_safetensors(COMMITTED)
        self.assertEqual(list(c), list(o))
        self.assertEqual(meta["source_layout"], "princeton-vl")
        self.assertTrue(np.array_equal(c["fnet.conv1.weight"], noisy["module.fnet.conv1.weight"].numpy()))
        self.assertFalse(np.array_equal(c["fnet.conv1.weight"], o["fnet.conv1.weight"]))

    def test_torchvision_layout_gives_the_same_tensors(self):
        sd = torch.load(OFFICIAL, map_location="cpu")
        model = raft_small(weights=None)
        tv = collections.OrderedDict(zip(model.state_dict().keys(), sd.values()))  # in order, shapes line up
        model.load_state_dict(tv)
        torch.save(model.state_dict(), self.out("tv.pth"))
        convert_checkpoint.convert(self.out("tv.pth"), self.out("tv.safetensors"))
        a, meta = roft_weights.read_safetensors(self.out("tv.safetensors"))
        b, _ = roft_weights.read_safetensors(COMMITTED)
        self.assertEqual(meta["source_layout"], "torchvision")
        self.assertEqual(sorted(a), sorted(b))
        for k in a:
            self.assertTrue(np.array_equal(a[k], b[k]), k)

    def test_princeton_duplicate_norm_must_agree(self):
        sd = collections.OrderedDict([("module.fnet.conv1.weight", torch.zeros(64, 3, 7, 7)),
                                      ("module.cnet.layer2.0.norm3.weight", torch.ones(96)),
                                      ("module.cnet.layer2.0.downsample.1.weight", torch.zeros(96))])
        with self.assertRaisesRegex(roft_weights.ConversionError, "norm3.weight differs from its twin"):
            roft_weights.to_canonical(sd)

    def test_unknown_layout_and_bad_dtype(self):
        with self.assertRaisesRegex(roft_weights.ConversionError, "unknown key layout"):
            roft_weights.to_canonical({"encoder.weight": torch.zeros(2)})
        with self.assertRaisesRegex(roft_weights.ConversionError, "dtype float64, expected float32"):
            roft_weights.to_canonical({"module.fnet.conv1.weight": torch.zeros(32, 3, 7, 7, dtype=torch.float64)})
        with self.assertRaisesRegex(roft_weights.ConversionError, "expected 32 \\(small\\) or 64 \\(large\\)"):
            roft_weights.to_canonical({"module.fnet.conv1.weight": torch.zeros(16, 3, 7, 7)})

    def test_command_line_errors_exit_1_with_message(self):
        with open(self.out("junk.pth"), "wb") as f:
            f.write(b"not a checkpoint")
        r = subprocess.run([sys.executable, os.path.join(HERE, "convert_checkpoint.py"), self.out("junk.pth"),
                            self.out("x.safetensors")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn("junk.pth", r.stderr)
        r = subprocess.run([sys.executable, os.path.join(HERE, "convert_checkpoint.py"), self.out("missing.pth"),
                            self.out("x.safetensors")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn("missing.pth", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
