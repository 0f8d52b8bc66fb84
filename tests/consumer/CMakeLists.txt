# A robot project's own build that links timclr's detector from an installed tree:
#   cmake -S tests/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/where/timclr/is/installed
# (tests/scripts/test_install_package.sh builds and runs it). The deploy component needs OpenCV
# (with its dnn module) and no libtorch; with timclr::learn present, the example can also run
# the libtorch backend.
cmake_minimum_required(VERSION 3.18)
project(timclr_deploy_consumer LANGUAGES C CXX)  # C: the package config finds HDF5 (for timclr::data)
set(CMAKE_CXX_STANDARD 17)
find_package(timclr 0.1 REQUIRED COMPONENTS deploy OPTIONAL_COMPONENTS learn)
find_package(OpenCV REQUIRED COMPONENTS videoio)  # the example's own: frames from a video or camera
add_executable(rgbd_loop rgbd_loop.cpp)
target_link_libraries(rgbd_loop PRIVATE timclr::deploy opencv_videoio)
if(TARGET timclr::learn)
  target_link_libraries(rgbd_loop PRIVATE timclr::learn)
  target_compile_definitions(rgbd_loop PRIVATE RGBD_LOOP_WITH_TORCH)
endif()
