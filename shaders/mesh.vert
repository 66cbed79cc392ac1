#version 330 core
// Mesh vertex stage: world → view space for lighting, clip distance for the section plane.
layout(location = 0) in vec3 a_position;   // mm, world
layout(location = 1) in vec3 a_normal;     // unit, world
layout(location = 2) in float a_field;     // per-vertex scalar (0 when the mesh has none)

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_projection;
uniform vec4 u_clip_plane;                 // xyz normal, w offset: keeps dot(n, p) <= w

out vec3 v_view_position;
out vec3 v_view_normal;
out float v_field;

void main() {
    vec4 world = u_model * vec4(a_position, 1.0);
    vec4 view = u_view * world;
    v_view_position = view.xyz;
    v_field = a_field;
    v_view_normal = mat3(u_view) * mat3(u_model) * a_normal;
    gl_ClipDistance[0] = u_clip_plane.w - dot(u_clip_plane.xyz, world.xyz);
    gl_Position = u_projection * view;
}
