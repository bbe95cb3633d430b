#!/usr/bin/env bash
# Pinocchio's C++ kernels and idim's on the same URDF, in one run (issue 15's baseline).
#   bash benches/pinocchio/run.sh [VENV]     VENV: a virtual environment with pip `pin`,
#                                            `cmeel-eigen` and `cmeel-urdfdom-headers`
#                                            (default: .bench-venv, created)
# Prints Pinocchio's figures as JSON, then idim's from `cargo bench --bench dynamics -- urdf`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-$root/.bench-venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q pin cmeel-eigen cmeel-urdfdom-headers
fi
prefix="$("$venv/bin/python" -c 'import cmeel, sys; print(cmeel.__path__[0] + ".prefix")' 2>/dev/null || true)"
if [ ! -d "$prefix/include/pinocchio" ]; then
  prefix="$(ls -d "$venv"/lib/python3*/site-packages/cmeel.prefix | head -1)"
fi
out="$root/target/pinocchio-kernels"
mkdir -p "$root/target"
# Pinocchio's templates instantiated here (not its prebuilt instantiations) at -O3 with AVX2
# and FMA. -march=native (AVX-512) changes Eigen's alignment and the layout of the Model the
# prebuilt URDF parser fills, which crashes. The defines are those of Pinocchio's CMake targets.
g++ -O3 -DNDEBUG -mavx2 -mfma -w -std=c++17 \
  "$here/kernels.cpp" -o "$out" \
  -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" \
  -L"$prefix/lib" -lpinocchio_parsers -lpinocchio_default -Wl,-rpath,"$prefix/lib" \
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 \
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12
"$out" "$root/examples/tx40/tx40.urdf"
(cd "$root" && cargo bench --bench dynamics -- --noplot tx40_urdf_kernels 2>&1 | grep -E "^tx40_urdf_kernels/|time:")
