# Benchmarks print numbers; they are never timed assertions. Run them through scripts/bench.
file(GLOB TIMCLR_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
list(REMOVE_ITEM TIMCLR_BENCH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_pretrain_step.cpp)
foreach(source ${TIMCLR_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE timclr_data timclr_warnings)
endforeach()
if(TIMCLR_BUILD_LEARN)
  add_executable(bench_pretrain_step bench_pretrain_step.cpp)  # libtorch + liblearn's model code only
  target_link_libraries(bench_pretrain_step PRIVATE timclr_learn_model timclr_warnings)
endif()
