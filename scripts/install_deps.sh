#!/usr/bin/env bash
# Installs every Debian package roft needs: build, tests, benchmarks and weights_tools.
# Safe to re-run. Needs root (or sudo) and Debian 12 (bookworm) package names.
set -euo pipefail
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
PKGS=(
  build-essential cmake pkg-config
  libeigen3-dev          # Eigen 3.4: tensors, GEMM, geometry
  libopencv-dev          # OpenCV 4.6: image I/O, GFTT, KLT baseline
  libceres-dev           # Ceres 2.1: sliding-window estimator
  nlohmann-json3-dev     # safetensors headers, configs, JSON output
  libnanoflann-dev       # KD-tree for the motion rejector
  libyaml-cpp-dev        # YAML: calibrations and VINS configs (io/)
  doctest-dev            # unit tests
  libbenchmark-dev       # Google Benchmark
  python3-torch python3-torchvision python3-numpy python3-pil   # weights_tools (via /usr/bin/python3)
  clang libclang-rt-14-dev libomp-dev   # scripts/fuzz.sh, test_sanitized.sh: libFuzzer, ASan/UBSan, OpenMP for clang
  libopenblas0-pthread   # PyTorch's best BLAS for bench/raft_vs_pytorch.py (else reference BLAS)
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if (( ${#missing[@]} )); then
  echo "[install_deps] installing: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[install_deps] all packages present"
fi
