cmake_minimum_required(VERSION 3.25)
project(RoboForgeBench VERSION 0.1.0 LANGUAGES C CXX)

# --- Options ---------------------------------------------------------------------------------
option(RFB_WERROR "Treat warnings as errors (CI)" OFF)
option(RFB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RFB_BUILD_BENCH "Build the Google Benchmark binaries in bench/micro" ON)
option(RFB_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(RFB_WITH_MUJOCO "Build the MuJoCo backend and parity checks (libmujoco)" ON)
option(RFB_WITH_TORCH "Build the learned parts: evaluator, policies, trackers (libtorch)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings for the project's own targets only (not for third-party headers).
add_library(rfb_warnings INTERFACE)
target_compile_options(rfb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(RFB_WERROR)
  target_compile_options(rfb_warnings INTERFACE -Werror)
endif()

# --- Dependencies (Debian packages; see README) ----------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tinyxml2 REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
if(RFB_WITH_MUJOCO)
  find_package(mujoco REQUIRED)
endif()
if(RFB_WITH_TORCH)
  # libtorch headers are slow to compile: only .cpp files of the torch libraries include them.
  find_package(Torch REQUIRED)
endif()

# Everything includes from the repository root: #include "sim/model/robot_model.h".
include_directories(${PROJECT_SOURCE_DIR})

# A project library from the .cpp files of the given folders.
function(rfb_library name)
  cmake_parse_arguments(ARG "" "" "DIRS;DEPS" ${ARGN})
  set(sources)
  foreach(dir IN LISTS ARG_DIRS)
    file(GLOB dir_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
    list(APPEND sources ${dir_sources})
  endforeach()
  if(sources)
    add_library(${name} STATIC ${sources})
    target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE rfb_warnings)
  else()  # a folder whose code is still to come: keep the target name valid for dependents
    add_library(${name} INTERFACE)
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
  endif()
endfunction()

add_subdirectory(sim)
add_subdirectory(methods)
add_subdirectory(bench)

if(RFB_BUILD_TESTS OR RFB_BUILD_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
