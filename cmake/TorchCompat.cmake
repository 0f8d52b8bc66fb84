# After find_package(Torch): make the rest of the build agree with the libtorch found, whether
# Debian's (1.13, CPU) or a PyTorch zip (2.x, CUDA) given through CMAKE_PREFIX_PATH / Torch_DIR.
#
# 1. The libstdc++ ABI. TORCH_CXX_FLAGS says which one libtorch was built with
#    (-D_GLIBCXX_USE_CXX11_ABI=0 or 1). Every target of this project is built with it, not only
#    those that link torch (where it differs from the compiler's default it is defined for all),
#    so that std::string crosses libdata / liblearn / tools intact.
#    Debian's OpenCV, Boost, HDF5 and the rest use the C++11 ABI: against a pre-C++11-ABI zip a
#    full build cannot link, so configure stops and says which zip to take instead;
#    TIMCLR_MODEL_ONLY=ON (libtorch + nlohmann-json only) builds with either ABI.
# 2. NCCL. ProcessGroupNCCL.hpp includes <nccl.h>, which the zips do not ship, and it creates
#    ProcessGroupNCCL::Options inline, so a mismatched nccl.h corrupts memory silently. NCCL is
#    on only where nccl.h is found and its version equals the NCCL that libtorch reports (asked
#    by a small program at configure time, or given as TIMCLR_TORCH_NCCL_VERSION=MAJOR.MINOR.PATCH,
#    e.g. from python -c "import torch; print(torch.cuda.nccl.version())"). Otherwise it is off,
#    with a message: --dist-backend gloo remains.
# Results: TIMCLR_TORCH_ABI (0 or 1), TIMCLR_TORCH_CUDA, TIMCLR_NCCL (ON/OFF).

set(TIMCLR_TORCH_ABI "")
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=([01])")
  set(TIMCLR_TORCH_ABI ${CMAKE_MATCH_1})
endif()
include(CheckCXXSourceCompiles)
check_cxx_source_compiles("#include <string>
#if !_GLIBCXX_USE_CXX11_ABI
#error old ABI
#endif
int main() { return 0; }" TIMCLR_DEFAULT_CXX11_ABI)
if(TIMCLR_DEFAULT_CXX11_ABI)
  set(TIMCLR_PROJECT_ABI 1)
else()
  set(TIMCLR_PROJECT_ABI 0)
endif()
if(TIMCLR_TORCH_ABI STREQUAL "")
  message(STATUS "timclr: libtorch states no _GLIBCXX_USE_CXX11_ABI: the compiler's default (${TIMCLR_PROJECT_ABI})")
elseif(NOT TIMCLR_TORCH_ABI STREQUAL TIMCLR_PROJECT_ABI AND NOT TIMCLR_MODEL_ONLY)
  message(FATAL_ERROR
          "timclr: this libtorch (${TORCH_INSTALL_PREFIX}) is built with _GLIBCXX_USE_CXX11_ABI=${TIMCLR_TORCH_ABI}, "
          "but the system's C++ libraries (OpenCV, Boost, HDF5, TBB) use _GLIBCXX_USE_CXX11_ABI=${TIMCLR_PROJECT_ABI}: "
          "the tools cannot link both. Use the cxx11-ABI libtorch "
          "(libtorch-cxx11-abi-shared-with-deps-*.zip), or configure with "
          "-DTIMCLR_MODEL_ONLY=ON to build the model code alone.")
elseif(TIMCLR_TORCH_ABI STREQUAL TIMCLR_PROJECT_ABI)
  message(STATUS "timclr: _GLIBCXX_USE_CXX11_ABI=${TIMCLR_TORCH_ABI}: libtorch's and every target's")
else()
  add_compile_definitions(_GLIBCXX_USE_CXX11_ABI=${TIMCLR_TORCH_ABI})
  message(STATUS "timclr: _GLIBCXX_USE_CXX11_ABI=${TIMCLR_TORCH_ABI} (libtorch's) on every target (the "
                 "compiler's default is ${TIMCLR_PROJECT_ABI})")
endif()

set(TIMCLR_TORCH_CUDA OFF)
if(TORCH_CUDA_LIBRARIES OR CAFFE2_USE_CUDA)
  set(TIMCLR_TORCH_CUDA ON)
endif()

set(TIMCLR_NCCL OFF)
if(TIMCLR_TORCH_CUDA)
  find_path(TIMCLR_NCCL_INCLUDE nccl.h HINTS ${TORCH_INSTALL_PREFIX}/include ENV NCCL_ROOT ENV NCCL_HOME
            PATH_SUFFIXES include)
  if(NOT TIMCLR_NCCL_INCLUDE)
    message(STATUS "timclr: NCCL off: libtorch has CUDA but no nccl.h was found (set NCCL_ROOT to the NCCL "
                   "of the same version as libtorch's); distributed CUDA runs need --dist-backend gloo")
  else()
    file(STRINGS ${TIMCLR_NCCL_INCLUDE}/nccl.h _nccl_lines REGEX "#define NCCL_(MAJOR|MINOR|PATCH) ")
    set(_nccl_header_version "")
    foreach(part MAJOR MINOR PATCH)
      string(REGEX MATCH "NCCL_${part} +([0-9]+)" _m "${_nccl_lines}")
      list(APPEND _nccl_header_version ${CMAKE_MATCH_1})
    endforeach()
    list(JOIN _nccl_header_version "." _nccl_header_version)
    set(_nccl_torch_version "${TIMCLR_TORCH_NCCL_VERSION}")
    if(_nccl_torch_version STREQUAL "" AND NOT CMAKE_CROSSCOMPILING)
      # torch::cuda::nccl::version(): (major << 32) | (minor << 16) | patch.
      file(WRITE ${CMAKE_BINARY_DIR}/timclr_nccl_version.cpp
           "#include <cstdint>\n#include <cstdio>\nnamespace torch { namespace cuda { namespace nccl {\n"
           "std::uint64_t version(); } } }\nint main() { const auto v = torch::cuda::nccl::version();\n"
           "std::printf(\"%u.%u.%u\", unsigned(v >> 32), unsigned((v >> 16) & 0xffff), unsigned(v & 0xffff)); }\n")
      try_run(_nccl_run _nccl_compiled ${CMAKE_BINARY_DIR}/timclr_nccl_probe ${CMAKE_BINARY_DIR}/timclr_nccl_version.cpp
              LINK_LIBRARIES ${TORCH_LIBRARIES} RUN_OUTPUT_VARIABLE _nccl_torch_version)
      if(NOT _nccl_compiled OR NOT _nccl_run EQUAL 0)
        set(_nccl_torch_version "")
      endif()
    endif()
    if(_nccl_torch_version STREQUAL "")
      message(STATUS "timclr: NCCL off: found nccl.h ${_nccl_header_version} (${TIMCLR_NCCL_INCLUDE}) but could "
                     "not ask libtorch for its NCCL version; give it as -DTIMCLR_TORCH_NCCL_VERSION=X.Y.Z")
    elseif(NOT _nccl_torch_version STREQUAL _nccl_header_version)
      message(STATUS "timclr: NCCL off: nccl.h is ${_nccl_header_version} (${TIMCLR_NCCL_INCLUDE}) but libtorch "
                     "has NCCL ${_nccl_torch_version}: install the matching NCCL headers (NCCL_ROOT)")
    else()
      set(TIMCLR_NCCL ON)
      message(STATUS "timclr: distributed training over NCCL ${_nccl_header_version} (${TIMCLR_NCCL_INCLUDE})")
    endif()
  endif()
endif()
