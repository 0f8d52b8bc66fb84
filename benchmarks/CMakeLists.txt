# Benchmarks print numbers; they are never timed assertions. Run them through scripts/bench.
file(GLOB TIMCLR_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${TIMCLR_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE timclr_data timclr_warnings)
endforeach()
