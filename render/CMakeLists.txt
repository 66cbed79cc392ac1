# crownprep_render: OpenGL 3.3 core drawing (libepoxy, also its EGL for headless contexts);
# no GLFW, no ImGui. The GLSL in shaders/ is embedded at build time (cmake/EmbedShaders.cmake).
file(GLOB_RECURSE CROWNPREP_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(crownprep_render STATIC ${CROWNPREP_RENDER_SOURCES})
add_library(crownprep::render ALIAS crownprep_render)
target_include_directories(crownprep_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crownprep_render PUBLIC crownprep_geometry glm::glm PkgConfig::EPOXY)
crownprep_set_warnings(crownprep_render)

include(EmbedShaders)
file(GLOB CROWNPREP_SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert
    ${PROJECT_SOURCE_DIR}/shaders/*.frag)
crownprep_embed_shaders(crownprep_render FILES ${CROWNPREP_SHADER_FILES})
