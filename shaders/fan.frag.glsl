// fan.frag.glsl - one cell's segment of a pixel ray, composited in 32-bit float.
//
// The segment length is (back - front) depth times the ray length per unit depth
// (1 for parallel views, sqrt(1 + x^2 + y^2) for perspective ones). Per band (RGBA):
//  - u_model 0, absorption only: output kappa l, blended additively (GL_ONE, GL_ONE)
//    into the optical depth; no order needed;
//  - u_model 1, emission + absorption: output 0 is the emitted term E l phi(kappa l)
//    with phi(x) = (1 - exp(-x)) / x, and output 1 (dual-source) the transmittance
//    T = exp(-kappa l), blended back to front with (GL_ONE, GL_SRC1_COLOR):
//    out = in T + (E / kappa)(1 - T);
//  - u_model 2, transfer function (RGB, and the transmittance in A): as 1, with kappa and E = C kappa from the
//    scalar through the transfer function; the scalars at the segment's ends come from
//    the exact intersection below in both thickness modes.
// Cell data: texel 2 cell of u_cells is kappa, texel 2 cell + 1 is E.
//
// Thickness, u_thickness:
//  - 0, fans (the paper): the front and the thickness (back - front, formed in double on
//    the CPU) interpolated over the fan triangles, clipped to the eye's plane (parallel
//    views: the camera plane) and to the opaque geometry;
//  - 1, exact per fragment: the fans only give coverage; the fragment's own ray, through
//    the pixel centre, is intersected with the cell's 12 triangles (each face split along
//    the diagonal through its lowest global id, the reference's triangle faces). With
//    the triangles oriented consistently, the length inside the cell is |sum of
//    sign(det) t| over the hits, for convex and non-convex cells alike. Geometry:
//    the cell's 8 texels of u_points (point_texel), in a cell-local frame (phx_gl.h,
//    phx_gl_set_points).
// Cells flagged with bit 30 (a window cover of a cell across a perspective eye's plane,
// which has no projection, or fans with a projection tie) take the exact segment in every
// mode, from the eye on.

// precise (GLSL 4.0, or ARB_gpu_shader5) keeps a compiler from reassociating the
// pairwise subtraction of the eye and the cell's origin (exact_segment).
#extension GL_ARB_gpu_shader5 : enable
#if __VERSION__ >= 400 || defined(GL_ARB_gpu_shader5)
#define PHX_PRECISE precise
#else
#define PHX_PRECISE
#endif

// Kept segments (compositor.c, "Kept segments"): PHX_RECORD appends each fragment's
// segment (its cell, end scalars and length, and its rank in the drawing order) to a
// per-pixel list as it is drawn; PHX_RESOLVE (the lists' longest length, rounded up) is a
// full-screen pass that composites those lists again, in rank order, through shade()
// below, so that an edit of the transfer function or the cell data with the camera still
// needs no draw. Both need GL 4.3 (the compositor then prepends #version 430).
#ifndef PHX_RECORD
#define PHX_RECORD 0
#endif

#ifndef PHX_RESOLVE
noperspective in vec2 v_xy;
noperspective in vec2 v_depth;
flat in uint v_cell;
noperspective in vec2 v_scalars;
#endif

