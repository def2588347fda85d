#version 330 core
// A vertical gradient, interpolated in sRGB so it matches Renderer::background_at exactly.
in float v_height;
uniform vec3 u_top;     // sRGB
uniform vec3 u_bottom;  // sRGB
out vec4 o_color;
void main() { o_color = vec4(mix(u_bottom, u_top, clamp(v_height, 0.0, 1.0)), 1.0); }
