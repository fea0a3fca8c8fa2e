cmake_minimum_required(VERSION 3.24)
project(trbvh VERSION 0.1.0 LANGUAGES CXX)

# The CUDA backend: AUTO builds it when nvcc is found, ON requires it, OFF skips it.
set(TRBVH_CUDA AUTO CACHE STRING "Build the CUDA backend (AUTO, ON or OFF)")
set_property(CACHE TRBVH_CUDA PROPERTY STRINGS AUTO ON OFF)
option(TRBVH_PYTHON "Build the Python extension module (always on under scikit-build-core)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)

# The CPU backend and the shared core math. -ffp-contract=off keeps the core math free of fused
# multiply-adds so that the CPU and CUDA backends round identically (DESIGN.md).
file(GLOB TRBVH_CPU_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/cpu/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/reference/*.cpp)
add_library(trbvh STATIC ${TRBVH_CPU_SOURCES})
add_library(trbvh::trbvh ALIAS trbvh)
target_include_directories(trbvh
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
target_link_libraries(trbvh PUBLIC OpenMP::OpenMP_CXX)
target_compile_options(trbvh PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off -Wall -Wextra>)

# CUDA backend.
set(TRBVH_CUDA_ENABLED OFF)
if(NOT TRBVH_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    set(TRBVH_CUDA_ENABLED ON)
  elseif(TRBVH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "TRBVH_CUDA=ON but no CUDA compiler was found")
  else()
    message(STATUS "trbvh: no CUDA compiler found, building the CPU backend only")
  endif()
endif()
if(TRBVH_CUDA_ENABLED)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 90)
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  file(GLOB TRBVH_CUDA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/*.cu)
  add_library(trbvh_cuda STATIC ${TRBVH_CUDA_SOURCES})
  set_target_properties(trbvh_cuda PROPERTIES CUDA_STANDARD 17 CUDA_SEPARABLE_COMPILATION OFF)
  target_include_directories(trbvh_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cuda
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  target_link_libraries(trbvh_cuda PUBLIC trbvh CUDA::cudart_static)
  target_compile_options(trbvh_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-fmad=false -Xcompiler=-ffp-contract=off --expt-relaxed-constexpr>)
  target_compile_definitions(trbvh_cuda PUBLIC TRBVH_HAS_CUDA=1)
  message(STATUS "trbvh: CUDA backend enabled for architectures ${CMAKE_CUDA_ARCHITECTURES}")
endif()

if(TRBVH_PYTHON OR SKBUILD)
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB TRBVH_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/src/*.cpp)
  pybind11_add_module(_core ${TRBVH_BINDING_SOURCES})
  target_include_directories(_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  # The bindings compile the core math headers too: no fused multiply-adds there either.
  target_compile_options(_core PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
  target_link_libraries(_core PRIVATE trbvh)
  if(TRBVH_CUDA_ENABLED)
    target_link_libraries(_core PRIVATE trbvh_cuda)
    target_compile_definitions(_core PRIVATE TRBVH_CUDA_ARCHITECTURES="${CMAKE_CUDA_ARCHITECTURES}"
                                             TRBVH_CUDA_COMPILER_VERSION="${CMAKE_CUDA_COMPILER_VERSION}")
  endif()
  target_compile_definitions(_core PRIVATE TRBVH_VERSION="${PROJECT_VERSION}"
                                           TRBVH_CXX_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
  install(TARGETS _core DESTINATION trbvh)
endif()

# The C++ library for other projects: `cmake --install` puts the headers, libtrbvh and a CMake package in
# place, so that `find_package(trbvh CONFIG)` gives the target trbvh::trbvh. (The Python wheel carries only
# the extension module.)
if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS trbvh EXPORT trbvhTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY cpp/include/trbvh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT trbvhTargets NAMESPACE trbvh:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trbvh)
  configure_package_config_file(cmake/trbvhConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/trbvhConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trbvh)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/trbvhConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/trbvhConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/trbvhConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trbvh)
endif()