uniform samplerBuffer u_cells;
// The cells' points: 8 texels a cell along rows of u_points_row cells (compositor.c,
// phx_gl_alloc_points), a 2D texture because it holds far more texels than a buffer.
uniform sampler2D u_points;
uniform int u_points_row;
// Compile-time constants of the program's variant (the compositor prepends the #defines):
// a fragment runs only its own variant's code.
const int u_perspective = PHX_PERSPECTIVE;
const int u_model = PHX_MODEL;
const int u_thickness = PHX_THICKNESS;
uniform vec2 u_ndc;   // projected x, y to NDC (as in the vertex shader)
uniform vec2 u_pixel; // 2 / width, 2 / height
// The eye as a float pair (hi, lo), as each cell's origin in u_points (compositor.c).
uniform vec3 u_eye, u_eye_lo, u_right, u_up, u_forward;
// Transfer functions (u_model 2): point scalars per cell, the function as a table of
// (r, g, b, kappa) over u_tf_range (texel centres at the ends: u_tf_scale, u_tf_offset).
uniform samplerBuffer u_scalars;
uniform sampler1D u_tf;
uniform vec2 u_tf_range;
uniform float u_tf_scale, u_tf_offset;
uniform int u_tf_samples;
uniform float u_tf_tolerance; // auto: the error allowed per unit length of a segment
const int u_tf_integration = PHX_TF_INTEGRATION; // 0 pre-integrated, 1 average, 2 pieces, 3 auto
uniform sampler2D u_psi;      // psi(gamma_f, gamma_b) of partial pre-integration
uniform float u_psi_scale, u_psi_offset;
// Opaque geometry: the eye depth of the scene per pixel (+inf where there is none).
uniform sampler2D u_scene_depth;
const int u_clip = PHX_CLIP;
// A region (phx_gl_frame.region, u_region 1): each ray is integrated only where it lies
// in an axis-aligned box, given by its corners less the eye (formed in double). A scene
// split into boxes that tile it, each drawn on its own, gives images whose ordered blend
// is the whole scene's: two boxes sharing a face compute its depth on a ray by the same
// expression (plane_depth), so one's exit is exactly the other's entry.
// A side at infinity (phx_gl_frame.region's +-inf: a box on the scene's boundary, whose
// fans may reach past the grid's bounds) is open: its flag in u_region_open_lo/hi is 1.
uniform int u_region;
uniform vec3 u_region_lo, u_region_hi, u_region_open_lo, u_region_open_hi;

// VTK_HEXAHEDRON's faces, outward for a positive Jacobian.
const ivec4 FACES[6] = ivec4[6](ivec4(0, 4, 7, 3), ivec4(1, 2, 6, 5), ivec4(0, 1, 5, 4),
                                ivec4(3, 7, 6, 2), ivec4(0, 3, 2, 1), ivec4(4, 5, 6, 7));

// Hits accumulated over a cell's triangles: entering (x) and exiting (y) sums of the
// clipped t, of the unclipped t and of the point scalar at the hit (linear on the
// triangle), their counts, and whether the ray's start lies on one of the triangles.
struct hits {
  vec2 t, raw, s;
  ivec2 n;
  bool start_on;
};

// The fragment's segment through a cell: its length, the scalar at its front and back
// ends, and whether the hits paired up.
struct segment {
  float l, sf, sb;
  bool ok;
  float enter, exit, s_enter, s_exit; // unclipped ends (eye depths) and their scalars
};

