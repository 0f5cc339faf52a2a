# Finds every third-party package phongrt builds with (all of them Debian packages).
find_package(embree 3.13 REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(glm REQUIRED CONFIG)
find_package(TinyGLTF REQUIRED CONFIG)
find_package(tinyobjloader REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(PNG 1.6 REQUIRED)  # libpng decodes PNG textures (src/png_read.cpp)

# Debian 12's OpenImageIOConfig.cmake names a missing /usr/include/opencv4 and uninstalled tool binaries,
# so it fails at generate time; its pkg-config file is correct. OpenEXR's config drags in a broken PyImath
# target, so it comes through pkg-config as well.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO>=2.4)
pkg_check_modules(OpenEXR REQUIRED IMPORTED_TARGET OpenEXR>=3)

if(PHONGRT_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
endif()
if(PHONGRT_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
endif()
