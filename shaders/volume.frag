#version 330 core
// Front-to-back ray marching of a CT volume in texture space with a HU transfer function and
// gradient (Blinn-Phong) shading, so enamel, dentin and bone read as solid, lit structures.
in vec3 v_tex;                 // back-face point of the box, texture coordinates
uniform sampler3D u_volume;    // R16: (HU + 32768) / 65535
uniform vec3 u_eye_tex;        // camera position in texture coordinates
uniform vec3 u_light_tex;      // light direction in texture coordinates (unit)
uniform vec3 u_voxel;          // 1 / dims
uniform int u_preset;          // 0 teeth, 1 bone
uniform float u_opacity;
uniform int u_steps;
out vec4 frag_color;

float hu_at(vec3 p) { return texture(u_volume, p).r * 65535.0 - 32768.0; }

// Colour (linear) and opacity per unit step of 1/256 of the box.
vec4 transfer(float hu) {
    if (u_preset == 0) {
        float dentin = smoothstep(1450.0, 1750.0, hu);  // above cortical bone (~1400)
        float enamel = smoothstep(2000.0, 2600.0, hu);
        vec3 c = mix(vec3(0.80, 0.70, 0.55), vec3(0.97, 0.96, 0.93), enamel);
        return vec4(c, 0.55 * dentin + 0.35 * enamel);
    }
    float bone = smoothstep(250.0, 700.0, hu);
    float dense = smoothstep(1200.0, 2200.0, hu);
    vec3 c = mix(vec3(0.85, 0.72, 0.60), vec3(0.97, 0.95, 0.90), dense);
    return vec4(c, 0.25 * bone + 0.5 * dense);
}

vec3 to_srgb(vec3 c) { return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c)); }

void main() {
    vec3 exit = v_tex;
    vec3 dir = exit - u_eye_tex;
    float len = length(dir);
    dir /= len;
    // Entry: where the ray from the eye enters the unit box (or the eye itself when inside).
    vec3 inv = 1.0 / dir;
    vec3 t0 = (vec3(0.0) - u_eye_tex) * inv, t1 = (vec3(1.0) - u_eye_tex) * inv;
    vec3 tmin = min(t0, t1);
    float t_enter = max(max(max(tmin.x, tmin.y), tmin.z), 0.0);
    float t_exit = len;
    if (t_exit <= t_enter) discard;
    float step_len = 1.0 / float(u_steps);
    vec4 acc = vec4(0.0);
    for (int i = 0; i < 1024; ++i) {
        float t = t_enter + (float(i) + 0.5) * step_len;
        if (t > t_exit || acc.a > 0.97) break;
        vec3 p = u_eye_tex + t * dir;
        float hu = hu_at(p);
        vec4 s = transfer(hu);
        if (s.a <= 0.002) continue;
        vec3 g = vec3(hu_at(p + vec3(u_voxel.x, 0, 0)) - hu_at(p - vec3(u_voxel.x, 0, 0)),
                      hu_at(p + vec3(0, u_voxel.y, 0)) - hu_at(p - vec3(0, u_voxel.y, 0)),
                      hu_at(p + vec3(0, 0, u_voxel.z)) - hu_at(p - vec3(0, 0, u_voxel.z)));
        vec3 n = length(g) > 1e-3 ? -normalize(g) : -dir;
        if (dot(n, dir) > 0.0) n = -n;
        float diffuse = 0.35 + 0.65 * max(dot(n, u_light_tex), 0.0);
        float spec = pow(max(dot(n, normalize(u_light_tex - dir)), 0.0), 40.0) * 0.35;
        vec3 c = s.rgb * diffuse + vec3(spec);
        // Opacity per step, corrected for the step length (reference: 256 steps across the box).
        float a = 1.0 - pow(1.0 - clamp(s.a * u_opacity, 0.0, 1.0), 256.0 * step_len);
        acc.rgb += (1.0 - acc.a) * a * c;
        acc.a += (1.0 - acc.a) * a;
    }
    if (acc.a < 0.01) discard;
    frag_color = vec4(to_srgb(acc.rgb / max(acc.a, 1e-4)), acc.a);
}
