# liblearn/deploy: the detector as a library call (detector.hpp), no libtorch.
#   timclr_deploy_core  decode, score rule and NMS in plain C++ (postprocess.cpp): no OpenCV
#                       either, so the model code (timclr_learn_model, TIMCLR_MODEL_ONLY
#                       included) shares it for evaluation
#   timclr_deploy       Detector, the backends' table with OpenCV DNN, the export metadata, the
#                       ONNX metadata reader and `detect` on image files; needs libdata and
#                       OpenCV's dnn module. Built by the full build and by TIMCLR_DEPLOY_ONLY.
add_library(timclr_deploy_core STATIC ${CMAKE_CURRENT_SOURCE_DIR}/postprocess.cpp)
target_include_directories(timclr_deploy_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
if(TARGET timclr_warnings)
  target_link_libraries(timclr_deploy_core PRIVATE $<BUILD_INTERFACE:timclr_warnings>)
endif()
install(TARGETS timclr_deploy_core EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(NOT TARGET timclr_data)
  return()
endif()

file(GLOB TIMCLR_DEPLOY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM TIMCLR_DEPLOY_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/postprocess.cpp)
add_library(timclr_deploy ${TIMCLR_DEPLOY_SOURCES})
add_library(timclr::deploy ALIAS timclr_deploy)
set_target_properties(timclr_deploy PROPERTIES EXPORT_NAME deploy)
target_link_libraries(timclr_deploy PUBLIC timclr_deploy_core timclr_data opencv_dnn
                      PRIVATE $<BUILD_INTERFACE:timclr_warnings>)
install(TARGETS timclr_deploy EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liblearn/deploy
        FILES_MATCHING PATTERN "*.hpp")
