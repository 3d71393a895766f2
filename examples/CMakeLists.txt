# Builds the examples against an installed safeform (see scripts/check-install):
#   cmake -S examples -B build/examples -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.25)
project(safeform_examples LANGUAGES CXX)

find_package(safeform 0.1 REQUIRED)

add_executable(01_safety_filter 01_safety_filter.cpp)
target_link_libraries(01_safety_filter PRIVATE safeform::safeform)
