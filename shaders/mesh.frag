#version 330 core
// Mesh shading for chairside viewing: a soft studio rig fixed to the camera (warm key light from
// the upper left, cool fill from the right, a back light for the silhouette), a hemispherical
// ambient, normalised Blinn-Phong with Schlick Fresnel, a subtle rim, ACES tone mapping and sRGB
// output. Back faces are what a section shows of the inside: with the clip plane on they are
// shaded flat with the plane's normal and a cap colour, so a cut looks solid.
in vec3 v_view_position;
in vec3 v_view_normal;
in float v_field;

uniform vec3 u_albedo;          // linear RGB
uniform float u_opacity;
uniform float u_gloss;          // 0 matte .. 1 polished
uniform float u_specular;       // specular strength (enamel ~0.5, gum ~0.25)
uniform float u_rim;            // rim light strength
uniform float u_exposure;
uniform int u_clip_enabled;
uniform vec3 u_clip_view_normal;  // the section plane's normal, view space
uniform vec3 u_cap_albedo;        // linear RGB for the cut face
uniform int u_field_style;        // 0 none, 1 deviation (mm), 2 bands (0..1), 3 thickness (mm)
uniform float u_field_range;      // deviation: |value| that saturates
uniform float u_field_tolerance;  // deviation: |value| shown green
uniform float u_field_bands;      // bands: number of layers

out vec4 frag_color;

vec3 aces(vec3 x) {  // Narkowicz 2015 fit of the ACES filmic curve
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 to_srgb(vec3 c) {
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

// Signed deviation: blue (inside, -range) .. cyan .. green (|d| <= tolerance) .. yellow .. red
// (outside, +range). Kept in step with render/colormap.h, which draws the legend.
vec3 deviation_color(float d) {
    float a = abs(d);
    if (a <= u_field_tolerance) return vec3(0.30, 0.74, 0.42);
    float t = clamp((a - u_field_tolerance) / max(u_field_range - u_field_tolerance, 1e-6), 0.0, 1.0);
    vec3 near_c = d > 0.0 ? vec3(0.95, 0.84, 0.30) : vec3(0.30, 0.80, 0.92);
    vec3 far_c = d > 0.0 ? vec3(0.86, 0.22, 0.20) : vec3(0.16, 0.30, 0.86);
    return mix(near_c, far_c, t);
}

// Geodesic layers: a warm-to-cool ramp from the origin, alternate layers lighter, with a thin
// dark line on each layer boundary (screen-space width, so it stays crisp at any zoom).
vec3 band_color(float t) {
    t = clamp(t, 0.0, 1.0);
    vec3 ramp = mix(mix(vec3(0.98, 0.80, 0.45), vec3(0.55, 0.78, 0.62), smoothstep(0.0, 0.5, t)),
                    vec3(0.33, 0.50, 0.82), smoothstep(0.5, 1.0, t));
    float x = t * u_field_bands;
    float layer = floor(min(x, u_field_bands - 0.001));
    ramp *= mod(layer, 2.0) < 0.5 ? 1.0 : 0.82;
    float edge = abs(fract(x + 0.5) - 0.5) / max(fwidth(x), 1e-6);
    return mix(vec3(0.12, 0.13, 0.16), ramp, smoothstep(0.6, 1.6, edge));
}

// Thickness (reduction, dentine): red below the tolerance (too thin), then yellow .. green .. blue
// up to the range. Same stops as render/colormap.h thickness_color().
vec3 thickness_color(float t) {
    if (t < u_field_tolerance) return vec3(0.86, 0.22, 0.20);
    float f = clamp((t - u_field_tolerance) / max(u_field_range - u_field_tolerance, 1e-6), 0.0, 1.0);
    return f < 0.5 ? mix(vec3(0.95, 0.84, 0.30), vec3(0.30, 0.74, 0.42), 2.0 * f)
                   : mix(vec3(0.30, 0.74, 0.42), vec3(0.20, 0.45, 0.85), 2.0 * f - 1.0);
}

vec3 srgb_to_linear(vec3 c) { return pow(c, vec3(2.2)); }

vec3 light(vec3 n, vec3 v, vec3 l, vec3 radiance, vec3 albedo, float wrap, float shininess,
           float spec_strength) {
    float ndl = dot(n, l);
    float diffuse = max((ndl + wrap) / (1.0 + wrap), 0.0);
    vec3 h = normalize(l + v);
    float ndh = max(dot(n, h), 0.0);
    float fresnel = 0.04 + 0.96 * pow(1.0 - max(dot(h, v), 0.0), 5.0);
    float norm = (shininess + 8.0) / 25.1327;  // (s + 8) / (8 pi)
    float spec = spec_strength * norm * pow(ndh, shininess) * fresnel * step(0.0, ndl);
    return radiance * (albedo * diffuse + vec3(spec) * max(ndl, 0.0));
}

void main() {
    vec3 v = normalize(-v_view_position);
    vec3 n = normalize(v_view_normal);
    vec3 albedo = u_albedo;
    if (u_field_style != 0 && v_field < 1e29) {
        albedo = srgb_to_linear(u_field_style == 1   ? deviation_color(v_field)
                                : u_field_style == 3 ? thickness_color(v_field)
                                                     : band_color(v_field));
    }
    float spec_strength = u_specular;
    bool cap = false;
    if (!gl_FrontFacing) {
        if (u_clip_enabled != 0) {
            // Inside of a cut solid: shade as the flat section face.
            n = -normalize(u_clip_view_normal);
            if (dot(n, v) < 0.0) n = -n;
            albedo = u_cap_albedo;
            spec_strength = 0.05;
            cap = true;
        } else {
            n = -n;  // open scans seen from below
            albedo *= 0.72;
        }
    }
    float shininess = mix(8.0, 160.0, u_gloss);

    vec3 color = vec3(0.0);
    // Key: warm, upper left, in front.
    color += light(n, v, normalize(vec3(-0.55, 0.70, 0.45)), vec3(1.00, 0.95, 0.88) * 2.2, albedo,
                   0.0, shininess, spec_strength);
    // Fill: cool, right, softer (wrapped diffuse, little specular).
    color += light(n, v, normalize(vec3(0.75, -0.05, 0.55)), vec3(0.70, 0.78, 0.95) * 0.40, albedo,
                   0.35, shininess * 0.5, spec_strength * 0.3);
    // Back light: outlines the silhouette against the background.
    color += light(n, v, normalize(vec3(0.1, 0.55, -0.85)), vec3(0.9, 0.93, 1.0) * 0.6, albedo,
                   0.2, shininess, spec_strength);
    // Hemispherical ambient: sky above, a warm bounce from below (screen up = view +y).
    float up = 0.5 + 0.5 * n.y;
    color += albedo * mix(vec3(0.10, 0.09, 0.085), vec3(0.28, 0.30, 0.35), up);
    // Rim: a soft Fresnel glow at grazing angles.
    if (!cap) {
        float rim = pow(1.0 - max(dot(n, v), 0.0), 3.0);
        color += u_rim * rim * vec3(0.55, 0.62, 0.75);
    }

    color = aces(color * u_exposure);
    frag_color = vec4(to_srgb(color), u_opacity);
}
