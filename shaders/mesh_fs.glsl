#version 330 core
// Two-light shading of a mesh with label colors, a heat map, an overlay and a wireframe.
// Lighting happens in linear space; colors come and go in sRGB.
in vec3 v_view_position;
in vec3 v_normal;
in vec3 v_color;
in vec4 v_overlay;  // premultiplied alpha
in float v_scalar;
in vec3 v_barycentric;
flat in int v_face;

uniform int u_flat;          // 1 = one normal per face (from screen-space derivatives)
uniform int u_color_mode;    // 0 = u_base_color, 1 = vertex/face colors, 2 = heat map of v_scalar
uniform vec3 u_base_color;   // sRGB
uniform vec2 u_scalar_range; // heat-map range: min, max
uniform int u_show_overlay;
uniform int u_wireframe;
uniform vec3 u_wire_color;   // sRGB
uniform float u_wire_width;  // pixels

out vec4 o_color;

// Gamma 2 instead of 2.2: the same look, and far cheaper per fragment on llvmpipe.
vec3 to_linear(vec3 c) { return c * c; }
vec3 to_srgb(vec3 c) { return sqrt(clamp(c, 0.0, 1.0)); }

// Viridis, sampled at ten evenly spaced stops and interpolated linearly.
vec3 viridis(float t) {
  const vec3 stops[10] = vec3[10](
      vec3(0.267, 0.005, 0.329), vec3(0.283, 0.141, 0.458), vec3(0.254, 0.265, 0.530),
      vec3(0.207, 0.372, 0.553), vec3(0.164, 0.471, 0.558), vec3(0.128, 0.567, 0.551),
      vec3(0.135, 0.659, 0.518), vec3(0.267, 0.749, 0.441), vec3(0.478, 0.821, 0.318),
      vec3(0.993, 0.906, 0.144));
  float x = clamp(t, 0.0, 1.0) * 9.0;
  int i = int(min(floor(x), 8.0));
  return mix(stops[i], stops[i + 1], x - float(i));
}

void main() {
  vec3 n;
  if (u_flat == 1) {
    n = normalize(cross(dFdx(v_view_position), dFdy(v_view_position)));
  } else {
    n = normalize(v_normal);
  }
  vec3 to_eye = normalize(-v_view_position);
  // Two-sided: inner faces of open meshes stay lit. (The flat normal already faces the eye.)
  if (u_flat == 0 && !gl_FrontFacing) n = -n;

  vec3 albedo;
  if (u_color_mode == 1) {
    albedo = v_color;
  } else if (u_color_mode == 2) {
    float span = max(u_scalar_range.y - u_scalar_range.x, 1e-20);
    albedo = viridis((v_scalar - u_scalar_range.x) / span);
  } else {
    albedo = u_base_color;
  }
  if (!gl_FrontFacing) albedo *= 0.8;
  albedo = to_linear(albedo);

  // A key light from the upper left, a cooler fill from the right, and a soft sky/ground ambient.
  vec3 key_dir = normalize(vec3(-0.45, 0.65, 0.62));
  vec3 fill_dir = normalize(vec3(0.7, -0.1, 0.45));
  float key = max(dot(n, key_dir), 0.0);
  float fill = max(dot(n, fill_dir), 0.0);
  vec3 ambient = mix(vec3(0.16, 0.15, 0.14), vec3(0.24, 0.25, 0.27), 0.5 + 0.5 * n.y);
  vec3 light = ambient + key * vec3(0.95, 0.92, 0.86) + fill * vec3(0.30, 0.33, 0.38);
  vec3 half_dir = normalize(key_dir + to_eye);
  float specular = pow(max(dot(n, half_dir), 0.0), 48.0) * 0.18 * step(0.0, key);
  vec3 lit = albedo * light + vec3(specular);

  if (u_show_overlay == 1 && v_overlay.a > 0.0) {
    // Overlays glow a little so they read on any label color.
    vec3 overlay = to_linear(v_overlay.rgb / v_overlay.a);  // the buffer holds premultiplied colors
    vec3 overlay_lit = overlay * (0.7 + 0.45 * light);
    lit = mix(lit, overlay_lit, v_overlay.a);
  }

  if (u_wireframe == 1) {
    vec3 d = fwidth(v_barycentric);
    vec3 edge = v_barycentric / max(d, vec3(1e-6));
    float closest = min(min(edge.x, edge.y), edge.z);
    float coverage = 1.0 - smoothstep(u_wire_width - 0.5, u_wire_width + 0.5, closest);
    // Triangles only a few pixels across would turn into a solid dark mesh: fade their edges out.
    float triangle_pixels = 1.0 / max(max(d.x, d.y), 1e-6);
    coverage *= clamp((triangle_pixels - 3.0) / 6.0, 0.0, 1.0);
    lit = mix(lit, to_linear(u_wire_color), coverage * 0.7);
  }
  o_color = vec4(to_srgb(lit), 1.0);
}
