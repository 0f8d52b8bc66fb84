#!/usr/bin/env bash
# Configure-only checks against a stub of a PyTorch 2.x CUDA zip's TorchConfig.cmake
# (tests/cmake/stub-torch-cuda: pre-C++11 ABI, CUDA on, no nccl.h, no Gloo headers): the messages
# cmake/TorchCompat.cmake and liblearn/CMakeLists.txt give, and the choices they make.
set -uo pipefail
: "${TIMCLR_SOURCE_DIR:?}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
stub="$TIMCLR_SOURCE_DIR/tests/cmake/stub-torch-cuda"
fail=0
configure() {  # NAME [cmake args...]: configure into $work/NAME, output in $work/NAME.log
  local name=$1
  shift
  cmake -S "$TIMCLR_SOURCE_DIR" -B "$work/$name" -DTorch_DIR="$stub" -DTIMCLR_BUILD_TESTS=OFF \
    -DTIMCLR_BUILD_BENCHMARKS=OFF "$@" >"$work/$name.log" 2>&1
}
expect() {  # NAME TEXT: the log of NAME contains TEXT
  if grep -qF -- "$2" "$work/$1.log"; then
    echo "ok   $1: $2"
  else
    echo "FAIL $1: no \"$2\" in:"
    sed 's/^/    /' "$work/$1.log" | tail -30
    fail=1
  fi
}

# 1. A full build against a pre-C++11-ABI libtorch cannot link with the system's libraries: stop.
if configure full; then
  echo "FAIL full: configure succeeded against a pre-C++11-ABI libtorch"
  fail=1
fi
expect full "_GLIBCXX_USE_CXX11_ABI=0, but the system's"
expect full "libtorch-cxx11-abi-shared-with-deps"

# 2. The model-only build takes libtorch's ABI for every target; NCCL and Gloo are off, saying why.
configure model -DTIMCLR_MODEL_ONLY=ON || { echo "FAIL model: configure failed"; tail -30 "$work/model.log"; fail=1; }
expect model "_GLIBCXX_USE_CXX11_ABI=0 (libtorch's) on every target"
expect model "NCCL off: libtorch has CUDA but no nccl.h was found"
expect model "Gloo off: libtorch"
if grep -q "_GLIBCXX_USE_CXX11_ABI=0" "$work/model/compile_commands.json" 2>/dev/null ||
   grep -rq "_GLIBCXX_USE_CXX11_ABI=0" "$work/model/liblearn/CMakeFiles" 2>/dev/null; then
  echo "ok   model: the ABI define reaches the compile commands"
else
  echo "FAIL model: no _GLIBCXX_USE_CXX11_ABI=0 in the generated compile commands"
  fail=1
fi

# 3. An nccl.h is used only at libtorch's own NCCL version.
mkdir -p "$work/nccl/include"
printf '#define NCCL_MAJOR 2\n#define NCCL_MINOR 21\n#define NCCL_PATCH 5\n' >"$work/nccl/include/nccl.h"
NCCL_ROOT="$work/nccl" configure nccl_same -DTIMCLR_MODEL_ONLY=ON -DTIMCLR_TORCH_NCCL_VERSION=2.21.5 ||
  { echo "FAIL nccl_same: configure failed"; fail=1; }
expect nccl_same "distributed training over NCCL 2.21.5"
NCCL_ROOT="$work/nccl" configure nccl_other -DTIMCLR_MODEL_ONLY=ON -DTIMCLR_TORCH_NCCL_VERSION=2.20.5 ||
  { echo "FAIL nccl_other: configure failed"; fail=1; }
expect nccl_other "NCCL off: nccl.h is 2.21.5"
expect nccl_other "libtorch has NCCL 2.20.5"
NCCL_ROOT="$work/nccl" configure nccl_unknown -DTIMCLR_MODEL_ONLY=ON ||
  { echo "FAIL nccl_unknown: configure failed"; fail=1; }
expect nccl_unknown "could not ask libtorch for its NCCL version"

# 4. A cxx11-ABI zip configures the full build, with the ABI shared by every target.
configure cxx11 -DTIMCLR_STUB_TORCH_CXX_FLAGS=-D_GLIBCXX_USE_CXX11_ABI=1 -DTIMCLR_BUILD_LEARN=ON ||
  { echo "FAIL cxx11: configure failed"; tail -30 "$work/cxx11.log"; fail=1; }
expect cxx11 "_GLIBCXX_USE_CXX11_ABI=1: libtorch's and every target's"
exit $fail
