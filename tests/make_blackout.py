#!/usr/bin/python3
"""Copies an EuRoC/ASL sequence with a blackout: cam0 images [first, first + count) replaced by black
frames of the same size (everything else copied unchanged), for roft_vio's blackout tests.

    make_blackout.py SRC DST FIRST COUNT
"""
import shutil
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, dst, first, count = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    images = sorted((dst / "mav0" / "cam0" / "data").glob("*.png"))
    if first < 0 or count < 1 or first + count > len(images):
        sys.exit(f"make_blackout.py: frames [{first}, {first + count}) are not within the {len(images)} images of {src}")
    for f in images[first:first + count]:
        shape = np.asarray(Image.open(f)).shape
        Image.fromarray(np.zeros(shape, np.uint8)).save(f)
    print(f"make_blackout.py: {dst}: images {first}-{first + count - 1} of {len(images)} black")


if __name__ == "__main__":
    main()
