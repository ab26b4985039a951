// fan.frag.glsl - one cell's segment of a pixel ray, composited in 32-bit float.
//
// The segment length is (back - front) depth times the ray length per unit depth
// (1 for parallel views, sqrt(1 + x^2 + y^2) for perspective ones). Per band (RGBA):
//  - u_model 0, absorption only: output kappa l, blended additively (GL_ONE, GL_ONE)
//    into the optical depth; no order needed;
//  - u_model 1, emission + absorption: output 0 is the emitted term E l phi(kappa l)
//    with phi(x) = (1 - exp(-x)) / x, and output 1 (dual-source) the transmittance
//    T = exp(-kappa l), blended back to front with (GL_ONE, GL_SRC1_COLOR):
//    out = in T + (E / kappa)(1 - T).
// Cell data: texel 2 cell of u_cells is kappa, texel 2 cell + 1 is E.

noperspective in vec2 v_xy;
noperspective in vec2 v_depth;
flat in uint v_cell;

uniform samplerBuffer u_cells;
uniform int u_perspective;
uniform int u_model;

layout(location = 0, index = 0) out vec4 o_color;
layout(location = 0, index = 1) out vec4 o_transmittance;

// (1 - exp(-x)) / x for x >= 0, without the cancellation of 1 - exp(-x) near 0.
vec4 phi(vec4 x) {
  vec4 series = 1.0 - x * (1.0 / 2.0 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0
                - x * (1.0 / 720.0)))));
  vec4 direct = (1.0 - exp(-x)) / max(x, vec4(1e-30));
  return mix(direct, series, lessThan(x, vec4(0.125)));
}

void main() {
  float front = v_depth.x, back = v_depth.y;
  float scale = 1.0;
  if (u_perspective != 0) {
    front = 1.0 / front;
    back = 1.0 / back;
    scale = sqrt(1.0 + dot(v_xy, v_xy));
  }
  float l = max(back - front, 0.0) * scale;
  int c = int(v_cell);
  vec4 kappa = texelFetch(u_cells, 2 * c);
  vec4 x = kappa * l;
  if (u_model == 0) {
    o_color = x;
    o_transmittance = vec4(1.0);
  } else {
    vec4 e = texelFetch(u_cells, 2 * c + 1);
    o_color = e * l * phi(x);
    o_transmittance = exp(-x);
  }
}
