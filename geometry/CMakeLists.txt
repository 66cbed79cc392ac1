# crownprep_geometry: every algorithm, headless. Eigen, OpenMesh, tinygltf, GDCM, nlohmann-json, zlib, CHOLMOD only.
file(GLOB_RECURSE CROWNPREP_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(crownprep_geometry STATIC ${CROWNPREP_GEOMETRY_SOURCES})
add_library(crownprep::geometry ALIAS crownprep_geometry)
target_include_directories(crownprep_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(crownprep_geometry PUBLIC cxx_std_20)
target_compile_definitions(crownprep_geometry PUBLIC _USE_MATH_DEFINES)
target_link_libraries(crownprep_geometry
    PUBLIC Eigen3::Eigen OpenMeshCore OpenMeshTools Threads::Threads
    PRIVATE TinyGLTF::TinyGLTF PkgConfig::STB nlohmann_json::nlohmann_json gdcmMSFF gdcmDSED gdcmCommon ZLIB::ZLIB)
crownprep_set_warnings(crownprep_geometry)

# Boost.Math (header-only) for the F and t distributions of the study's statistics (geometry/stats).
find_package(Boost 1.74 REQUIRED)
target_link_libraries(crownprep_geometry PRIVATE Boost::headers)

# Sparse Cholesky for the Laplacian systems: CHOLMOD's supernodal factorisation (SuiteSparse,
# BLAS underneath) is several times faster than a simplicial one on mesh-sized normal equations.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
target_include_directories(crownprep_geometry SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(crownprep_geometry PUBLIC ${CHOLMOD_LIBRARY})
