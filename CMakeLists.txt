cmake_minimum_required(VERSION 3.25)
project(lensmap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LENSMAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LENSMAP_BUILD_TESTS "Build the tests" ON)
option(LENSMAP_BUILD_BENCHMARKS "Build the benchmarks (never run by the tests)" ON)
option(LENSMAP_WERROR "Treat compiler warnings as errors (scripts/bootstrap.sh turns it on)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(LENSMAP_WERROR)
  add_compile_options(-Werror)
endif()
# Math functions never report through errno here (results are checked), so sqrt can stay inline.
add_compile_options(-fno-math-errno)
# No fused multiply-adds formed from separate products and sums: a function cloned for a wider
# instruction set (target_clones) then rounds as its default clone does, so every machine renders
# the same bits. (The default x86-64 target has no FMA: this changes nothing there.)
add_compile_options(-ffp-contract=off)
if(LENSMAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- Dependencies (all from Debian 12 packages) --------------------------------------------
find_package(glm REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(Threads REQUIRED)
# glTF (lib/gltf): tinygltf is header-only (compiled in lib/gltf/gltf.cpp); Draco and
# meshoptimizer decompress its meshes.
find_package(draco REQUIRED CONFIG)
find_package(meshoptimizer REQUIRED CONFIG)
# OpenEXR (lib/io/exr.cpp) reads and writes EXR without OpenImageIO.
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
# OpenImageIO's CMake config names /usr/include/opencv4 and fails without OpenCV: use pkg-config.
# It is linked by the module liblensmap_oiio.so alone (lib/CMakeLists.txt) and by the tests.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
# libpng (lib/io/png.cpp) reads and writes PNG without OpenImageIO.
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)

add_subdirectory(lib)
add_subdirectory(cmd)

# An installed tree: bin/lensmap, its modules in lib/lensmap (module/loader.h looks in
# <bin>/../lib/lensmap), the OCIO config in share/lensmap (io::FindOcioConfig looks in
# <bin>/../share/lensmap).
install(TARGETS lensmap RUNTIME DESTINATION bin)
install(TARGETS lensmap_oiio lensmap_embree LIBRARY DESTINATION lib/lensmap)
install(DIRECTORY data/ocio DESTINATION share/lensmap)

if(LENSMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
if(LENSMAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED CONFIG)
  add_subdirectory(bench)
endif()
