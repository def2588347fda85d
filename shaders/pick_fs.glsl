#version 330 core
// Picking: face index + 1 (0 = background) and the depth, from which Renderer::pick finds the
// point and its barycentric coordinates in the face. With mesh_vs.glsl's FACE_ID variant.
flat in int v_face;
layout(location = 0) out uint o_face;
layout(location = 1) out vec4 o_depth;
void main() {
  o_face = uint(v_face + 1);
  o_depth = vec4(gl_FragCoord.z);
}
