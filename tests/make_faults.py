#!/usr/bin/python3
"""Copies an EuRoC/ASL sequence with one fault injected, for roft_vio's fault tests
(docs/robustness.md). Everything not named is copied unchanged, but for the two CSVs (cam0, imu0),
which are written back row by row (fields stripped of spaces; comment and blank lines first); times
are seconds after the first cam0 image.

    make_faults.py SRC DST FAULT ARGS...

FAULT and its ARGS:
    blackout FIRST COUNT         cam0 images [FIRST, FIRST+COUNT) black (same size)
    image-gap FIRST COUNT        cam0 images [FIRST, FIRST+COUNT) gone: rows and files removed
    image-corrupt INDEX          cam0 image INDEX's file overwritten by its first 64 bytes (truncated PNG)
    image-swap INDEX             cam0 rows INDEX and INDEX+1 swapped (a timestamp out of order)
    image-duplicate INDEX        cam0 row INDEX written twice (a duplicated timestamp)
    imu-gap T DURATION           IMU samples in [T, T+DURATION) removed
    imu-nan T COUNT              COUNT IMU samples from T on: every value 'nan'
    imu-saturate T DURATION ACC GYR   IMU samples in [T, T+DURATION) clipped to +-ACC m/s^2, +-GYR rad/s per axis
    imu-swap T                   the IMU sample at T and the next swapped (a timestamp out of order)
    imu-duplicate T              the IMU sample at T written twice (a duplicated timestamp)
"""
import shutil
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ARITY = {"blackout": 2, "image-gap": 2, "image-corrupt": 1, "image-swap": 1, "image-duplicate": 1,
         "imu-gap": 2, "imu-nan": 2, "imu-saturate": 4, "imu-swap": 1, "imu-duplicate": 1}


def fail(msg):
    sys.exit(f"make_faults.py: {msg}")


def read_rows(csv):
    """(header and comment lines, data rows as lists of fields) of an ASL data.csv."""
    head, rows = [], []
    for line in csv.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            head.append(line)
        else:
            rows.append([f.strip() for f in line.split(",")])
    return head, rows


def write_rows(csv, head, rows):
    csv.write_text("\n".join(head + [",".join(r) for r in rows]) + "\n")


def main():
    if len(sys.argv) < 4 or sys.argv[3] not in ARITY or len(sys.argv) != 4 + ARITY[sys.argv[3]]:
        sys.exit(__doc__)
    src, dst, fault, args = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3], sys.argv[4:]
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    cam_csv, imu_csv = dst / "mav0" / "cam0" / "data.csv", dst / "mav0" / "imu0" / "data.csv"
    cam_head, cams = read_rows(cam_csv)
    imu_head, imus = read_rows(imu_csv)
    t0 = int(cams[0][0])

    def image_range(first, count):
        if first < 0 or count < 1 or first + count > len(cams):
            fail(f"images [{first}, {first + count}) are not within the {len(cams)} images of {src}")
        return range(first, first + count)

    def image_file(row):
        return dst / "mav0" / "cam0" / "data" / row[1]

    def imu_index(t):
        t_ns = t0 + round(float(t) * 1e9)
        k = next((i for i, r in enumerate(imus) if int(r[0]) >= t_ns), None)
        if k is None or k + 1 >= len(imus):
            fail(f"no IMU sample at or after {t} s (and one more) in {src}")
        return k

    def imu_span(t, duration):
        a, b = t0 + round(float(t) * 1e9), t0 + round((float(t) + float(duration)) * 1e9)
        ks = [i for i, r in enumerate(imus) if a <= int(r[0]) < b]
        if not ks:
            fail(f"no IMU sample in [{t}, {float(t) + float(duration)}) s in {src}")
        return ks

    if fault == "blackout":
        for k in image_range(int(args[0]), int(args[1])):
            f = image_file(cams[k])
            Image.fromarray(np.zeros(np.asarray(Image.open(f)).shape, np.uint8)).save(f)
        what = f"images {args[0]}.. ({args[1]}) black"
    elif fault == "image-gap":
        ks = image_range(int(args[0]), int(args[1]))
        for k in ks:
            image_file(cams[k]).unlink()
        cams = [r for i, r in enumerate(cams) if i not in ks]
        what = f"images {args[0]}.. ({args[1]}) removed"
    elif fault == "image-corrupt":
        k = image_range(int(args[0]), 1)[0]
        f = image_file(cams[k])
        f.write_bytes(f.read_bytes()[:64])
        what = f"image {k} ({f.name}) truncated to 64 bytes"
    elif fault == "image-swap":
        k = image_range(int(args[0]), 2)[0]
        cams[k], cams[k + 1] = cams[k + 1], cams[k]
        what = f"cam0 rows {k} and {k + 1} swapped"
    elif fault == "image-duplicate":
        k = image_range(int(args[0]), 1)[0]
        cams.insert(k + 1, list(cams[k]))
        what = f"cam0 row {k} duplicated"
    elif fault == "imu-gap":
        ks = set(imu_span(args[0], args[1]))
        imus = [r for i, r in enumerate(imus) if i not in ks]
        what = f"{len(ks)} IMU samples removed from {args[0]} s"
    elif fault == "imu-nan":
        k, n = imu_index(args[0]), int(args[1])
        if n < 1 or k + n > len(imus):
            fail(f"{n} IMU samples from {args[0]} s are not within the IMU of {src}")
        for r in imus[k:k + n]:
            r[1:] = ["nan"] * (len(r) - 1)
        what = f"{n} IMU samples from {args[0]} s set to nan"
    elif fault == "imu-saturate":
        ks = imu_span(args[0], args[1])
        acc, gyr = float(args[2]), float(args[3])
        clipped = 0
        for k in ks:
            r = imus[k]
            for j, lim in zip(range(1, 7), [gyr] * 3 + [acc] * 3):
                v = float(r[j])
                if abs(v) > lim:
                    r[j] = repr(float(np.clip(v, -lim, lim)))
                    clipped += 1
        what = f"{len(ks)} IMU samples from {args[0]} s clipped to +-{acc} m/s^2, +-{gyr} rad/s ({clipped} values clipped)"
    elif fault == "imu-swap":
        k = imu_index(args[0])
        imus[k], imus[k + 1] = imus[k + 1], imus[k]
        what = f"IMU rows {k} and {k + 1} swapped"
    elif fault == "imu-duplicate":
        k = imu_index(args[0])
        imus.insert(k + 1, list(imus[k]))
        what = f"IMU row {k} duplicated"
    write_rows(cam_csv, cam_head, cams)
    write_rows(imu_csv, imu_head, imus)
    print(f"make_faults.py: {dst}: {fault}: {what}")


if __name__ == "__main__":
    main()
