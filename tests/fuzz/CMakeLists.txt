# libFuzzer targets, one per parser of untrusted bytes (tests/fuzz/README.md). Built only with
# TIMCLR_FUZZ=ON and clang (scripts/fuzz configures build-fuzz/ so): libdata is compiled with
# ASan + UBSan and libFuzzer's coverage (-fsanitize=fuzzer-no-link, via timclr_sanitize), each
# target links libFuzzer's main (-fsanitize=fuzzer).
file(GLOB TIMCLR_FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
list(REMOVE_ITEM TIMCLR_FUZZ_TARGETS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_support.cpp)
add_library(timclr_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(timclr_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(timclr_fuzz_support PUBLIC timclr_data timclr_warnings)

# Sources outside libdata that a target needs, compiled into it (instrumented alike).
set(TIMCLR_FUZZ_EXTRA_fuzz_state_dict ${PROJECT_SOURCE_DIR}/liblearn/io/state_dict.cpp
                                      ${PROJECT_SOURCE_DIR}/liblearn/io/pickle.cpp)
set(TIMCLR_FUZZ_EXTRA_fuzz_study ${PROJECT_SOURCE_DIR}/liblearn/study/study_plan.cpp)
set(TIMCLR_FUZZ_EXTRA_fuzz_detector_export ${PROJECT_SOURCE_DIR}/liblearn/deploy/onnx_metadata.cpp
                                           ${PROJECT_SOURCE_DIR}/liblearn/deploy/export_metadata.cpp)

foreach(source ${TIMCLR_FUZZ_TARGETS})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source} ${TIMCLR_FUZZ_EXTRA_${name}})
  target_link_libraries(${name} PRIVATE timclr_fuzz_support)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(name STREQUAL "fuzz_state_dict")
    target_link_libraries(${name} PRIVATE ${TORCH_LIBRARIES})
  endif()
endforeach()
