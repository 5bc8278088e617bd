#!/usr/bin/env bash
# Builds bench.cpp against the Pinocchio of the `pin` Python wheel and runs it.
#
#   scripts/bench_pinocchio/run.sh [--header-only] [URDF [EE_FRAME]]
#
# Default: links the wheel's precompiled libpinocchio_default (fast to build;
# the algorithms run as the wheel compiled them). --header-only compiles the
# algorithms into the benchmark itself with -march=native.
# Environment: PYTHON (default python3), CXX (default g++), BUILD_DIR.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"

mode=linked
if [[ "${1:-}" == "--header-only" ]]; then
  mode=header-only
  shift
fi
urdf="${1:-$root/robots/panda/panda.urdf}"
ee="${2:-panda_hand_tcp}"
python="${PYTHON:-python3}"
cxx="${CXX:-g++}"
build="${BUILD_DIR:-$root/target/bench_pinocchio}"

# The wheel installs its C++ tree in a cmeel.prefix next to the cmeel package.
prefix="$("$python" - <<'EOF'
import os, sys
cands = []
try:
    import cmeel
    cands += [os.path.join(os.path.dirname(p), "cmeel.prefix") for p in cmeel.__path__]
except ImportError:
    pass
import site
cands += [os.path.join(p, "cmeel.prefix") for p in site.getsitepackages() + [site.getusersitepackages()]]
for c in cands:
    if os.path.isfile(os.path.join(c, "include", "pinocchio", "algorithm", "rnea.hpp")):
        print(c)
        sys.exit(0)
sys.exit("no cmeel.prefix with Pinocchio headers found; pip install pin")
EOF
)"

inc="$prefix/include"
lib="$prefix/lib"
missing=()
[[ -f "$inc/eigen3/Eigen/Core" ]] || missing+=(cmeel-eigen)
[[ -f "$inc/urdfdom_headers/urdf_model/model.h" || -f "$inc/urdf_model/model.h" ]] ||
  missing+=(cmeel-urdfdom-headers)
if ((${#missing[@]})); then
  echo "missing headers; install them with: $python -m pip install ${missing[*]}" >&2
  exit 1
fi
for l in pinocchio_default pinocchio_parsers; do
  [[ -f "$lib/lib$l.so" ]] || { echo "no lib$l.so in $lib" >&2; exit 1; }
done

# Definitions the wheel's CMake targets hand to their users.
targets="$lib/cmake/pinocchio/pinocchioTargets.cmake"
urdf_ver=(-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0)
if [[ -f "$targets" ]] && grep -q 'PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=' "$targets"; then
  mapfile -t urdf_ver < <(grep -o 'PINOCCHIO_URDFDOM_HEADERS_[A-Z]*_VERSION=[0-9]*' "$targets" |
    sort -u | sed 's/^/-D/')
fi
defs=(
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM "${urdf_ver[@]}"
  # The wheel is built for plain x86-64: Eigen aligns to 16 bytes and takes
  # heap memory straight from malloc. Keep both under -march=native, where AVX
  # would otherwise change object layouts and the allocator (and crash).
  -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MAX_STATIC_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1
)
[[ $mode == linked ]] && defs+=(-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)

mkdir -p "$build"
exe="$build/bench-$mode"
cmd=("$cxx" -O3 -march=native -DNDEBUG -std=c++17 -Wno-stringop-overread "${defs[@]}"
  -isystem "$inc" -isystem "$inc/eigen3" -isystem "$inc/urdfdom_headers" -isystem "$inc/urdfdom"
  "$here/bench.cpp" -o "$exe"
  -L"$lib" -Wl,-rpath,"$lib" -lpinocchio_parsers -lpinocchio_default)

if [[ ! -x "$exe" || "$here/bench.cpp" -nt "$exe" || "$here/run.sh" -nt "$exe" ]]; then
  echo "${cmd[*]}" >&2
  start=$(date +%s%N)
  "${cmd[@]}"
  ms=$((($(date +%s%N) - start) / 1000000))
  printf 'built %s in %d.%03d s\n' "$mode" $((ms / 1000)) $((ms % 1000)) >&2
fi

"$exe" "$urdf" "$ee"
