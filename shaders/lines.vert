#version 330 core
// Polylines (margins, axes): drawn slightly towards the eye so they sit on the surface.
layout(location = 0) in vec3 a_position;
uniform mat4 u_view_projection;
uniform vec4 u_clip_plane;
void main() {
    gl_ClipDistance[0] = u_clip_plane.w - dot(u_clip_plane.xyz, a_position);
    vec4 p = u_view_projection * vec4(a_position, 1.0);
    p.z -= 2e-4 * p.w;
    gl_Position = p;
}
