# A separate project that uses an installed timclr through find_package (the install test).
cmake_minimum_required(VERSION 3.18)
project(timclr_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(timclr 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE timclr::data)
