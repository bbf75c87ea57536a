# qdstar: Godunov SPH collision simulations as a service.
cmake_minimum_required(VERSION 3.25)
project(qdstar VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QDSTAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QDSTAR_BUILD_SERVER "Build qdstard (needs protobuf, gRPC, HDF5)" ON)
option(QDSTAR_BUILD_CLIENT "Build the qdstar CLI (needs protobuf, gRPC)" ON)
option(QDSTAR_BUILD_TESTS "Build the tests" ON)
option(QDSTAR_BUILD_BENCH "Build the benchmarks in tests/bench" ON)

include(cmake/options.cmake)

find_package(OpenMP REQUIRED COMPONENTS CXX)

add_subdirectory(common)
add_subdirectory(engine)
if(QDSTAR_BUILD_SERVER)
  foreach(dir proto server client)
    if(dir STREQUAL "client" AND NOT QDSTAR_BUILD_CLIENT)
      continue()
    endif()
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()

if(PROJECT_IS_TOP_LEVEL AND QDSTAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