// The ray o + t d against the cell's 12 triangles (each face split along the diagonal
// through its lowest-ranked point), all in the cell's local frame, watertight (Woop,
// Benthin and Wald 2013): the points are sheared once into the ray's frame, and each
// triangle's edge functions are 2D cross products of two of them, so a ray through an
// edge shared by two triangles gets exactly opposite values there (precise: no fused
// multiply-add may break the symmetry) and cannot slip between them. Zero counts as
// inside, so such a ray hits both: hits at the same point on the same side (within 1e-6
// of the cell's size) count once, so that a ray through a face's diagonal, or through an
// edge between two faces it enters together, enters once, and one grazing the cell's
// silhouette edge enters and leaves there. The side is the sign of the triangle's
// orientation seen along the ray (consistent, with the triangles consistently oriented);
// t comes from the triangle's plane.
// A triangle the ray's start lies on (within fp32's resolution of the cell's frame) gives
// no hit: the eye on a vertex, an edge or a face of the cell, where the ray enters or
// leaves right at the start; if the counts then differ by one, the missing hit is put at
// the start (t = range.x), with the scalar of the other side's mean (exact for a ray that
// leaves or enters once). Hits are clamped to range: the eye's plane and the stop.
hits cell_hits(vec3 o, vec3 d, vec3 start, vec3 P[8], int rank[8], float S[8], vec2 range,
               float base) {
  hits h = hits(vec2(0.0), vec2(0.0), vec2(0.0), ivec2(0), false);
  // The shear: kz the dominant axis of d, (kx, ky) keeping the winding.
  vec3 ad = abs(d);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = kz == 2 ? 0 : kz + 1, ky = kx == 2 ? 0 : kx + 1;
  if (d[kz] < 0.0) {
    int tmp = kx;
    kx = ky;
    ky = tmp;
  }
  float sx = d[kx] / d[kz], sy = d[ky] / d[kz];
  float X[8], Y[8];
  for (int v = 0; v < 8; ++v) {
    vec3 q = P[v] - o;
    X[v] = q[kx] - sx * q[kz];
    Y[v] = q[ky] - sy * q[kz];
  }
  // Hits on an edge (an edge function exactly 0, so both triangles there count it): up
  // to 4, to count each point once per side. Other hits go straight into the sums.
  vec4 edge_t = vec4(0.0);
  ivec4 edge_side = ivec4(-1);
  int n_edge = 0;
  // The start can lie on a triangle only if it lies in the cell's box (points within
  // [-1, 1] of the origin in the cell's frame): tested once, not per triangle.
  bool near_start = all(lessThanEqual(abs(start), vec3(1.0 + 1e-6)));
  for (int f = 0; f < 6; ++f) {
    ivec4 q = FACES[f];
    int lo = 0;
    for (int k = 1; k < 4; ++k)
      if (rank[q[k]] < rank[q[lo]]) lo = k;
    // The diagonal from corner lo to lo + 2; triangles (lo, lo+1, lo+2), (lo, lo+2, lo+3).
    for (int half_ = 0; half_ < 2; ++half_) {
      int ia = q[lo], ib = q[(lo + 1 + half_) & 3], ic = q[(lo + 2 + half_) & 3];
      vec3 e1 = P[ib] - P[ia], e2 = P[ic] - P[ia], n = cross(e1, e2);
      float nn = dot(n, n);
      if (!(nn > 0.0)) continue;
      vec3 w = start - P[ia];
      if (near_start &&
          abs(dot(n, w)) <= 2.5e-7 * sqrt(nn) * (length(e1) + length(e2) + length(start))) {
        float bu = dot(cross(w, e2), n) / nn, bv = dot(cross(e1, w), n) / nn;
        if (bu >= -1e-6 && bv >= -1e-6 && bu + bv <= 1.0 + 1e-6) {
          h.start_on = true;
          continue;
        }
      }
      PHX_PRECISE float U = X[ic] * Y[ib] - Y[ic] * X[ib];
      PHX_PRECISE float V = X[ia] * Y[ic] - Y[ia] * X[ic];
      PHX_PRECISE float W = X[ib] * Y[ia] - Y[ib] * X[ia];
      if ((U < 0.0 || V < 0.0 || W < 0.0) && (U > 0.0 || V > 0.0 || W > 0.0)) continue;
      float det = U + V + W;
      if (det == 0.0) continue; // edge-on: the ray lies in the triangle's plane
      // t from the triangle's plane in the cell's own axes, not from the sheared points:
      // a thin cell's thin coordinate stays unmixed with its long ones.
      float t = dot(n, P[ia] - o) / dot(n, d);
      int side = det > 0.0 ? 0 : 1;
      if (U == 0.0 || V == 0.0 || W == 0.0) {
        bvec4 same = bvec4(edge_side.x == side && abs(edge_t.x - t) <= 1e-6,
                           edge_side.y == side && abs(edge_t.y - t) <= 1e-6,
                           edge_side.z == side && abs(edge_t.z - t) <= 1e-6,
                           edge_side.w == side && abs(edge_t.w - t) <= 1e-6);
        if (any(same)) continue;
        if (n_edge == 0) {
          edge_t.x = t;
          edge_side.x = side;
        } else if (n_edge == 1) {
          edge_t.y = t;
          edge_side.y = side;
        } else if (n_edge == 2) {
          edge_t.z = t;
          edge_side.z = side;
        } else {
          edge_t.w = t;
          edge_side.w = side;
        }
        n_edge = min(n_edge + 1, 3);
      }
      h.t[side] += clamp(t, range.x, range.y);
      h.raw[side] += t;
      h.s[side] += (U * S[ia] + V * S[ib] + W * S[ic]) / det;
      h.n[side] += 1;
    }
  }
  if (h.start_on && abs(h.n.x - h.n.y) == 1) {
    int side = h.n.x < h.n.y ? 0 : 1;
    float s_other = h.s[1 - side] / float(h.n[1 - side]);
    h.t[side] += clamp(-base, range.x, range.y);
    h.raw[side] += -base;
    h.s[side] += s_other;
    h.n[side] += 1;
  }
  return h;
}

