/*
 * random.c - reproducible random cells for the paper's experiment and the property tests:
 * xoshiro256** seeded by splitmix64 (Blackman and Vigna, "Scrambled Linear Pseudorandom
 * Number Generators", 2021).
 */
#include "phx_internal.h"

static uint64_t splitmix64(uint64_t *x) {
  uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void phx_rng_seed(phx_rng *rng, uint64_t seed) {
  for (int i = 0; i < 4; ++i) rng->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t phx_rng_next(phx_rng *rng) {
  uint64_t *s = rng->s;
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

double phx_rng_uniform(phx_rng *rng) { return (double)(phx_rng_next(rng) >> 11) * 0x1p-53; }

double phx_rng_normal(phx_rng *rng) {
  /* Box-Muller; u1 in (0, 1]. */
  const double u1 = 1.0 - phx_rng_uniform(rng), u2 = phx_rng_uniform(rng);
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* A uniformly random rotation matrix, from a random unit quaternion. */
static void random_rotation(double m[3][3], phx_rng *rng) {
  double q[4], n = 0;
  do {
    n = 0;
    for (int i = 0; i < 4; ++i) {
      q[i] = phx_rng_normal(rng);
      n += q[i] * q[i];
    }
  } while (n < 1e-12);
  n = sqrt(n);
  const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  m[0][0] = 1 - 2 * (y * y + z * z);
  m[0][1] = 2 * (x * y - w * z);
  m[0][2] = 2 * (x * z + w * y);
  m[1][0] = 2 * (x * y + w * z);
  m[1][1] = 1 - 2 * (x * x + z * z);
  m[1][2] = 2 * (y * z - w * x);
  m[2][0] = 2 * (x * z - w * y);
  m[2][1] = 2 * (y * z + w * x);
  m[2][2] = 1 - 2 * (x * x + y * y);
}

static void rotate_about(double xyz[8][3], const double m[3][3], const double c[3]) {
  for (int v = 0; v < 8; ++v) {
    const double r[3] = {xyz[v][0] - c[0], xyz[v][1] - c[1], xyz[v][2] - c[2]};
    for (int i = 0; i < 3; ++i)
      xyz[v][i] = c[i] + m[i][0] * r[0] + m[i][1] * r[1] + m[i][2] * r[2];
  }
}

static const double unit_cube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

/* Solves the 3x3 system n[i] . x = d[i] by Cramer's rule; returns 0 if singular. */
static int solve3(double x[3], const double n[3][3], const double d[3]) {
  const double det = n[0][0] * (n[1][1] * n[2][2] - n[1][2] * n[2][1]) -
                     n[0][1] * (n[1][0] * n[2][2] - n[1][2] * n[2][0]) +
                     n[0][2] * (n[1][0] * n[2][1] - n[1][1] * n[2][0]);
  if (fabs(det) < 1e-9) return 0;
  for (int c = 0; c < 3; ++c) {
    double m[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = j == c ? d[i] : n[i][j];
    x[c] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
            m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
            m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
           det;
  }
  return 1;
}

/* Strictly convex with planar faces: every vertex off a face lies strictly inside the
 * face's plane (computed from three of its vertices), by a margin. */
static int convex_cell(const double xyz[8][3]) {
  for (int f = 0; f < 6; ++f) {
    const uint8_t *F = phx_hex_faces[f];
    const double *a = xyz[F[0]], *b = xyz[F[1]], *c = xyz[F[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    int sign = 0;
    for (int w = 0; w < 8; ++w) {
      if (w == F[0] || w == F[1] || w == F[2] || w == F[3]) continue;
      const double s = n[0] * (xyz[w][0] - a[0]) + n[1] * (xyz[w][1] - a[1]) +
                       n[2] * (xyz[w][2] - a[2]);
      const int sw = s > 1e-6 ? 1 : s < -1e-6 ? -1 : 0;
      if (!sw || (sign && sw != sign)) return 0;
      sign = sw;
    }
  }
  return 1;
}

/*
 * A convex hexahedron with planar faces, in all its 18 degrees of freedom: a convex base
 * quad in z = 0, a side plane through each base edge tilted by a random angle, and a random
 * top plane; each top vertex is the meet of the top plane and its two side planes.
 */
static int planar_hex(double xyz[8][3], phx_rng *rng) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    double ang[4];
    for (int i = 0; i < 4; ++i) ang[i] = (i + 0.15 + 0.7 * phx_rng_uniform(rng)) * 1.5707963;
    const double rx = 0.5 + phx_rng_uniform(rng), ry = 0.5 + phx_rng_uniform(rng);
    for (int i = 0; i < 4; ++i) {
      xyz[i][0] = rx * cos(ang[i]);
      xyz[i][1] = ry * sin(ang[i]);
      xyz[i][2] = 0;
    }
    double side_n[4][3], side_d[4];
    for (int i = 0; i < 4; ++i) {
      const double *a = xyz[i], *b = xyz[(i + 1) & 3];
      double ex = b[0] - a[0], ey = b[1] - a[1];
      const double len = sqrt(ex * ex + ey * ey);
      ex /= len;
      ey /= len;
      const double phi = (phx_rng_uniform(rng) - 0.5) * 1.0;
      side_n[i][0] = cos(phi) * ey;
      side_n[i][1] = -cos(phi) * ex;
      side_n[i][2] = sin(phi);
      side_d[i] = side_n[i][0] * a[0] + side_n[i][1] * a[1];
    }
    const double top_n[3] = {0.4 * (phx_rng_uniform(rng) - 0.5),
                             0.4 * (phx_rng_uniform(rng) - 0.5), 1.0};
    const double top_d = 0.5 + phx_rng_uniform(rng);
    int ok = 1;
    for (int i = 0; i < 4 && ok; ++i) {
      const int prev = (i + 3) & 3;
      const double n[3][3] = {{side_n[prev][0], side_n[prev][1], side_n[prev][2]},
                              {side_n[i][0], side_n[i][1], side_n[i][2]},
                              {top_n[0], top_n[1], top_n[2]}};
      const double d[3] = {side_d[prev], side_d[i], top_d};
      ok = solve3(xyz[4 + i], n, d);
    }
    if (!ok || !convex_cell(xyz)) continue;
    return 1;
  }
  return 0;
}

int phx_random_hex(double xyz[8][3], phx_rng *rng, phx_random_mode mode) {
  double m[3][3];
  switch (mode) {
  case PHX_RANDOM_CUBE:
    for (int v = 0; v < 8; ++v)
      for (int i = 0; i < 3; ++i) xyz[v][i] = phx_rng_uniform(rng);
    return PHX_OK;
  case PHX_RANDOM_PERTURBED: {
    static const double c[3] = {0.5, 0.5, 0.5};
    for (int v = 0; v < 8; ++v)
      for (int i = 0; i < 3; ++i) xyz[v][i] = unit_cube[v][i] + 0.15 * phx_rng_normal(rng);
    random_rotation(m, rng);
    rotate_about(xyz, m, c);
    return PHX_OK;
  }
  case PHX_RANDOM_PLANAR: {
    if (!planar_hex(xyz, rng)) return PHX_E_INVALID;
    random_rotation(m, rng);
    const double c[3] = {0, 0, 0};
    rotate_about(xyz, m, c);
    return PHX_OK;
  }
  }
  return PHX_E_INVALID;
}
