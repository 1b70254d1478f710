cmake_minimum_required(VERSION 3.25)
project(interrap VERSION 0.1.0 DESCRIPTION "INTERRAP layered agents: patterns of behaviour, planning, cooperation"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INTERRAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(INTERRAP_BUILD_BENCHMARKS "Build the Google Benchmark programs under bench/" ON)
option(INTERRAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(INTERRAP_TSAN "Build with ThreadSanitizer (clang; scripts/quickstart.sh tsan)" OFF)
option(INTERRAP_FUZZ "Build the libFuzzer harnesses under fuzz/ (clang only; instruments every library)" OFF)
set(INTERRAP_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "External data (IPC 2020 HDDL domains, movingai maps); tests that need it skip when it is absent")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(InterrapDependencies)

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports -Wrestrict inside libstdc++ for plain std::string concatenation at -O2 (GCC bug
  # 105329, fixed in 13); the warning is about the library's own code, not ours.
  add_compile_options(-Wno-restrict)
endif()
if(INTERRAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(INTERRAP_TSAN)
  # ThreadSanitizer (scripts/quickstart.sh tsan): the tests labelled `tsan` run agents and collections
  # on several threads (docs/knowledge-base.md, "Threads").
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(INTERRAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "INTERRAP_FUZZ needs clang (libFuzzer): configure a separate build directory with "
                        "-DCMAKE_CXX_COMPILER=clang++, or run 'bash scripts/quickstart.sh fuzz'")
  endif()
  # Every library gets coverage instrumentation and the sanitizers; only the harnesses link libFuzzer's
  # main (fuzz/CMakeLists.txt). Asserts stay on whatever the build type: they are what a fuzzer is for.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -UNDEBUG)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
set(INTERRAP_INSTALL_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}/interrap")
set(INTERRAP_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/interrap")

# interrap_add_layer(NAME SOURCES... DEPENDS targets...) declares one layer library: target interrap_NAME,
# alias interrap::NAME, headers next to sources, included from the repository root.
function(interrap_add_layer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  add_library(interrap_${name} ${ARG_SOURCES})
  add_library(interrap::${name} ALIAS interrap_${name})
  set_target_properties(interrap_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(interrap_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${INTERRAP_INSTALL_INCLUDEDIR}>)
  target_link_libraries(interrap_${name} PUBLIC ${ARG_DEPENDS} PRIVATE ${ARG_PRIVATE_DEPENDS})
  target_compile_features(interrap_${name} PUBLIC cxx_std_20)
  install(TARGETS interrap_${name} EXPORT interrapTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${INTERRAP_INSTALL_INCLUDEDIR}/${name}
    FILES_MATCHING PATTERN "*.h")
endfunction()

add_subdirectory(kb)
add_subdirectory(reactor)
add_subdirectory(planner)
add_subdirectory(cooperation)
add_subdirectory(domains)
add_subdirectory(cli)

include(CMakePackageConfigHelpers)
install(EXPORT interrapTargets NAMESPACE interrap:: DESTINATION ${INTERRAP_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/interrapConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/interrapConfig.cmake INSTALL_DESTINATION ${INTERRAP_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/interrapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/interrapConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/interrapConfigVersion.cmake DESTINATION ${INTERRAP_INSTALL_CMAKEDIR})

if(INTERRAP_FUZZ)
  add_subdirectory(fuzz)
endif()
if(INTERRAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(INTERRAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
