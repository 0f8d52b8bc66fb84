# timclr_study: studies (plan, runner, report, statistics, charts) over libdata alone, no
# libtorch: the children it runs do the training, and the jobs' declarations reach it as data
# (`timclr learn options`). Its own target, built with libdata whether or not liblearn is, so
# that `timclr` runs studies and an include of libtorch here fails to build.
file(GLOB TIMCLR_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(timclr_study STATIC ${TIMCLR_STUDY_SOURCES})
target_link_libraries(timclr_study PUBLIC timclr_data PRIVATE $<BUILD_INTERFACE:timclr_warnings>)
install(TARGETS timclr_study EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
