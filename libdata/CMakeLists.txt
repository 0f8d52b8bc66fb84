# libdata: the dataset layer (NTU RGB+D, detection datasets, shards). No libtorch here.
file(GLOB_RECURSE TIMCLR_DATA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
include(${PROJECT_SOURCE_DIR}/cmake/TimclrOptions.cmake)
list(REMOVE_ITEM TIMCLR_DATA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/core/options.cpp)
configure_file(core/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/libdata/core/version.hpp @ONLY)
if(TIMCLR_DEPLOY_ONLY)
  # What liblearn/deploy and `timclr detect` take from libdata, and nothing else: the letterbox
  # and normalisation, errors, JSON files, image headers, COCO results.
  set(TIMCLR_DATA_SOURCES)
  foreach(source augment/letterbox augment/view_transform augment/photometric core/error core/files core/write_env
                 core/image_header core/suggest eval/coco_results eval/coco_evaluator eval/coco_summary)
    list(APPEND TIMCLR_DATA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${source}.cpp)
  endforeach()
endif()
add_library(timclr_data ${TIMCLR_DATA_SOURCES})
add_library(timclr::data ALIAS timclr_data)
set_target_properties(timclr_data PROPERTIES EXPORT_NAME data)
target_include_directories(timclr_data PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
if(TIMCLR_DEPLOY_ONLY)
  target_link_libraries(timclr_data
    PUBLIC opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json Threads::Threads timclr_sanitize
    PRIVATE PkgConfig::XXHASH $<BUILD_INTERFACE:timclr_warnings>)
else()
  target_include_directories(timclr_data SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
  target_link_libraries(timclr_data
    PUBLIC opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d ${HDF5_C_LIBRARIES} TBB::tbb
           nlohmann_json::nlohmann_json Threads::Threads timclr_sanitize timclr_options
    PRIVATE PkgConfig::FFMPEG PkgConfig::XXHASH PkgConfig::LIBDEFLATE PkgConfig::PUGIXML
            $<BUILD_INTERFACE:timclr_warnings>)
endif()
target_include_directories(timclr_data SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
install(TARGETS timclr_options timclr_data EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/libdata
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/libdata/core/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/libdata/core)
