# crownprep_render: OpenGL 3.3 core drawing (libepoxy); no GLFW, no ImGui.
file(GLOB_RECURSE CROWNPREP_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(crownprep_render STATIC ${CROWNPREP_RENDER_SOURCES})
add_library(crownprep::render ALIAS crownprep_render)
target_include_directories(crownprep_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crownprep_render PUBLIC crownprep_geometry glm::glm PkgConfig::EPOXY)
crownprep_set_warnings(crownprep_render)
