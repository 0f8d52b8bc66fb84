cmake_minimum_required(VERSION 3.18)
project(timclr VERSION 0.1.0 DESCRIPTION "RGB-D person detection: TimCLR pretraining and MYOLOv4" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TIMCLR_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TIMCLR_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(TIMCLR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TIMCLR_BUILD_LEARN "Build liblearn (needs libtorch)" ON)
option(TIMCLR_SANITIZE_LEARN_IO "With TIMCLR_BUILD_LEARN=OFF: still build liblearn/io's reader and its hostile-file tests (timclr_io_asan_tests), for the sanitizer suite" OFF)

option(TIMCLR_FUZZ "Build the libFuzzer targets (tests/fuzz/) with clang, ASan and UBSan, and nothing else but libdata (scripts/fuzz)" OFF)

option(TIMCLR_MODEL_ONLY "Build only liblearn's model code and bench_pretrain_step (needs libtorch alone)" OFF)
option(TIMCLR_DEPLOY_ONLY "Build libdata, the deploy library (liblearn/deploy, OpenCV DNN backend) and timclr with detect: no libtorch" OFF)
if(TIMCLR_DEPLOY_ONLY)
  set(TIMCLR_BUILD_LEARN OFF)
  set(TIMCLR_BUILD_TESTS OFF)
  set(TIMCLR_BUILD_BENCHMARKS OFF)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# A machine with libtorch and nothing else (a GPU box with PyTorch's libtorch): the model code
# and the step benchmark, no data layer.
if(TIMCLR_MODEL_ONLY)
  find_package(Torch REQUIRED)
  include(cmake/TorchCompat.cmake)
  find_package(nlohmann_json 3.9 REQUIRED)
  add_subdirectory(liblearn)
  add_executable(bench_pretrain_step benchmarks/bench_pretrain_step.cpp)
  target_link_libraries(bench_pretrain_step PRIVATE timclr_learn_model)
  return()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
find_package(PkgConfig REQUIRED)

find_package(Boost REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET GLOBAL libxxhash)
if(TIMCLR_DEPLOY_ONLY)  # OpenCV (with dnn), Boost.Program_options, nlohmann-json, xxhash: nothing else
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
else()
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn)
  find_package(HDF5 REQUIRED COMPONENTS C)
  find_package(TBB REQUIRED)
  pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET GLOBAL libavformat libavcodec libswscale libavutil)
  pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)
  pkg_check_modules(PUGIXML REQUIRED IMPORTED_TARGET GLOBAL pugixml)
endif()
if(TIMCLR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TIMCLR_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++, as scripts/fuzz does")
  endif()
  set(TIMCLR_SANITIZE ON)
  set(TIMCLR_BUILD_LEARN OFF)
endif()
if(TIMCLR_BUILD_LEARN OR TIMCLR_SANITIZE_LEARN_IO OR TIMCLR_FUZZ)
  find_package(Torch REQUIRED)
  include(cmake/TorchCompat.cmake)
endif()

# Warnings and sanitizers apply to our own targets only (third-party headers are SYSTEM).
add_library(timclr_warnings INTERFACE)
target_compile_options(timclr_warnings INTERFACE -Wall -Wextra -Wpedantic)
# Sanitizers travel with the libraries (PUBLIC): whoever links an instrumented static libdata,
# an installed one included, must link the sanitizer runtimes too.
add_library(timclr_sanitize INTERFACE)
if(TIMCLR_SANITIZE)
  # GCC 12 warns -Wmaybe-uninitialized inside libstdc++'s <regex> only when instrumented (a known
  # false positive of the sanitizers' code); the Release build keeps the warning.
  target_compile_options(timclr_sanitize INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined -Wno-maybe-uninitialized)
  target_link_options(timclr_sanitize INTERFACE -fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    target_compile_options(timclr_sanitize INTERFACE -Wno-unknown-warning-option)
  endif()
  if(TIMCLR_FUZZ)  # libFuzzer's coverage in every instrumented object; the targets link its main
    target_compile_options(timclr_sanitize INTERFACE -fsanitize=fuzzer-no-link)
  endif()
endif()
target_link_libraries(timclr_warnings INTERFACE timclr_sanitize)
install(TARGETS timclr_warnings timclr_sanitize EXPORT timclrTargets)

add_subdirectory(libdata)
if(TIMCLR_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()
if(NOT TIMCLR_DEPLOY_ONLY)
  add_subdirectory(liblearn/study)
endif()
if(TIMCLR_BUILD_LEARN)
  add_subdirectory(liblearn)
elseif(TIMCLR_DEPLOY_ONLY)
  add_subdirectory(liblearn/deploy)
endif()
add_subdirectory(tools)

if(TIMCLR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TIMCLR_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/timclr/schemas)
install(EXPORT timclrTargets NAMESPACE timclr:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/timclr)
configure_package_config_file(cmake/timclrConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/timclrConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/timclr)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/timclrConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/timclrConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/timclrConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/timclr)
