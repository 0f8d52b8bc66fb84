# Two executables from one registry (registry.cpp): `timclr` holds the data verbs and starts
# without libtorch; `timclr-learn`, its sibling, holds every verb plus the learner verbs
# (tools/learn/) and is what `timclr pretrain ...` runs (git-style, from timclr's own directory).
if(TIMCLR_DEPLOY_ONLY)
  # No libtorch and no data verbs: `timclr detect` (the deploy API's OpenCV DNN backend) alone.
  add_executable(timclr main.cpp registry.cpp cli.cpp omp_wait.cpp learn_executable.cpp learn/detect.cpp)
  target_link_libraries(timclr PRIVATE timclr_deploy Boost::program_options timclr_warnings)
  target_compile_definitions(timclr PRIVATE TIMCLR_HAS_DEPLOY=1)
  install(TARGETS timclr EXPORT timclrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  return()
endif()
file(GLOB TIMCLR_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM TIMCLR_TOOL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/registry.cpp ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(timclr_tool_verbs OBJECT ${TIMCLR_TOOL_SOURCES})
target_link_libraries(timclr_tool_verbs PUBLIC timclr_study timclr_data Boost::program_options PRIVATE timclr_warnings)

add_executable(timclr main.cpp registry.cpp)
target_link_libraries(timclr PRIVATE timclr_tool_verbs timclr_study timclr_data Boost::program_options timclr_warnings)
if(TIMCLR_BUILD_LEARN)
  target_compile_definitions(timclr PRIVATE TIMCLR_HAS_LEARN=1)
  file(GLOB TIMCLR_LEARN_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/learn/*.cpp)
  add_executable(timclr-learn main.cpp registry.cpp ${TIMCLR_LEARN_TOOL_SOURCES})
  target_link_libraries(timclr-learn PRIVATE timclr_tool_verbs timclr_learn Boost::program_options timclr_warnings)
  target_compile_definitions(timclr-learn PRIVATE TIMCLR_HAS_LEARN=1 TIMCLR_LEARN_EXECUTABLE=1)
  target_precompile_headers(timclr-learn PRIVATE <torch/torch.h>)
  add_dependencies(timclr timclr-learn)
  install(TARGETS timclr-learn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS timclr EXPORT timclrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
