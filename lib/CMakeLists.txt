# One static library for all of lib/. Modules are folders; heavy dependencies are linked here
# but included only by the module that needs them (OIIO/OCIO in io/, CGAL in fit/, Embree in
# reference/). optics/ uses GLM and the standard library only.
file(GLOB LENSMAP_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
add_library(lensmap_lib STATIC ${LENSMAP_LIB_SOURCES})
set_target_properties(lensmap_lib PROPERTIES OUTPUT_NAME lensmap)
target_include_directories(lensmap_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lensmap_lib PUBLIC LENSMAP_VERSION="${PROJECT_VERSION}"
  LENSMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(lensmap_lib PUBLIC glm::glm TBB::tbb Threads::Threads
  PRIVATE PkgConfig::OIIO PkgConfig::OCIO nlohmann_json::nlohmann_json)

# CGAL (header-only) and Eigen for fit/: curvature by jet fitting, mesh repairs. Only
# lib/fit/*.cpp include them; no header does.
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(lensmap_lib PRIVATE CGAL::CGAL Eigen3::Eigen)
target_compile_definitions(lensmap_lib PRIVATE CGAL_EIGEN3_ENABLED)

# Embree 3 for reference/: the exact ray-traced reference. Only lib/reference/raytrace.cpp
# includes it; no header does.
find_package(embree 3 REQUIRED)
target_link_libraries(lensmap_lib PRIVATE embree)
