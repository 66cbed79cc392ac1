#version 330 core
// The volume's box, drawn by its back faces; the fragment stage marches the ray through it.
layout(location = 0) in vec3 a_position;  // unit cube corner, texture coordinates
uniform mat4 u_view_projection;
uniform mat4 u_texture_to_world;
out vec3 v_tex;
void main() {
    v_tex = a_position;
    gl_Position = u_view_projection * u_texture_to_world * vec4(a_position, 1.0);
}
