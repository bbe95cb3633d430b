#!/usr/bin/env bash
# Pinocchio's C++ kernels and idim's on the same URDF, in one run (issue 15's baseline).
#   bash benches/pinocchio/run.sh [VENV]     VENV: a virtual environment with pip `pin` and
#                                            `cmeel-eigen` (default: .bench-venv, created)
# Prints Pinocchio's figures as JSON, then idim's from `cargo bench --bench dynamics -- urdf`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-$root/.bench-venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q pin cmeel-eigen
fi
prefix="$("$venv/bin/python" -c 'import cmeel, sys; print(cmeel.__path__[0] + ".prefix")' 2>/dev/null || true)"
if [ ! -d "$prefix/include/pinocchio" ]; then
  prefix="$(ls -d "$venv"/lib/python3*/site-packages/cmeel.prefix | head -1)"
fi
out="$root/target/pinocchio-kernels"
mkdir -p "$root/target"
"$venv/bin/python" "$here/model_to_cpp.py" "$root/examples/tx40/tx40.urdf" > "$root/target/pinocchio-model.hpp"
# Pinocchio's templates instantiated here at -O3 for this CPU, headers only. The defines are
# those of Pinocchio's CMake targets.
g++ -O3 -DNDEBUG -march=native -w -std=c++17 "$here/kernels.cpp" -o "$out" \
  -DMODEL_CPP="\"$root/target/pinocchio-model.hpp\"" \
  -I"$prefix/include" -I"$prefix/include/eigen3" \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12
"$out"
(cd "$root" && cargo bench --bench dynamics -- --noplot tx40_urdf_kernels 2>&1 | grep -E "^tx40_urdf_kernels/|time:")
