# A stand-in for the TorchConfig.cmake of a PyTorch 2.x CUDA libtorch zip, for the configure-only
# test (tests/scripts/test_torch_zip_configure.sh): the variables such a zip sets (pre-C++11 ABI,
# CUDA on, no nccl.h, no Gloo headers), and no libraries. Never built against.
set(Torch_VERSION 2.5.1)
get_filename_component(TORCH_INSTALL_PREFIX "${CMAKE_CURRENT_LIST_DIR}" ABSOLUTE)
set(TORCH_INCLUDE_DIRS ${TORCH_INSTALL_PREFIX}/include ${TORCH_INSTALL_PREFIX}/include/torch/csrc/api/include)
if(NOT TARGET torch)
  add_library(torch INTERFACE IMPORTED)
endif()
set(TORCH_LIBRARIES torch)
set(CAFFE2_USE_CUDA ON)
set(TORCH_CUDA_LIBRARIES ${TORCH_INSTALL_PREFIX}/lib/libc10_cuda.so)
set(TORCH_CXX_FLAGS "${TIMCLR_STUB_TORCH_CXX_FLAGS}")
if(NOT DEFINED TIMCLR_STUB_TORCH_CXX_FLAGS)
  set(TORCH_CXX_FLAGS "-D_GLIBCXX_USE_CXX11_ABI=0")
endif()
set_property(TARGET torch PROPERTY INTERFACE_COMPILE_OPTIONS "${TORCH_CXX_FLAGS}")
set(TORCH_LIBRARY torch)
set(Torch_FOUND TRUE)
