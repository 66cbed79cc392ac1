#version 330 core
// The slice image is already windowed to sRGB on the CPU; air is made see-through so the plane
// does not hide the teeth behind it.
in vec2 v_uv;
uniform sampler2D u_image;
uniform float u_opacity;
out vec4 frag_color;
void main() {
    vec4 c = texture(u_image, v_uv);
    float lum = max(c.r, max(c.g, c.b));
    float alpha = u_opacity * mix(0.35, 1.0, smoothstep(0.02, 0.25, lum));
    frag_color = vec4(c.rgb, alpha);
}
