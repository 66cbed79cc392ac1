#version 330 core
// Calm vertical gradient (sRGB colours interpolated in linear light) with a faint vignette and
// ordered dithering against banding.
in vec2 v_uv;
uniform vec3 u_top;     // sRGB
uniform vec3 u_bottom;  // sRGB
out vec4 frag_color;

vec3 to_linear(vec3 c) { return pow(c, vec3(2.2)); }
vec3 to_srgb(vec3 c) { return pow(c, vec3(1.0 / 2.2)); }

void main() {
    float t = smoothstep(0.0, 1.0, v_uv.y);
    vec3 c = mix(to_linear(u_bottom), to_linear(u_top), t);
    vec2 d = v_uv - vec2(0.5, 0.55);
    c *= 1.0 - 0.18 * dot(d, d);
    vec3 s = to_srgb(c);
    float dither = fract(52.9829189 * fract(dot(gl_FragCoord.xy, vec2(0.06711056, 0.00583715))));
    frag_color = vec4(s + (dither - 0.5) / 255.0, 1.0);
}
