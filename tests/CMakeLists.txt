include(GoogleTest)
file(GLOB TIMCLR_DATA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/*.cpp)
add_executable(timclr_data_tests ${TIMCLR_DATA_TEST_SOURCES} support/test_support.cpp support/ntu_fixture.cpp support/annotation_fixture.cpp
                                  support/pair_cache_fixture.cpp)
target_include_directories(timclr_data_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(timclr_data_tests PRIVATE timclr_data GTest::gtest_main timclr_warnings)
target_compile_definitions(timclr_data_tests PRIVATE TIMCLR_BINARY="$<TARGET_FILE:timclr>"
                                                     TIMCLR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(timclr_data_tests timclr)
gtest_discover_tests(timclr_data_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(TIMCLR_BUILD_LEARN)
  file(GLOB TIMCLR_LEARN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/learn/*.cpp)
  if(TIMCLR_LEARN_TEST_SOURCES)
    add_executable(timclr_learn_tests ${TIMCLR_LEARN_TEST_SOURCES} support/test_support.cpp support/ntu_fixture.cpp)
    target_include_directories(timclr_learn_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(timclr_learn_tests PRIVATE timclr_learn GTest::gtest_main timclr_warnings)
    target_compile_definitions(timclr_learn_tests PRIVATE TIMCLR_BINARY="$<TARGET_FILE:timclr>"
                                                          TIMCLR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(timclr_learn_tests timclr timclr-learn)
    target_precompile_headers(timclr_learn_tests PRIVATE <torch/torch.h>)
    gtest_discover_tests(timclr_learn_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
  endif()
endif()

# The state-dict reader (liblearn/io) and its hostile-file tests alone, with the few libdata core
# files it needs: small enough to build instrumented in CI's data-layer sanitizer suite, where
# the rest of liblearn stays out (TIMCLR_SANITIZE=data scripts/test sets this).
if(TIMCLR_SANITIZE_LEARN_IO AND NOT TIMCLR_BUILD_LEARN)
  add_executable(timclr_io_asan_tests ${PROJECT_SOURCE_DIR}/liblearn/io/state_dict.cpp ${PROJECT_SOURCE_DIR}/liblearn/io/pickle.cpp
                 ${PROJECT_SOURCE_DIR}/libdata/core/error.cpp ${PROJECT_SOURCE_DIR}/libdata/core/files.cpp
                 ${PROJECT_SOURCE_DIR}/libdata/core/write_env.cpp learn/hostile_files_test.cpp learn/learn_fixture.cpp
                 support/test_support.cpp)
  target_include_directories(timclr_io_asan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
  target_link_libraries(timclr_io_asan_tests PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json PkgConfig::XXHASH
                        PkgConfig::LIBDEFLATE GTest::gtest_main Threads::Threads timclr_warnings)
  target_compile_definitions(timclr_io_asan_tests PRIVATE TIMCLR_BINARY="$<TARGET_FILE:timclr>"
                                                           TIMCLR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(timclr_io_asan_tests TEST_PREFIX "io_asan." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# Script tests (Python reference checks, CLI end-to-end): each tests/scripts/test_*.sh or *.py is one ctest.
file(GLOB TIMCLR_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_*)
foreach(script ${TIMCLR_SCRIPT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME script.${name} COMMAND ${script})
  set_tests_properties(script.${name} PROPERTIES TIMEOUT 900
    ENVIRONMENT "TIMCLR=$<TARGET_FILE:timclr>;TIMCLR_SOURCE_DIR=${PROJECT_SOURCE_DIR};TIMCLR_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
