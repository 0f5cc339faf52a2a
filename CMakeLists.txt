cmake_minimum_required(VERSION 3.25)
project(phongrt VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Phong and Blinn-Phong ray tracer on Embree")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PHONGRT_BUILD_TESTS "Build the test suite" ON)
option(PHONGRT_BUILD_BENCH "Build the benchmark programs" ON)
option(PHONGRT_WERROR "Treat warnings as errors" OFF)
option(PHONGRT_FUZZ "Build the libFuzzer targets (clang)" OFF)
set(PHONGRT_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")

include(cmake/Dependencies.cmake)

# Warnings and sanitizer flags, shared by every target of the project.
add_library(phongrt_warnings INTERFACE)
target_compile_options(phongrt_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${PHONGRT_WERROR}>:-Werror>)
if(PHONGRT_SANITIZE)
  target_compile_options(phongrt_warnings INTERFACE -fsanitize=${PHONGRT_SANITIZE} -fno-omit-frame-pointer
                                                    -fno-sanitize-recover=all)
  target_link_options(phongrt_warnings INTERFACE -fsanitize=${PHONGRT_SANITIZE})
endif()
if(PHONGRT_FUZZ)
  # Coverage instrumentation for every project file; the fuzz targets link libFuzzer's driver.
  target_compile_options(phongrt_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

# The renderer library: one header per module in include/phongrt/, one source in src/.
add_library(phongrt_lib STATIC
  src/accel.cpp
  src/camera.cpp
  src/checkpoint.cpp
  src/colormap.cpp
  src/compare.cpp
  src/default_scene.cpp
  src/error.cpp
  src/film.cpp
  src/image_io.cpp
  src/isa.cpp
  src/legend.cpp
  src/light.cpp
  src/material.cpp
  src/png_read.cpp
  src/profile.cpp
  src/raster.cpp
  src/reflection.cpp
  src/render.cpp
  src/sampling.cpp
  src/scene.cpp
  src/scene_file.cpp
  src/scene_gltf.cpp
  src/scene_load.cpp
  src/scene_obj.cpp
  src/shading.cpp
  src/shapes.cpp
  src/solar.cpp
  src/study.cpp
  src/surface.cpp
  src/texture_io.cpp
  src/timezone.cpp
  src/version.cpp
)
add_library(phongrt::phongrt ALIAS phongrt_lib)
set_target_properties(phongrt_lib PROPERTIES OUTPUT_NAME phongrt)
target_include_directories(phongrt_lib PUBLIC include)
target_compile_definitions(phongrt_lib PRIVATE PHONGRT_VERSION="${PROJECT_VERSION}" PHONGRT_SIMD_LANE_LOOPS)
# The shading lane loops (reflect_light_lanes) vectorise: the library never reads errno nor traps on float
# exceptions, so sqrt needs no errno path and selects may compute both arms; `omp simd` marks the loops
# (no OpenMP runtime). None of these changes a result. No FMA contraction: the reflection model is also
# compiled for AVX2 and AVX-512 (reflection.cpp), and every clone and lane count must give the same bits.
# (clang with sanitizers cannot vectorise them and would warn that the hint failed.)
target_compile_options(phongrt_lib PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off -fopenmp-simd
                                           $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>)
target_link_libraries(phongrt_lib
  PUBLIC glm::glm
  PRIVATE phongrt_warnings embree TBB::tbb PkgConfig::OpenImageIO PkgConfig::OpenEXR
          TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json fmt::fmt PNG::PNG)

# The command-line program: argument parsing only.
add_executable(phongrt
  src/cli/cli_util.cpp
  src/cli/compare_command.cpp
  src/cli/info_command.cpp
  src/cli/interrupt.cpp
  src/cli/main.cpp
  src/cli/progress.cpp
  src/cli/render_command.cpp
  src/cli/scene_args.cpp
  src/cli/study_command.cpp
)
target_link_libraries(phongrt PRIVATE phongrt_lib phongrt_warnings CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# The library example the README shows.
add_executable(phongrt_example_render_file examples/render_file.cpp)
target_link_libraries(phongrt_example_render_file PRIVATE phongrt_lib phongrt_warnings)

if(PHONGRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PHONGRT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PHONGRT_FUZZ)
  add_subdirectory(fuzz)
endif()
