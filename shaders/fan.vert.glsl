// fan.vert.glsl - projected fans of hexahedra (and of fallback tets).
//
// A vertex is (x, y, front, thick) in the core's projected coordinates (phx.h,
// phx_gpu_vertex): for a parallel view x, y are eye-space, front is the eye depth and
// thick = back - front; for a perspective view x, y are tangents X / d, Y / d, front is 1 /
// depth and thick = 1 / front depth - 1 / back depth, because 1 / depth (not depth) is
// linear over a planar face in the image. thick is formed in double on the CPU, so no
// fragment takes the difference of two large fp32 depths. All are interpolated linearly
// in screen space (noperspective). u_ndc maps x, y to normalised device coordinates, so
// that pixel centres land where the reference ray caster samples (vtkCamera's framing).
// The #version line is prepended by the compositor.

layout(location = 0) in vec4 a_vert;
layout(location = 1) in uint a_cell;
// The point scalars at the vertex's entry and exit points (NaN where the fans do not know
// them). Linear on the cell's faces in 3D, so in perspective they are interpolated as
// s / depth, which is linear in the image like 1 / depth; the fragment divides again.
layout(location = 2) in vec2 a_scalars;

uniform vec2 u_ndc;

noperspective out vec2 v_xy;
noperspective out vec2 v_depth;
flat out uint v_cell;
noperspective out vec2 v_scalars;

void main() {
  v_xy = a_vert.xy;
  v_depth = a_vert.zw;
  v_cell = a_cell;
  v_scalars = PHX_PERSPECTIVE != 0 ? a_scalars * vec2(a_vert.z, a_vert.z - a_vert.w) : a_scalars;
  gl_Position = vec4(a_vert.xy * u_ndc, 0.0, 1.0);
}
