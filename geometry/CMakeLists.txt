# crownprep_geometry: every algorithm, headless. Eigen, OpenMesh, tinygltf, GDCM, nlohmann-json, zlib only.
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
