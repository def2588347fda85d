#version 330 core
// Picking: face index + 1 (0 = background) and the barycentric point inside that face.
in vec3 v_barycentric;
flat in int v_face;
layout(location = 0) out uint o_face;
layout(location = 1) out vec4 o_barycentric;
void main() {
  o_face = uint(v_face + 1);
  o_barycentric = vec4(v_barycentric, gl_FragCoord.z);
}