// Texel v (0..7) of cell c's points.
// Compact points (phx_gl_set_point_ids): u_points holds only the cells listed, ascending,
// in u_point_ids; a cell's slot is its place in that list (u_point_ids_count -1: not
// compact, slot c holds cell c).
uniform usamplerBuffer u_point_ids;
uniform int u_point_ids_count;
int point_slot(int c) {
  if (u_point_ids_count < 0) return c;
  int lo = 0, hi = u_point_ids_count - 1;
  while (lo < hi) {
    int mid = (lo + hi) / 2;
    if (texelFetch(u_point_ids, mid).r < uint(c)) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

vec4 point_texel(int slot, int v) {
  return texelFetch(u_points, ivec2(8 * (slot % u_points_row) + v, slot / u_points_row), 0);
}

// The cell's own axes (phx_gl_cell_points) from its unit quaternion (x, y, z, w): the
// matrix whose columns are the axes in world coordinates (the identity, exactly, for
// (0, 0, 0, 1)).
mat3 cell_axes(vec4 q) {
  q = normalize(q);
  float x = q.x, y = q.y, z = q.z, w = q.w;
  return mat3(vec3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)),
              vec3(2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)),
              vec3(2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)));
}

// The fragment's ray through its pixel centre: projected x, y (world units across the
// view for parallel views, the tangents for perspective ones).
vec2 ray_xy() { return (gl_FragCoord.xy * u_pixel - 1.0) / u_ndc; }

// The eye depth at which the ray (origin o less the eye, direction d with a depth
// component of 1) crosses the plane at rel (a coordinate less the eye's) on axis k.
float plane_depth(float rel, float o, float d) { return (rel - o) / d; }

// The eye depths [enter, exit] of the ray's part in the region (exit <= enter: none).
vec2 region_range(vec2 xy) {
  vec3 d = u_perspective != 0 ? xy.x * u_right + xy.y * u_up + u_forward : u_forward;
  vec3 o = u_perspective != 0 ? vec3(0.0) : xy.x * u_right + xy.y * u_up;
  vec2 r = vec2(-3.0e38, 3.0e38);
  for (int k = 0; k < 3; ++k) {
    bool open_lo = u_region_open_lo[k] != 0.0, open_hi = u_region_open_hi[k] != 0.0;
    if (d[k] == 0.0) {
      // Parallel to the slab: all in it, or none ([lo, hi), as a crossing would count).
      if ((!open_lo && o[k] < u_region_lo[k]) || (!open_hi && o[k] >= u_region_hi[k]))
        r = vec2(1.0, 0.0);
      continue;
    }
    // Entering through lo and leaving through hi when d[k] > 0, the other way otherwise.
    float far = d[k] > 0.0 ? 3.0e38 : -3.0e38;
    float a = open_lo ? -far : plane_depth(u_region_lo[k], o[k], d[k]);
    float b = open_hi ? far : plane_depth(u_region_hi[k], o[k], d[k]);
    r = vec2(max(r.x, min(a, b)), min(r.y, max(a, b)));
  }
  return r;
}

