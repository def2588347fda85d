// The light of the mesh shaders (prepended to mesh_vs and mesh_fs; shaders/mesh_fs.glsl has
// the colors). n: unit normal in view space. A key light from the upper left, a cooler fill
// from the right, a soft sky/ground ambient, and one specular highlight of the key light.
void two_lights(vec3 n, out vec3 light, out float specular) {
  vec3 key_dir = normalize(vec3(-0.45, 0.65, 0.62));
  vec3 fill_dir = normalize(vec3(0.7, -0.1, 0.45));
  float key = max(dot(n, key_dir), 0.0);
  float fill = max(dot(n, fill_dir), 0.0);
  vec3 ambient = mix(vec3(0.16, 0.15, 0.14), vec3(0.24, 0.25, 0.27), 0.5 + 0.5 * n.y);
  light = ambient + key * vec3(0.95, 0.92, 0.86) + fill * vec3(0.30, 0.33, 0.38);
  // The viewer at infinity (as OpenGL's fixed pipeline had it): one half vector for the frame.
  vec3 half_dir = normalize(key_dir + vec3(0.0, 0.0, 1.0));
  // x^48 by multiplications: pow() is an exp2/log2 pair per fragment on llvmpipe.
  float x = max(dot(n, half_dir), 0.0), x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8;
  specular = x16 * x16 * x16 * 0.18;
}
