#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora (tests/fuzz/corpus/<target>/) from the project's own files,
trimmed to a few KB each (libFuzzer mutates small inputs fastest). Every seed is valid input for its
reader, so the fuzzer starts inside the parser rather than at its first check. Run from anywhere:
    /usr/bin/python3 tests/fuzz/make_corpus.py
Provenance: the files named below (tests/data/README.md and examples/config/README.md give theirs);
the safetensors and .flo seeds are built here. Standard library only."""
import json
import os
import shutil
import struct

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
OUT = os.path.join(ROOT, "tests", "fuzz", "corpus")


def src(*p):
    return os.path.join(ROOT, *p)


def head(path, lines):
    """The first `lines` lines of a text file (header included)."""
    with open(path, "rb") as f:
        return b"".join(f.readlines()[:lines])


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def safetensors(tensors, metadata=None):
    header, blob = {}, b""
    for name, dtype, shape, raw in tensors:
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(blob), len(blob) + len(raw)]}
        blob += raw
    if metadata:
        header["__metadata__"] = metadata
    h = json.dumps(header, separators=(",", ":")).encode()
    return struct.pack("<Q", len(h)) + h + blob


def main():
    shutil.rmtree(OUT, ignore_errors=True)
    mh01 = ("tests", "data", "euroc", "MH_01_10s", "mav0")

    # safetensors: small files in the checkpoint's layout (F32 conv weight + bias), other dtypes, metadata.
    put("safetensors", "conv_f32", safetensors(
        [("fnet.conv1.weight", "F32", [2, 1, 2, 2], struct.pack("<8f", *range(8))),
         ("fnet.conv1.bias", "F32", [2], struct.pack("<2f", 0.5, -0.5))], {"format": "pt"}))
    put("safetensors", "mixed_dtypes", safetensors(
        [("a", "F16", [3], b"\x00\x3c" * 3), ("b", "I64", [1, 1], struct.pack("<q", 7)),
         ("c", "U8", [0], b""), ("d", "F64", [2], struct.pack("<2d", 1.0, 2.0))]))
    put("safetensors", "empty", safetensors([]))

    # .flo: a 3x2 field and the first rows of the Middlebury Urban flow's layout (tests/data/flow).
    put("flo", "3x2", struct.pack("<fii", 202021.25, 3, 2) + struct.pack("<12f", *[0.5 * i for i in range(12)]))
    put("flo", "1x1_unknown", struct.pack("<fii", 202021.25, 1, 1) + struct.pack("<2f", 1e10, 1e10))

    # EuRoC CSVs: first byte = reader selector (0 images, 1 IMU, 2 ground truth) + policy bits.
    put("euroc_csv", "images", b"\x00" + head(src(*mh01, "cam0", "data.csv"), 12))
    put("euroc_csv", "images_skip_sort", b"\x0c" + head(src(*mh01, "cam0", "data.csv"), 12))
    put("euroc_csv", "imu", b"\x01" + head(src(*mh01, "imu0", "data.csv"), 20))
    put("euroc_csv", "imu_skip_sort", b"\x0d" + head(src(*mh01, "imu0", "data.csv"), 20))
    put("euroc_csv", "groundtruth", b"\x02" + head(src("tests", "data", "estimator", "V1_02_imu_slice", "mav0", "gt0", "data.csv"), 12))
    put("euroc_csv", "groundtruth_evo", b"\x06" + head(src("tests", "data", "peers", "evo", "V102_groundtruth.csv"), 12))

    # trajectories: TUM (roft's and VINS-Mono's as published by rpg) and a EuRoC ground-truth CSV.
    put("trajectory", "tum_groundtruth", head(src("tests", "data", "euroc", "MH_01_10s", "groundtruth.tum"), 15))
    put("trajectory", "tum_vins_mono_rpg", head(src("tests", "data", "peers", "vins_mono_rpg", "MH_01_stamped_traj_estimate.txt"), 15))
    put("trajectory", "tum_evo", head(src("tests", "data", "peers", "evo", "V102.txt"), 15))
    put("trajectory", "euroc_csv", head(src("tests", "data", "peers", "evo", "V102_groundtruth.csv"), 12))

    # calibrations: first byte = camera / side selector (0: default).
    for name, path in [("euroc_sensor", src(*mh01, "cam0", "sensor.yaml")),
                       ("kalibr_camchain", src("tests", "data", "camera", "kalibr_imucam_chain.yaml")),
                       ("vins_pinhole", src("tests", "data", "camera", "umavi_cam2_pinhole.yaml")),
                       ("airvo_bumblebee", src("tests", "data", "camera", "airvo_uma_bumblebee.yaml"))]:
        with open(path, "rb") as f:
            put("calibration", name, b"\x00" + f.read())

    # VINS configs: the committed configs (their camera files are not beside the fuzz input).
    for name in ["euroc_mono_imu.yaml", "umavi_cam2_mono_imu.yaml"]:
        with open(src("examples", "config", name), "rb") as f:
            put("vins_config", name[:-5], f.read())
    with open(src("tests", "data", "camera", "umavi_parking-eng1_SunOver_hybrid_frontend.yaml"), "rb") as f:
        put("vins_config", "umavi_profile", f.read())

    # features.csv: the header roft_vio writes and two frames of rows in its format.
    put("features_csv", "two_frames", b"timestamp_ns,id,u,v,x,y,vx,vy,track_count\n"
        b"1403636579763555584,0,100.5,200.25,-0.5,0.1,0,0,1\n"
        b"1403636579763555584,1,300,50,0.2,-0.4,0,0,1\n"
        b"1403636579813555456,0,101.5,201.25,-0.49,0.11,0.2,0.2,2\n"
        b"1403636579813555456,2,400,400,0.3,0.3,0,0,1\n")

    # scenarios: the committed presets.
    for name in ["normal", "lighting", "dark", "aggressive", "textureless"]:
        with open(src("examples", "scenarios", name + ".json"), "rb") as f:
            put("scenario", name, f.read())


if __name__ == "__main__":
    main()