// The exact segment of the fragment's ray inside cell c, within the eye depths span:
// from the eye's plane (or the region's entry) to the opaque geometry (or the region's
// exit). Not ok when its hits do not pair up (a grazing face, a tangled cell): then the
// caller uses the fans' thickness. Each pair [enter, exit] clipped is clamp(exit) -
// clamp(enter), so the clipped sums stay a difference.
//
// No cancellation, at any position or scale: the cell keeps its own frame, its own axes
// (a thin cell's thin direction is one of them) at its origin, scaled by its size. Its
// points are offsets from the origin in those axes (u_points, subtracted and rotated in
// double), so a thin cell keeps its thin coordinates at fp32's relative precision at any
// angle to the world (rotating the cell into the eye's frame would mix them with the
// long ones); the ray is brought into that frame instead, the origin's offset from the
// eye formed pairwise from float pairs; and the ray is moved along itself to its point
// nearest the origin (base), so every hit's t is of the cell's size, not of its
// distance, and the thickness (a difference of them) keeps fp32's relative precision.
// Scalars (u_model 2) come from texels 2 cell, 2 cell + 1 of u_scalars (the 8 point
// scalars in VTK order); clipped ends take the scalar interpolated where they are clipped.
segment exact_segment(int c, vec2 span) {
  vec3 P[8];
  int rank[8];
  float S[8];
  int slot = point_slot(c);
  vec4 t0 = point_texel(slot, 0);
  vec4 t1 = point_texel(slot, 1), t2 = point_texel(slot, 2), t3 = point_texel(slot, 3);
  PHX_PRECISE vec3 rel = (t0.xyz - u_eye) + (vec3(t1.w, t2.w, t3.w) - u_eye_lo);
  uint ranks = uint(t0.w);
  vec4 s03 = u_model == 2 ? texelFetch(u_scalars, 2 * c) : vec4(0.0);
  vec4 s47 = u_model == 2 ? texelFetch(u_scalars, 2 * c + 1) : vec4(0.0);
  P[0] = vec3(0.0);
  float size = 0.0;
  vec4 q = vec4(0.0);
  for (int v = 1; v < 8; ++v) {
    vec4 tv = point_texel(slot, v);
    P[v] = tv.xyz;
    if (v >= 4) q[v - 4] = tv.w;
    vec3 m = abs(P[v]);
    size = max(size, max(m.x, max(m.y, m.z)));
  }
  mat3 R = cell_axes(q); // v * R: world vector v in the cell's axes
  segment g = segment(0.0, 0.0, 0.0, false, 0.0, 0.0, 0.0, 0.0);
  if (!(size > 0.0)) return g;
  float scale = 1.0 / size;
  for (int v = 0; v < 8; ++v) {
    P[v] *= scale;
    rank[v] = int((ranks >> uint(3 * v)) & 7u);
    S[v] = v < 4 ? s03[v] : s47[v - 4];
  }
  vec2 xy = ray_xy();
  // The ray from depth 0 (the eye, or the camera plane) in the cell's frame, t along d
  // in units of the cell's size per unit of eye depth (d's depth component is 1).
  vec3 d = (u_perspective != 0 ? xy.x * u_right + xy.y * u_up + u_forward : u_forward) * R;
  vec3 start = ((u_perspective != 0 ? vec3(0.0) : xy.x * u_right + xy.y * u_up) - rel) * R * scale;
  float base = -dot(start, d) / dot(d, d);
  vec3 o = start + base * d;
  // Depth = (base + t) / scale: the eye's plane at t = -base, the stop beyond.
  vec2 range = vec2(span.x == 0.0 ? -base : span.x * scale - base,
                    span.y >= 3.0e38 ? 3.0e38 : span.y * scale - base);
  hits h = cell_hits(o, d, start, P, rank, S, range, base);
  // A segment much shorter than the cell (a thin cell, a boundary layer): its t's are
  // of the cell's size and their difference loses fp32's digits, so the ray is moved
  // once more, to the segment's first end, and measured again there (t of the
  // segment's own size). Thin cells then keep their thickness to fp32's relative
  // precision, in the cell's own axes.
  if (h.n.x == h.n.y && h.n.x > 0 && abs(h.raw.x - h.raw.y) < 1e-2 * float(h.n.x)) {
    float shift = min(h.raw.x, h.raw.y) / float(h.n.x);
    o += shift * d;
    base += shift;
    range -= shift;
    h = cell_hits(o, d, start, P, rank, S, range, base);
  }
  g.ok = h.n.x == h.n.y && h.n.x > 0;
  if (!g.ok) return g;
  // t is the eye depth along d times scale: the length is t |d| / scale.
  g.l = abs(h.t.x - h.t.y) * length(d) / scale;
  float n = float(h.n.x);
  // Which side is the entry depends on the cell's handedness (and the eye frame's, which
  // is left-handed): the entry is the side nearer the eye.
  bool swap = h.raw.x > h.raw.y;
  g.sf = (swap ? h.s.y : h.s.x) / n;
  g.sb = (swap ? h.s.x : h.s.y) / n;
  float enter = (swap ? h.raw.y : h.raw.x) / n, exit = (swap ? h.raw.x : h.raw.y) / n;
  g.enter = (base + enter) / scale;
  g.exit = (base + exit) / scale;
  g.s_enter = g.sf;
  g.s_exit = g.sb;
  // Clipped ends take the scalar interpolated where they are clipped.
  float width = exit - enter;
  if (width > 0.0) {
    float a = clamp(range.x, enter, exit), b = clamp(range.y, enter, exit);
    g.sf = mix(g.s_enter, g.s_exit, (a - enter) / width);
    g.sb = mix(g.s_enter, g.s_exit, (b - enter) / width);
  }
  return g;
}

// The transfer function at scalar s: colour (rgb) and extinction (a), from the table.
vec4 tf(float s) {
  return texture(u_tf, (s - u_tf_range.x) / (u_tf_range.y - u_tf_range.x) * u_tf_scale +
                       u_tf_offset);
}

