#version 330 core
// Mesh vertices are shared between faces (indexed drawing, see render/drawable_mesh.hpp).
// The albedo is chosen here, once per vertex; a face's own color and index come flat from its
// first (provoking) vertex.
// Compiled in variants (Renderer::mesh_program): COLOR_MODE 0 = u_base_color, 1 = vertex
// colors, 2 = heat map of a_scalar, 3 = face colors; FACE_ID for the wireframe and picking;
// VERTEX_LIGHTING lights each vertex instead of each fragment (Renderer::draw chooses it when
// triangles are a few pixels across, where it looks the same, on closed meshes).
// llvmpipe runs both sides of every branch, so what a draw does not use is left out of its
// variant rather than switched off by a uniform.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec4 a_overlay;
layout(location = 4) in float a_scalar;
layout(location = 5) in int a_face;  // on a face's first vertex: that face's index

uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;
uniform vec3 u_base_color;   // sRGB
uniform vec2 u_scalar_range; // heat-map range: min, max

out vec3 v_view_position;  // read by the flat and wireframe variants only
#if VERTEX_LIGHTING
out vec3 v_light;
out float v_specular;
#else
out vec3 v_normal;
#endif
#if COLOR_MODE == 3
flat out vec3 v_albedo;  // sRGB
#else
out vec3 v_albedo;  // sRGB
#endif
#if FACE_ID
flat out int v_face;
#endif
out vec4 v_overlay;  // premultiplied alpha

#if COLOR_MODE == 2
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
#endif

void main() {
  vec4 p = u_model_view * vec4(a_position, 1.0);
  v_view_position = p.xyz;
#if VERTEX_LIGHTING
  two_lights(normalize(u_normal_matrix * a_normal), v_light, v_specular);
#else
  v_normal = u_normal_matrix * a_normal;
#endif
#if FACE_ID
  v_face = a_face;
#endif
#if COLOR_MODE == 1 || COLOR_MODE == 3
  v_albedo = a_color.rgb;
#elif COLOR_MODE == 2
  float span = max(u_scalar_range.y - u_scalar_range.x, 1e-20);
  v_albedo = viridis((a_scalar - u_scalar_range.x) / span);
#else
  v_albedo = u_base_color;
#endif
  v_overlay = a_overlay;
  gl_Position = u_projection * p;
}
