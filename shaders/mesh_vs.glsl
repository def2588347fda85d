#version 330 core
// Mesh vertices arrive as three corners per triangle (see render/drawable_mesh.hpp), so the
// corner and face follow from gl_VertexID.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec4 a_overlay;
layout(location = 4) in float a_scalar;

uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;

out vec3 v_view_position;
out vec3 v_normal;
out vec3 v_color;
out vec4 v_overlay;
out float v_scalar;
out vec3 v_barycentric;
flat out int v_face;

void main() {
  vec4 p = u_model_view * vec4(a_position, 1.0);
  v_view_position = p.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_color = a_color.rgb;
  v_overlay = a_overlay;
  v_scalar = a_scalar;
  int corner = gl_VertexID % 3;
  v_barycentric = vec3(corner == 0 ? 1.0 : 0.0, corner == 1 ? 1.0 : 0.0, corner == 2 ? 1.0 : 0.0);
  v_face = gl_VertexID / 3;
  gl_Position = u_projection * p;
}
