# liblearn: the learners (TimCLR, MYOLOv4, baselines), on libtorch; reads shards through libdata.
file(GLOB_RECURSE TIMCLR_LEARN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(timclr_learn ${TIMCLR_LEARN_SOURCES})
add_library(timclr::learn ALIAS timclr_learn)
set_target_properties(timclr_learn PROPERTIES EXPORT_NAME learn)
target_link_libraries(timclr_learn PUBLIC timclr_data ${TORCH_LIBRARIES} PRIVATE $<BUILD_INTERFACE:timclr_warnings>)
target_compile_options(timclr_learn PRIVATE ${TORCH_CXX_FLAGS})
install(TARGETS timclr_learn EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liblearn
        FILES_MATCHING PATTERN "*.hpp")
