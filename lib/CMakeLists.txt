# One static library for all of lib/. Modules are folders; heavy dependencies are linked here
# but included only by the module that needs them (OpenEXR/OCIO/libpng in io/, CGAL in fit/).
# optics/ uses GLM and the standard library only. OpenImageIO and Embree are not linked at all:
# each lives in a shared module (below) that module/loader.cpp opens with dlopen on first use,
# so a process that reads and writes only EXR and never ray traces loads neither.
file(GLOB LENSMAP_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
# The modules' own sources.
set(LENSMAP_OIIO_MODULE_SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/io/oiio_module.cpp)
set(LENSMAP_EMBREE_MODULE_SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/reference/embree_module.cpp)
list(REMOVE_ITEM LENSMAP_LIB_SOURCES ${LENSMAP_OIIO_MODULE_SOURCE}
     ${LENSMAP_EMBREE_MODULE_SOURCE})
file(GLOB LENSMAP_FIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fit/*.cpp)
list(REMOVE_ITEM LENSMAP_LIB_SOURCES ${LENSMAP_FIT_SOURCES})
file(GLOB LENSMAP_GLTF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gltf/*.cpp)
list(REMOVE_ITEM LENSMAP_LIB_SOURCES ${LENSMAP_GLTF_SOURCES})

# CGAL (header-only) and Eigen for fit/: curvature by jet fitting, mesh repairs. Only
# lib/fit/*.cpp include them; no header does. They are compiled apart, as an object library,
# because CGAL's usage requirements (-frounding-math among them) must not reach the optics,
# the renderer or the rest.
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(lensmap_fit OBJECT ${LENSMAP_FIT_SOURCES})
target_include_directories(lensmap_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lensmap_fit PUBLIC LENSMAP_VERSION="${PROJECT_VERSION}"
  PRIVATE CGAL_EIGEN3_ENABLED)
target_link_libraries(lensmap_fit PUBLIC glm::glm TBB::tbb
  PRIVATE CGAL::CGAL Eigen3::Eigen nlohmann_json::nlohmann_json)

# The per-sample batch loops (the environment lookups' texel coordinates, the row's lens
# directions) vectorise only when their conditions may become selects: nothing here reads
# floating-point exception flags, and the values are the same (tests/render/batch_paths_test.cpp,
# tests/optics/optics_test.cpp).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/envmap/sample.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/optics/batch.cpp
                            PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
add_library(lensmap_lib STATIC ${LENSMAP_LIB_SOURCES} $<TARGET_OBJECTS:lensmap_fit>)
set_target_properties(lensmap_lib PROPERTIES OUTPUT_NAME lensmap)
target_include_directories(lensmap_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lensmap_lib PUBLIC LENSMAP_VERSION="${PROJECT_VERSION}")
# The bundled data's folder (the OCIO config's fallback) reaches the file that reads it alone.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/image.cpp PROPERTIES
  COMPILE_DEFINITIONS LENSMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(lensmap_lib PUBLIC glm::glm TBB::tbb Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE OpenEXR::OpenEXR PkgConfig::OCIO PkgConfig::PNG nlohmann_json::nlohmann_json)
# Where the modules are built, the loader's last place to look (for tests and benchmarks).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/module/loader.cpp PROPERTIES
  COMPILE_DEFINITIONS LENSMAP_MODULE_BUILD_DIR="${PROJECT_BINARY_DIR}")

# The modules (module/loader.h): self-contained shared libraries beside the lensmap executable,
# each built from its own source alone (none links lensmap_lib, so none holds a second copy of
# its state), exporting one extern "C" entry point; every undefined symbol is an error.
function(lensmap_module target source)
  add_library(${target} MODULE ${source})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE glm::glm)
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  set_target_properties(${target} PROPERTIES CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(lensmap_lib ${target})
endfunction()
# OpenImageIO (io/oiio_module.cpp): every image format other than EXR.
lensmap_module(lensmap_oiio ${LENSMAP_OIIO_MODULE_SOURCE})
target_link_libraries(lensmap_oiio PRIVATE PkgConfig::OIIO)
# Embree 3 (reference/embree_module.cpp): the exact ray-traced reference's triangle scene. Only
# that file includes Embree; no header does.
find_package(embree 3 REQUIRED)
lensmap_module(lensmap_embree ${LENSMAP_EMBREE_MODULE_SOURCE})
target_link_libraries(lensmap_embree PRIVATE embree TBB::tbb)

# tinygltf (header-only: TINYGLTF_IMPLEMENTATION in lib/gltf/gltf.cpp alone, configured alike
# in every gltf/ file that includes it: no file system access of its own, no stb image loader or
# writer, images go through io/), Draco and meshoptimizer for gltf/. Only lib/gltf/*.cpp
# include them; no header does.
add_library(lensmap_gltf OBJECT ${LENSMAP_GLTF_SOURCES})
target_include_directories(lensmap_gltf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lensmap_gltf PUBLIC LENSMAP_VERSION="${PROJECT_VERSION}"
  PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE
  TINYGLTF_NO_FS)
target_link_libraries(lensmap_gltf PUBLIC glm::glm TBB::tbb
  PRIVATE draco::draco meshoptimizer::meshoptimizer nlohmann_json::nlohmann_json)
target_sources(lensmap_lib PRIVATE $<TARGET_OBJECTS:lensmap_gltf>)
target_link_libraries(lensmap_lib PRIVATE draco::draco meshoptimizer::meshoptimizer)