// Partial pre-integration (Moreland and Angel 2004) of a segment of length l whose kappa
// and C run linearly from mf's to mb's (r, g, b, kappa): psi from the table, I = C_b (psi
// - zeta) + C_f (1 - psi); (I, zeta), zeta its transmittance.
vec4 preintegrated(vec4 mf, vec4 mb, float l) {
  float tau_f = mf.a * l, tau_b = mb.a * l;
  vec2 gamma = vec2(tau_f / (1.0 + tau_f), tau_b / (1.0 + tau_b));
  float psi = texture(u_psi, gamma * u_psi_scale + u_psi_offset).r;
  float zeta = exp(-0.5 * (tau_f + tau_b));
  return vec4(mb.rgb * (psi - zeta) + mf.rgb * (1.0 - psi), zeta);
}

layout(location = 0, index = 0) out vec4 o_color;
layout(location = 0, index = 1) out vec4 o_transmittance;

// (1 - exp(-x)) / x for x >= 0, without the cancellation of 1 - exp(-x) near 0.
vec4 phi(vec4 x) {
  vec4 series = 1.0 - x * (1.0 / 2.0 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0
                - x * (1.0 / 720.0)))));
  vec4 direct = (1.0 - exp(-x)) / max(x, vec4(1e-30));
  return mix(direct, series, lessThan(x, vec4(0.125)));
}

// A segment of cell c, of length l, its scalar running linearly from sf at the front to
// sb at the back (transfer functions), as the pair the blending takes: out = color + in
// transmittance (back to front; absorption adds, its transmittance 1).
void shade(int c, float sf, float sb, float l, out vec4 color, out vec4 transmittance) {
  if (u_model == 2) {
    // Transfer function: kappa(s) and C(s) from the table, s linear from the front to the
    // back scalar: pre-integrated, the average scalar, or u_tf_samples midpoint pieces
    // composited front to back.
    vec3 radiance = vec3(0.0);
    float T = 1.0;
    if (u_tf_integration == 0) {
      vec4 r = preintegrated(tf(sf), tf(sb), l);
      radiance = r.rgb;
      T = r.a;
    } else if (u_tf_integration == 3) {
      // Auto: the deviation of kappa and C from their chords at the middle scalar gives
      // the segment's estimated error, d_kappa l (its optical depth) + d_C min(1,
      // kappa_max l) (its radiance); cut into m equal pieces it falls as 1 / m^2, so m is
      // the fewest pieces that bring it within u_tf_tolerance l (at most u_tf_samples),
      // each piece pre-integrated from its own ends, front to back.
      vec4 mf = tf(sf), mb = tf(sb), mm = tf(0.5 * (sf + sb));
      vec4 d = abs(mm - 0.5 * (mf + mb));
      float kmax = max(max(mf.a, mb.a), mm.a);
      float est = d.a * l + max(max(d.r, d.g), d.b) * min(1.0, kmax * l);
      float allowed = u_tf_tolerance * l;
      // (capped in float: a huge ratio would overflow the conversion to int)
      int m = est <= allowed ? 1
                             : int(min(ceil(sqrt(est / max(allowed, 1e-30))), float(u_tf_samples)));
      // (m = 1: the segment whole, pre-integrated.)
      vec4 front = mf;
      for (int k = 1; k <= m; ++k) {
        vec4 back = k == m ? mb : tf(mix(sf, sb, float(k) / float(m)));
        vec4 r = preintegrated(front, back, l / float(m));
        radiance += T * r.rgb;
        T *= r.a;
        front = back;
      }
    } else {
      int pieces = u_tf_integration == 1 ? 1 : u_tf_samples;
      float h = l / float(pieces);
      for (int k = 0; k < pieces; ++k) {
        vec4 m = tf(mix(sf, sb, (float(k) + 0.5) / float(pieces)));
        float x = m.a * h;
        radiance += T * m.rgb * (x * phi(vec4(x)).x);
        T *= exp(-x);
      }
    }
    color = vec4(radiance, 0.0);
    transmittance = vec4(T); // a, cleared to 1, becomes the volume's transmittance
    return;
  }
  vec4 kappa = texelFetch(u_cells, 2 * c);
  vec4 x = kappa * l;
  if (u_model == 0) {
    color = x;
    transmittance = vec4(1.0);
  } else {
    vec4 e = texelFetch(u_cells, 2 * c + 1);
    color = e * (l * phi(x)); // l phi(x) <= min(l, 1 / kappa): bounded (scene.c)
    transmittance = exp(-x);
  }
}

