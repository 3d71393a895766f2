# Compiler warnings shared by every target the project builds (not exported).
add_library(safeform_warnings INTERFACE)
target_compile_options(safeform_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion $<$<BOOL:${SAFEFORM_WARNINGS_AS_ERRORS}>:-Werror>)

# The umbrella target safeform::safeform links every module.
add_library(safeform_safeform INTERFACE)
add_library(safeform::safeform ALIAS safeform_safeform)
set_target_properties(safeform_safeform PROPERTIES EXPORT_NAME safeform)
install(TARGETS safeform_safeform EXPORT safeformTargets)

# safeform_add_module(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Defines library target safeform_<NAME> (alias safeform::<NAME>), installs and exports it,
# and adds it to the umbrella. Layering between modules is checked by scripts/check-layering.
function(safeform_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target safeform_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(safeform::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
    $<BUILD_INTERFACE:safeform_warnings>)
  target_link_libraries(safeform_safeform INTERFACE ${target})
  install(TARGETS ${target} EXPORT safeformTargets)
endfunction()
