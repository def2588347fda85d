#version 330 core
// Two-light shading of a mesh with label colors, a heat map, an overlay and a wireframe.
// Lighting happens in linear space; colors come and go in sRGB.
// Compiled in variants (see mesh_vs.glsl): FLAT, COLOR_MODE, OVERLAY, WIREFRAME (with FACE_ID),
// VERTEX_LIGHTING (never with FLAT or WIREFRAME). shaders/lighting.glsl is the light.
#if FLAT || WIREFRAME
in vec3 v_view_position;
#endif
#if VERTEX_LIGHTING
in vec3 v_light;
in float v_specular;
#else
in vec3 v_normal;
#endif
#if COLOR_MODE == 3
flat in vec3 v_albedo;  // sRGB
#else
in vec3 v_albedo;  // sRGB
#endif
#if FACE_ID
flat in int v_face;
#endif
in vec4 v_overlay;  // premultiplied alpha

uniform vec3 u_wire_color;   // sRGB
uniform float u_wire_width;  // pixels
uniform mat4 u_model_view;
uniform samplerBuffer u_positions;    // x, y, z per vertex
uniform usamplerBuffer u_indices;     // three vertex indices per face

out vec4 o_color;

// Gamma 2 instead of 2.2: the same look, and far cheaper per fragment on llvmpipe.
vec3 to_linear(vec3 c) { return c * c; }
vec3 to_srgb(vec3 c) { return sqrt(clamp(c, 0.0, 1.0)); }

#if WIREFRAME
vec3 corner(int k) {
  int v = int(texelFetch(u_indices, 3 * v_face + k).r);
  vec3 p = vec3(texelFetch(u_positions, 3 * v).r, texelFetch(u_positions, 3 * v + 1).r,
                texelFetch(u_positions, 3 * v + 2).r);
  return (u_model_view * vec4(p, 1.0)).xyz;
}

// The fragment's barycentric coordinates in its face, from the face's corners in view space.
vec3 barycentric() {
  vec3 a = corner(0), b = corner(1), c = corner(2);
  vec3 e0 = b - a, e1 = c - a, q = v_view_position - a;
  float d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1);
  float d20 = dot(q, e0), d21 = dot(q, e1);
  float denominator = max(d00 * d11 - d01 * d01, 1e-30);
  float y = (d11 * d20 - d01 * d21) / denominator;
  float z = (d00 * d21 - d01 * d20) / denominator;
  return vec3(1.0 - y - z, y, z);
}
#endif

void main() {
  vec3 albedo = v_albedo;
  if (!gl_FrontFacing) albedo *= 0.8;
  albedo = to_linear(albedo);
#if VERTEX_LIGHTING
  vec3 light = v_light;
  float specular = v_specular;
#else
#if FLAT
  // One normal per face, from screen-space derivatives; it always faces the eye.
  vec3 n = normalize(cross(dFdx(v_view_position), dFdy(v_view_position)));
#else
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;  // two-sided: inner faces of open meshes stay lit
#endif
  vec3 light;
  float specular;
  two_lights(n, light, specular);
#endif
  vec3 lit = albedo * light + vec3(specular);

#if OVERLAY
  {
    // Overlays glow a little so they read on any label color.
    vec3 overlay = to_linear(v_overlay.rgb / max(v_overlay.a, 1e-4));  // the buffer holds premultiplied colors
    vec3 overlay_lit = overlay * (0.7 + 0.45 * light);
    lit = mix(lit, overlay_lit, v_overlay.a);
  }
#endif

#if WIREFRAME
  {
    vec3 bary = barycentric();
    vec3 d = fwidth(bary);
    vec3 edge = bary / max(d, vec3(1e-6));
    float closest = min(min(edge.x, edge.y), edge.z);
    float coverage = 1.0 - smoothstep(u_wire_width - 0.5, u_wire_width + 0.5, closest);
    // Triangles only a few pixels across would turn into a solid dark mesh: fade their edges out.
    float triangle_pixels = 1.0 / max(max(d.x, d.y), 1e-6);
    coverage *= clamp((triangle_pixels - 3.0) / 6.0, 0.0, 1.0);
    lit = mix(lit, to_linear(u_wire_color), coverage * 0.7);
  }
#endif
  o_color = vec4(to_srgb(lit), 1.0);
}