#if PHX_RECORD || defined(PHX_RESOLVE)
// The kept segments: heads[pixel] the pixel's last node (0xffffffff: none), and per node
// 6 words: the next node, the rank (drawing order), the cell, and sf, sb, l as float bits.
layout(std430, binding = 0) coherent buffer phx_heads { uint heads[]; };
layout(std430, binding = 1) buffer phx_nodes { uint nodes[]; };
uniform int u_width; // of the target, for the pixel's index

// The fragment's pixel, as heads[] and lengths[] index it.
uint pixel_index() { return uint(gl_FragCoord.y) * uint(u_width) + uint(gl_FragCoord.x); }
#endif

#if PHX_RECORD
// Counters: nodes taken (past u_nodes_cap the record is void and nothing more is
// written), the longest list, and each pixel's length.
layout(std430, binding = 2) coherent buffer phx_counts { uint taken, longest, lengths[]; };
uniform uint u_nodes_cap;
uniform uint u_rank_base; // triangles drawn before this draw call, in this frame

void record(int c, float sf, float sb, float l) {
  uint at = atomicAdd(taken, 1u);
  if (at >= u_nodes_cap) return;
  uint pixel = pixel_index();
  atomicMax(longest, atomicAdd(lengths[pixel], 1u) + 1u);
  uint n = 6u * at;
  nodes[n + 1u] = u_rank_base + uint(gl_PrimitiveID);
  nodes[n + 2u] = uint(c);
  nodes[n + 3u] = floatBitsToUint(sf);
  nodes[n + 4u] = floatBitsToUint(sb);
  nodes[n + 5u] = floatBitsToUint(l);
  nodes[n] = atomicExchange(heads[pixel], at);
}
#endif

#ifdef PHX_RESOLVE
uniform vec4 u_clear; // the target's clear value (compositor.c, render_frame)

// The pixel's list, sorted by rank in local arrays of PHX_RESOLVE (at least the longest
// list), then composited in the drawing order as the blending did: out = color + in
// transmittance. The list runs newest first, so it arrives nearly in falling rank and
// the insertion sort seldom moves an entry.
void main() {
  uint pixel = pixel_index();
  uint key[PHX_RESOLVE], index[PHX_RESOLVE];
  int n = 0;
  for (uint at = heads[pixel]; at != 0xffffffffu && n < PHX_RESOLVE; at = nodes[6u * at]) {
    uint r = nodes[6u * at + 1u];
    int j = n++;
    for (; j > 0 && key[j - 1] < r; --j) {
      key[j] = key[j - 1];
      index[j] = index[j - 1];
    }
    key[j] = r;
    index[j] = at;
  }
  vec4 acc = u_clear;
  for (int k = n - 1; k >= 0; --k) {
    uint at = 6u * index[k];
    vec4 color, transmittance;
    shade(int(nodes[at + 2u]), uintBitsToFloat(nodes[at + 3u]), uintBitsToFloat(nodes[at + 4u]),
          uintBitsToFloat(nodes[at + 5u]), color, transmittance);
    acc = color + acc * transmittance;
  }
  o_color = acc;
}
#endif

