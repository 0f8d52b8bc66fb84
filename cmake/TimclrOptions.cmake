# timclr_options: the declared settings (libdata/core/options.cpp: JSON only, no OpenCV, HDF5
# or libtorch), linked by timclr_data and by timclr_learn_model, so the model-only build
# (TIMCLR_MODEL_ONLY) gets them without the rest of libdata.
if(NOT TARGET timclr_options)
  add_library(timclr_options STATIC ${PROJECT_SOURCE_DIR}/libdata/core/options.cpp)
  target_include_directories(timclr_options PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(timclr_options PUBLIC nlohmann_json::nlohmann_json)
  foreach(flags timclr_sanitize timclr_warnings)
    if(TARGET ${flags})
      target_link_libraries(timclr_options PRIVATE $<BUILD_INTERFACE:${flags}>)
    endif()
  endforeach()
endif()
