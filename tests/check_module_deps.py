#!/usr/bin/python3
"""Every header of include/roft against the module table of CMakeLists.txt (roft_module(...), written to
BUILD/roft_modules.txt at configure time): a header in include/roft/<m>/ (or the umbrella include/roft/<m>.hpp)
may include roft headers of <m> and of the modules <m> names only, and the packages it includes
(Ceres, OpenCV's modules, nlohmann-json, nanoflann, yaml-cpp, OpenMP, Eigen) must be among <m>'s own libraries.

    /usr/bin/python3 tests/check_module_deps.py INCLUDE_DIR MODULES_TXT

Prints each violation as FILE:LINE: what it includes, what the module declares; exits 1 if any.
"""
import re
import sys
from pathlib import Path

# An external include's prefix -> the CMake target that provides it.
PACKAGES = [
    (re.compile(r"ceres/"), "Ceres::ceres"),
    (re.compile(r"opencv2/(core|imgproc|imgcodecs|video|calib3d|features2d|highgui)\b"), "opencv_{0}"),
    (re.compile(r"nlohmann/"), "nlohmann_json::nlohmann_json"),
    (re.compile(r"nanoflann"), "nanoflann::nanoflann"),
    (re.compile(r"yaml-cpp/"), "yaml-cpp"),
    (re.compile(r"omp\.h$"), "OpenMP::OpenMP_CXX"),
    (re.compile(r"(Eigen|unsupported/Eigen)/"), "Eigen3::Eigen"),
]


def read_table(path):
    table = {}
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        name, rest = line.split(":", 1)
        mods, libs = rest.split("|", 1)
        table[name.strip()] = (set(mods.split()), set(libs.split()))
    if not table:
        sys.exit(f"{path}: no module table")
    return table


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    include = Path(sys.argv[1])
    table = read_table(sys.argv[2])
    root = include / "roft"
    bad = []
    headers = sorted(root.rglob("*.hpp"))
    for h in headers:
        rel = h.relative_to(root)
        module = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        if module not in table:
            bad.append(f"{h}: in no module of the table ({', '.join(sorted(table))})")
            continue
        mods, libs = table[module]
        for n, line in enumerate(h.read_text().splitlines(), 1):
            m = re.match(r'\s*#\s*include\s*([<"])([^>"]+)[>"]', line)
            if not m:
                continue
            target = m.group(2)
            if target.startswith("roft/"):
                parts = Path(target).parts
                dep = parts[1] if len(parts) > 2 else Path(parts[1]).stem
                if dep != module and dep not in mods:
                    bad.append(f"{h}:{n}: includes {target} (module {dep}), but {module} depends on "
                               f"{', '.join(sorted(mods)) or 'no module'}")
                continue
            if m.group(1) == '"':
                continue  # a header of its own folder
            for pattern, lib in PACKAGES:
                pm = pattern.match(target)
                if pm:
                    need = lib.format(*pm.groups()) if pm.groups() else lib
                    if need not in libs:
                        bad.append(f"{h}:{n}: includes <{target}> ({need}), but {module}'s libraries are "
                                   f"{', '.join(sorted(libs)) or 'none'}")
                    break
    for b in bad:
        print(b)
    print(f"check_module_deps: {len(headers)} headers in {len(table)} modules, {len(bad)} violations")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
