#version 330 core
// Textured plane in the scene (a CBCT slice).
layout(location = 0) in vec3 a_position;  // mm, world
layout(location = 1) in vec2 a_uv;
uniform mat4 u_view_projection;
out vec2 v_uv;
void main() {
    v_uv = a_uv;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
