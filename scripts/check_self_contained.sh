#!/usr/bin/env bash
# Fails when a code, build or test file of the project reaches for the steering folder that sits
# beside a developer's checkout (a user's clone has nothing beside it): a relative path up into
# it, the old ROFT_SHARED_DIR setting, or Python's ROOT.parent / "shared". Markdown (provenance
# notes) and tests/data are not searched. Run by ctest as repo.self_contained.
set -euo pipefail
cd "$(dirname "$0")/.."
name=shared
pattern="[.][.]/${name}|ROFT_${name^^}|parent / .${name}.|.${name}. /"
if grep -rnE "$pattern" --exclude='*.md' --exclude=check_self_contained.sh --exclude-dir=data \
     CMakeLists.txt cmake scripts bench examples include tests weights_tools; then
  echo "FOUND: the files above reach outside the clone"
  exit 1
fi
echo "self-contained: no file reaches outside the clone"
