# Unit and image tests (GoogleTest), and command-line tests that run the phongrt executable.
include(GoogleTest)

add_executable(phongrt_tests
  test_camera.cpp
  test_checkpoint.cpp
  test_compare.cpp
  test_default_scene.cpp
  test_fuzz_regressions.cpp
  test_image_io.cpp
  test_legend.cpp
  test_light.cpp
  test_material.cpp
  test_lights_aov.cpp
  test_png_read.cpp
  test_reflection.cpp
  test_raster.cpp
  test_render.cpp
  test_sampling.cpp
  test_scene_gltf.cpp
  test_scene_file.cpp
  test_scene_load.cpp
  test_scene_obj.cpp
  test_shading.cpp
  test_shapes.cpp
  test_solar.cpp
  test_study.cpp
  test_surface.cpp
  test_timezone.cpp
)
target_include_directories(phongrt_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# OpenImageIO: test_legend measures the legend's text with OpenImageIO's own text_size.
target_link_libraries(phongrt_tests PRIVATE phongrt_lib phongrt_warnings GTest::gtest_main nlohmann_json::nlohmann_json
                                            PkgConfig::OpenImageIO PNG::PNG)
target_compile_definitions(phongrt_tests PRIVATE
  PHONGRT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PHONGRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PHONGRT_SHARED_SCENES="${PROJECT_SOURCE_DIR}/../shared/scenes")
gtest_discover_tests(phongrt_tests DISCOVERY_TIMEOUT 60)

# Command-line behaviour, checked by a shell script that runs the real executable.
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:phongrt>)
add_test(NAME example_render_file COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/example_test.sh
                                          $<TARGET_FILE:phongrt_example_render_file> $<TARGET_FILE:phongrt>)

# The AVX-512 kernels against the baseline ones, byte for byte (skipped on CPUs without AVX-512).
add_test(NAME isa_kernels COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/isa_test.sh $<TARGET_FILE:phongrt>)
set_tests_properties(isa_kernels PROPERTIES SKIP_RETURN_CODE 77)

# The render loop's software prefetches survive compilation (skipped without objdump).
add_test(NAME prefetch_instructions COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/prefetch_test.sh $<TARGET_FILE:phongrt>)
set_tests_properties(prefetch_instructions PROPERTIES SKIP_RETURN_CODE 77)
