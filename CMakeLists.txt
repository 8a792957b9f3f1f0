cmake_minimum_required(VERSION 3.18)
project(rockshed_dem LANGUAGES CXX)

# The stock Debian LIGGGHTS 3.8 library (packages liggghts, libliggghts-dev),
# built with Open MPI. LIGGGHTS itself is never built here.
find_package(MPI REQUIRED COMPONENTS CXX)
find_path(LIGGGHTS_INCLUDE_DIR lammps.h PATH_SUFFIXES liggghts
  DOC "directory holding LIGGGHTS' headers (libliggghts-dev: /usr/include/liggghts)")
find_library(LIGGGHTS_LIBRARY NAMES liggghts
  DOC "the LIGGGHTS shared library (libliggghts-dev)")
find_program(LIGGGHTS_STOCK_EXECUTABLE liggghts DOC "the stock liggghts executable, for comparison tests")
if(NOT LIGGGHTS_INCLUDE_DIR OR NOT LIGGGHTS_LIBRARY)
  message(FATAL_ERROR "LIGGGHTS 3.8 not found: install it with "
    "'apt-get install liggghts libliggghts-dev' (see README.md)")
endif()

set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

add_library(rockshed_styles STATIC
  plugin/compute_drop_probe.cpp
  plugin/compute_energy_budget.cpp
  plugin/fix_damping_local.cpp
  plugin/fix_damping_rigid.cpp
  plugin/fix_neigh_single.cpp
  plugin/fix_progress.cpp
  plugin/fix_rolling_work.cpp
  plugin/fix_slip_work.cpp
  plugin/fix_wall_gran_lean.cpp
  plugin/pair_gran_lean.cpp
  plugin/register_styles.cpp)
# LIGGGHTS' headers are not warning-clean; SYSTEM keeps -Wall -Wextra for our code.
target_include_directories(rockshed_styles SYSTEM PUBLIC ${LIGGGHTS_INCLUDE_DIR})
target_include_directories(rockshed_styles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plugin)
# fix_wall_gran.h (read by compute energy/budget) includes the lists of
# contact models that an upstream build generates and Debian does not ship;
# they only define model constants, which our code never uses. Empty
# stand-ins, searched after LIGGGHTS' own headers, let it compile.
set(ROCKSHED_STUB_DIR ${CMAKE_CURRENT_BINARY_DIR}/liggghts-generated-stubs)
foreach(kind surface normal tangential cohesion rolling)
  if(NOT EXISTS ${LIGGGHTS_INCLUDE_DIR}/style_${kind}_model.h)
    file(WRITE ${ROCKSHED_STUB_DIR}/style_${kind}_model.h
      "// empty stand-in for LIGGGHTS' generated list of ${kind} models (CMakeLists.txt)\n")
  endif()
endforeach()
target_include_directories(rockshed_styles SYSTEM AFTER PRIVATE ${ROCKSHED_STUB_DIR})
target_link_libraries(rockshed_styles PUBLIC ${LIGGGHTS_LIBRARY} MPI::MPI_CXX)
target_compile_options(rockshed_styles PRIVATE -Wall -Wextra)
option(ROCKSHED_TARGET_CLONES "also build an AVX2 variant of the damping loop (x86-64, GCC)" ON)
if(NOT ROCKSHED_TARGET_CLONES)
  target_compile_definitions(rockshed_styles PRIVATE DAMPING_LOCAL_NO_TARGET_CLONES)
endif()

add_executable(liggghts-pfc plugin/main.cpp)
target_link_libraries(liggghts-pfc PRIVATE rockshed_styles)
target_compile_options(liggghts-pfc PRIVATE -Wall -Wextra)

enable_testing()
add_subdirectory(tests)