#ifndef PHX_RESOLVE
void main() {
  // Bit 31 marks triangles whose thickness is their own in every mode: the fans of one
  // tet of the cell (tets mode or the fallback), the tet's thickness; or a pixel-centre
  // triangle of a cell drawn by its centres, the exact segment there, computed on the
  // CPU (exact mode needs no more). Bit 30 (PHX_GPU_EXACT_BIT:
  // a window cover, whose fans have zero thickness, or fans whose depths are unreliable)
  // asks for the exact segment: the compositor draws those triangles with the exact
  // variant whatever the mode, so no variant branches on it (a CPU rasteriser would run
  // both sides for every fragment).
  int c = int(v_cell & 0x3fffffffu);
  bool tet = (v_cell & 0x80000000u) != 0u;
  float stop = u_clip != 0 ? texelFetch(u_scene_depth, ivec2(gl_FragCoord.xy), 0).r : 3.0e38;
  // The eye depths the fragment integrates: from the eye's plane to the stop, within the
  // region's part of the ray. A ray that misses the region contributes nothing.
  vec2 span = vec2(0.0, stop);
  if (u_region != 0) {
    vec2 r = region_range(ray_xy());
    span = vec2(max(span.x, r.x), min(span.y, r.y));
    if (!(span.y > span.x)) discard;
  }
  // The exact segment gives the thickness in exact mode, and the scalars at the ends for
  // transfer functions in both modes (fans mode keeps the fans' thickness).
  segment g = segment(0.0, 0.0, 0.0, false, 0.0, 0.0, 0.0, 0.0);
  // Fans with a transfer function: the scalars at the ends come from the fans (the
  // paper's model, with the fans' thickness; a tet's from its own fans), so this variant
  // never intersects the cell: the fans carry the scalars of their vertices' entry and
  // exit points (phx_frame_desc.point_scalars). Exact thickness intersects each fragment's
  // ray with the cell for its length and its scalars.
  const bool fan_scalars = u_model == 2 && u_thickness == 0;
  // Exact thickness: a pixel-centre triangle (bit 31) with scalars (tets carry none there)
  // has its exact segment's ends' scalars from the CPU, on the same triangle faces, in
  // double: nothing to intersect.
  bool centre_scalars = u_model == 2 && u_thickness == 1 && tet && !isnan(v_scalars.x + v_scalars.y);
  if (u_thickness == 1 && (!tet || (u_model == 2 && !centre_scalars))) g = exact_segment(c, span);
  float l = g.l;
  if (!g.ok || u_thickness == 0 || tet) {
    // The fans' segment [front, back] in eye depth and its thickness, clipped to span,
    // [0, stop] within the region: the eye's plane (a perspective cell in front of it is wholly in front;
    // a parallel one may cross the camera plane) and the opaque geometry. Unclipped, the
    // thickness is the interpolated one, never back - front of two large depths.
    float front, back, thick, scale = 1.0;
    if (u_perspective != 0) {
      float wf = v_depth.x, wb = v_depth.x - v_depth.y;
      front = 1.0 / wf;
      back = 1.0 / wb;
      thick = v_depth.y / wf / wb; // not / (wf wb): that product leaves fp32's range first
      scale = sqrt(1.0 + dot(v_xy, v_xy));
    } else {
      front = v_depth.x;
      thick = v_depth.y;
      back = front + thick;
    }
    float a = max(front, span.x), b = min(back, span.y);
    // An interpolated thickness may round a little below 0 at a silhouette. Absorption
    // keeps it (neighbouring tets' roundings cancel in the sum); the models with
    // exp(-kappa l) take 0, or an opaque cell's kappa l would round to -inf.
    // A negative thickness (back before front) is clipped as the interval [back, front]
    // and keeps its sign, so that the parts of one fragment in boxes that tile its ray
    // still add up to it.
    float part = thick >= 0.0 ? max(b - a, 0.0)
                              : -max(min(front, span.y) - max(back, span.x), 0.0);
    l = (front >= span.x && back <= span.y ? thick : part) * scale;
    if (u_model != 0) l = max(l, 0.0);
    if (fan_scalars || centre_scalars) {
      vec2 sc = u_perspective != 0 ? v_scalars / vec2(v_depth.x, v_depth.x - v_depth.y) : v_scalars;
      // Ends clipped by the camera plane or opaque geometry take the scalars there.
      g.sf = thick > 0.0 ? mix(sc.x, sc.y, clamp((a - front) / thick, 0.0, 1.0)) : sc.x;
      g.sb = thick > 0.0 ? mix(sc.x, sc.y, clamp((b - front) / thick, 0.0, 1.0)) : sc.y;
    }
    // A tet's piece of the cell's segment: its scalars, linear in depth along the cell's
    // exact segment (the same linear-along-the-ray model).
    if (u_thickness == 1 && tet && g.ok && g.exit > g.enter) {
      float width = g.exit - g.enter;
      g.sf = mix(g.s_enter, g.s_exit, clamp((a - g.enter) / width, 0.0, 1.0));
      g.sb = mix(g.s_enter, g.s_exit, clamp((b - g.enter) / width, 0.0, 1.0));
    }
  }
  // Transfer function: cells without their ends' scalars (no exact segment: grazing
  // rays, tangled cells; and no fan scalars) use their mean scalar.
  if (u_model == 2 && (fan_scalars || centre_scalars ? isnan(g.sf + g.sb) : !g.ok)) {
    vec4 s03 = texelFetch(u_scalars, 2 * c), s47 = texelFetch(u_scalars, 2 * c + 1);
    g.sf = g.sb = dot(s03 + s47, vec4(0.125));
  }
#if PHX_RECORD
  record(c, g.sf, g.sb, l);
#endif
  shade(c, g.sf, g.sb, l, o_color, o_transmittance);
}
#endif
