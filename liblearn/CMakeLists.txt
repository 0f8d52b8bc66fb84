# liblearn: the learners (TimCLR, MYOLOv4, baselines), on libtorch; reads shards through libdata.
# timclr_learn_model: the model code alone (backbones, learners, losses, optimisers), which
# needs libtorch and nlohmann-json only, so it also builds where no data libraries exist
# (TIMCLR_MODEL_ONLY); timclr_learn adds the runs, I/O and evaluation over libdata.
set(TIMCLR_LEARN_MODEL_DIRS backbones detect dist learners)
# deploy/: timclr_deploy_core (the model code links it) and, with libdata, timclr_deploy.
add_subdirectory(deploy)
set(TIMCLR_LEARN_MODEL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/train/optimizer.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/train/precision.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/train/loss_scaler.cpp)
# The declared settings: timclr_options (cmake/TimclrOptions.cmake), JSON only.
include(${PROJECT_SOURCE_DIR}/cmake/TimclrOptions.cmake)
foreach(dir ${TIMCLR_LEARN_MODEL_DIRS})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(APPEND TIMCLR_LEARN_MODEL_SOURCES ${sources})
endforeach()
add_library(timclr_learn_model STATIC ${TIMCLR_LEARN_MODEL_SOURCES})
target_include_directories(timclr_learn_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(timclr_learn_model PUBLIC ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json timclr_options
                                                timclr_deploy_core)
target_compile_options(timclr_learn_model PRIVATE ${TORCH_CXX_FLAGS})
if(TARGET timclr_warnings)
  target_link_libraries(timclr_learn_model PRIVATE $<BUILD_INTERFACE:timclr_warnings>)
endif()
# libtorch's headers dominate compile time (~40 s per file); parse them once per target.
target_precompile_headers(timclr_learn_model PRIVATE <torch/torch.h>)
# Distributed training (dist/group.cpp) over c10d: Gloo when its headers are there, NCCL when
# cmake/TorchCompat.cmake found an nccl.h of libtorch's own NCCL version. Gloo's headers come
# from the libtorch install when it ships them (a zip: Gloo's code is inside libtorch_cpu, so no
# second Gloo is linked); else from the system (Debian: libgloo-dev, whose libgloo Debian's
# libtorch itself links) only when libtorch is the system's, since another build's Gloo may
# differ from the system headers.
set(TIMCLR_GROUP_SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/dist/group.cpp)
get_filename_component(_torch_prefix "${TORCH_INSTALL_PREFIX}" REALPATH)
set(TIMCLR_SYSTEM_TORCH OFF)
if(_torch_prefix MATCHES "^/usr(/|$)" AND NOT _torch_prefix MATCHES "^/usr/local(/|$)")
  set(TIMCLR_SYSTEM_TORCH ON)
endif()
if(TIMCLR_SYSTEM_TORCH)
  unset(TIMCLR_TORCH_GLOO_INCLUDE CACHE)
else()
  find_path(TIMCLR_TORCH_GLOO_INCLUDE gloo/algorithm.h PATHS ${TORCH_INSTALL_PREFIX}/include NO_DEFAULT_PATH)
endif()
if(TIMCLR_TORCH_GLOO_INCLUDE)
  set_property(SOURCE ${TIMCLR_GROUP_SOURCE} APPEND PROPERTY COMPILE_DEFINITIONS TIMCLR_HAVE_GLOO)
  target_include_directories(timclr_learn_model SYSTEM PRIVATE ${TIMCLR_TORCH_GLOO_INCLUDE})
  message(STATUS "timclr: distributed training over Gloo (libtorch's own, headers in ${TIMCLR_TORCH_GLOO_INCLUDE})")
else()
  find_path(TIMCLR_GLOO_INCLUDE gloo/algorithm.h)
  find_library(TIMCLR_GLOO_LIBRARY gloo)
  if(TIMCLR_GLOO_INCLUDE AND TIMCLR_GLOO_LIBRARY AND TIMCLR_SYSTEM_TORCH)
    set_property(SOURCE ${TIMCLR_GROUP_SOURCE} APPEND PROPERTY COMPILE_DEFINITIONS TIMCLR_HAVE_GLOO)
    target_include_directories(timclr_learn_model SYSTEM PRIVATE ${TIMCLR_GLOO_INCLUDE})
    target_link_libraries(timclr_learn_model PUBLIC ${TIMCLR_GLOO_LIBRARY})
    message(STATUS "timclr: distributed training over Gloo (${TIMCLR_GLOO_LIBRARY})")
  elseif(TIMCLR_GLOO_INCLUDE)
    message(STATUS "timclr: Gloo off: libtorch (${TORCH_INSTALL_PREFIX}) ships no Gloo headers, and the "
                   "system's may not match the Gloo inside it")
  else()
    message(STATUS "timclr: no Gloo headers/library: distributed training over Gloo disabled")
  endif()
endif()
if(TIMCLR_NCCL)
  set_property(SOURCE ${TIMCLR_GROUP_SOURCE} APPEND PROPERTY COMPILE_DEFINITIONS TIMCLR_HAVE_NCCL)
  target_include_directories(timclr_learn_model SYSTEM PRIVATE ${TIMCLR_NCCL_INCLUDE})
endif()
# precision.cpp reads a GPU's compute capability through ATen's CUDA context (CUDA libtorch only).
if(TIMCLR_TORCH_CUDA)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/train/precision.cpp APPEND PROPERTY COMPILE_DEFINITIONS
                                                                                  TIMCLR_TORCH_CUDA)
endif()
# group.cpp includes c10d's headers, which the precompiled <torch/torch.h> does not cover.
set_source_files_properties(${TIMCLR_GROUP_SOURCE} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
if(TIMCLR_MODEL_ONLY)
  return()
endif()

file(GLOB_RECURSE TIMCLR_LEARN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM TIMCLR_LEARN_SOURCES ${TIMCLR_LEARN_MODEL_SOURCES})
# deploy/ and study/ are targets of their own (study/CMakeLists.txt: no libtorch).
list(FILTER TIMCLR_LEARN_SOURCES EXCLUDE REGEX "/liblearn/(deploy|study)/")
add_library(timclr_learn ${TIMCLR_LEARN_SOURCES})
add_library(timclr::learn ALIAS timclr_learn)
set_target_properties(timclr_learn PROPERTIES EXPORT_NAME learn)
# libdeflate: the CRC-32 of every torch.save record read (io/pickle.cpp).
target_link_libraries(timclr_learn PUBLIC timclr_learn_model timclr_deploy timclr_study timclr_data ${TORCH_LIBRARIES}
                      PRIVATE $<BUILD_INTERFACE:timclr_warnings> PkgConfig::LIBDEFLATE)
target_compile_options(timclr_learn PRIVATE ${TORCH_CXX_FLAGS})
target_precompile_headers(timclr_learn PRIVATE <torch/torch.h>)
install(TARGETS timclr_learn_model timclr_learn EXPORT timclrTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liblearn
        FILES_MATCHING PATTERN "*.hpp")
