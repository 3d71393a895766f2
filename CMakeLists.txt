cmake_minimum_required(VERSION 3.25)
project(safeform VERSION 0.1.0 DESCRIPTION "Safe multi-robot formation control" LANGUAGES CXX)

include(GNUInstallDirs)

option(SAFEFORM_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(SAFEFORM_BUILD_BENCHMARKS "Build the Google Benchmark binaries (needs ALGLIB)" OFF)
option(SAFEFORM_BUILD_APPS "Build the safeform command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(SAFEFORM_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; the fuzz preset)" OFF)
option(SAFEFORM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(SAFEFORM_BUILD_PYTHON "Build the safeform Python package (pybind11; python/)" OFF)

if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(fmt REQUIRED)

include(cmake/SafeformModule.cmake)

# Debian's interpreter, where python3-numpy, python3-matplotlib and python3-pytest are installed
# (not one that a version manager puts first on PATH): the Python package is built for it, and
# `safeform plot` and `safeform replay` run it. -DPython_EXECUTABLE=... picks another.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()

add_subdirectory(src)

if(SAFEFORM_BUILD_APPS)
  add_subdirectory(apps/safeform)
endif()

if(SAFEFORM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SAFEFORM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(SAFEFORM_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  add_subdirectory(python)
endif()

if(SAFEFORM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(CMakePackageConfigHelpers)
set(SAFEFORM_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/safeform")
install(DIRECTORY include/safeform TYPE INCLUDE)
install(EXPORT safeformTargets NAMESPACE safeform:: DESTINATION "${SAFEFORM_CMAKE_DIR}")
configure_package_config_file(cmake/safeformConfig.cmake.in
  "${PROJECT_BINARY_DIR}/safeformConfig.cmake" INSTALL_DESTINATION "${SAFEFORM_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/safeformConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/safeformConfig.cmake"
  "${PROJECT_BINARY_DIR}/safeformConfigVersion.cmake" DESTINATION "${SAFEFORM_CMAKE_DIR}")
