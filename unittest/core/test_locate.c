/* Point location: on distorted T3/Q4/T4/H8 meshes, points made from a known
 * (element, xi) are found in that element with that xi (checked by mapping
 * back with this file's own shape functions), points outside the domain
 * (beyond its faces, in a hole, far away, NaN) are DEMFEM_ERR_OUTSIDE. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_test.h"

/* deterministic pseudo-random numbers in [0, 1) */
static double rnd(uint64_t *s)
{
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

/* test-side shape functions (Gmsh node order, natural coordinates of demfem_locate.h) */
static int shape(demfem_elem_type t, const double *xi, double *N)
{
  switch (t) {
    case DEMFEM_T3:
      N[0] = 1 - xi[0] - xi[1], N[1] = xi[0], N[2] = xi[1];
      return 3;
    case DEMFEM_T4:
      N[0] = 1 - xi[0] - xi[1] - xi[2], N[1] = xi[0], N[2] = xi[1], N[3] = xi[2];
      return 4;
    case DEMFEM_Q4: {
      static const int s[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (int a = 0; a < 4; ++a) N[a] = 0.25 * (1 + s[a][0] * xi[0]) * (1 + s[a][1] * xi[1]);
      return 4;
    }
    case DEMFEM_H8: {
      static const int s[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                  {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
      for (int a = 0; a < 8; ++a)
        N[a] = 0.125 * (1 + s[a][0] * xi[0]) * (1 + s[a][1] * xi[1]) * (1 + s[a][2] * xi[2]);
      return 8;
    }
  }
  return 0;
}

static void map_point(const demfem_mesh *m, int32_t e, const double *xi, double *x)
{
  demfem_elem_type t = demfem_mesh_elem_type(m);
  int dim = demfem_mesh_dim(m);
  double N[8];
  int npe = shape(t, xi, N);
  const double *c = demfem_mesh_coords(m);
  const int32_t *cn = demfem_mesh_connectivity(m) + (size_t)e * npe;
  for (int i = 0; i < dim; ++i) {
    x[i] = 0;
    for (int a = 0; a < npe; ++a) x[i] += N[a] * c[(size_t)cn[a] * dim + i];
  }
}

/* random xi strictly inside the reference element (margin 0.05) */
static void random_xi(demfem_elem_type t, int dim, uint64_t *s, double *xi)
{
  if (t == DEMFEM_Q4 || t == DEMFEM_H8) {
    for (int i = 0; i < dim; ++i) xi[i] = -0.95 + 1.9 * rnd(s);
    return;
  }
  for (;;) {
    double sum = 0;
    for (int i = 0; i < dim; ++i) sum += (xi[i] = 0.05 + 0.9 * rnd(s));
    if (sum < 0.95) return;
  }
}

/* Box [0,1]^dim with n elements per axis, interior nodes moved randomly by up
 * to `amp` element sizes (boundary nodes stay, so the domain is the box). */
static demfem_mesh *distorted_box(demfem_elem_type t, int32_t n, double amp, uint64_t *s)
{
  int dim = demfem_elem_dim(t);
  int32_t nn[3] = {n, n, n};
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  demfem_mesh *box = NULL, *m = NULL;
  demfem_error err;
  CHECK(demfem_mesh_create_box(t, nn, lo, hi, NULL, &box, &err) == DEMFEM_OK);
  if (!box) return NULL;
  int32_t nnode = demfem_mesh_num_nodes(box), ne = demfem_mesh_num_elems(box);
  double *x = malloc((size_t)nnode * dim * sizeof *x);
  memcpy(x, demfem_mesh_coords(box), (size_t)nnode * dim * sizeof *x);
  for (int32_t i = 0; i < nnode; ++i) {
    int interior = 1;
    for (int d = 0; d < dim; ++d) interior &= x[i * dim + d] > 1e-12 && x[i * dim + d] < 1 - 1e-12;
    for (int d = 0; d < dim && interior; ++d) x[i * dim + d] += amp / n * (2 * rnd(s) - 1);
  }
  demfem_code rc = demfem_mesh_create(t, nnode, x, ne, demfem_mesh_connectivity(box), &m, &err);
  if (rc) fprintf(stderr, "distorted_box: %s\n", err.message);
  CHECK(rc == DEMFEM_OK);
  free(x);
  demfem_mesh_destroy(box);
  return m;
}

/* xi_tol: x = map(xi0) is rounded to ~eps |x|, so xi0 is known to ~eps |x| / h */
static void check_inside_points_tol(const demfem_mesh *m, const demfem_locator *L, uint64_t *s, int npts,
                                    double xi_tol)
{
  demfem_elem_type t = demfem_mesh_elem_type(m);
  int dim = demfem_mesh_dim(m);
  int bad_elem = 0, bad_xi = 0, bad_back = 0, bad_rc = 0;
  double maxerr = 0;
  for (int p = 0; p < npts; ++p) {
    int32_t e = (int32_t)(rnd(s) * demfem_mesh_num_elems(m));
    double xi0[3], x[3], xi[3] = {9, 9, 9}, xb[3];
    random_xi(t, dim, s, xi0);
    map_point(m, e, xi0, x);
    int32_t got = -1;
    demfem_error err;
    demfem_code rc = demfem_locate(L, x, &got, xi, &err);
    if (rc) {
      if (!bad_rc) fprintf(stderr, "locate %s: %s\n", demfem_elem_name(t), err.message);
      ++bad_rc;
      continue;
    }
    if (got != e) ++bad_elem;
    for (int i = 0; i < dim; ++i) {
      maxerr = fmax(maxerr, fabs(xi[i] - xi0[i]));
      if (fabs(xi[i] - xi0[i]) > xi_tol) ++bad_xi;
    }
    map_point(m, got, xi, xb);
    for (int i = 0; i < dim; ++i)
      if (fabs(xb[i] - x[i]) > 1e-12) ++bad_back;
  }
  if (bad_rc || bad_elem || bad_xi || bad_back)
    fprintf(stderr, "%s: %d errors, %d wrong elements, %d wrong xi (max err %.3g), %d bad map-back\n",
            demfem_elem_name(t), bad_rc, bad_elem, bad_xi, maxerr, bad_back);
  CHECK(bad_rc == 0);
  CHECK(bad_elem == 0);
  CHECK(bad_xi == 0);
  CHECK(bad_back == 0);
}

static void check_inside_points(const demfem_mesh *m, const demfem_locator *L, uint64_t *s, int npts)
{
  check_inside_points_tol(m, L, s, npts, 1e-10);
}

/* nodes (corners, shared by several elements) are found, xi maps back to them */
static void check_nodes(const demfem_mesh *m, const demfem_locator *L)
{
  int dim = demfem_mesh_dim(m);
  int bad = 0;
  const double *c = demfem_mesh_coords(m);
  for (int32_t i = 0; i < demfem_mesh_num_nodes(m); ++i) {
    int32_t e;
    double xi[3], xb[3];
    if (demfem_locate(L, c + (size_t)i * dim, &e, xi, NULL) != DEMFEM_OK) {
      ++bad;
      continue;
    }
    map_point(m, e, xi, xb);
    for (int d = 0; d < dim; ++d)
      if (fabs(xb[d] - c[(size_t)i * dim + d]) > 1e-12) ++bad;
  }
  if (bad) fprintf(stderr, "%s: %d nodes not located\n", demfem_elem_name(demfem_mesh_elem_type(m)), bad);
  CHECK(bad == 0);
}

/* points just beyond the faces of the box [0,1]^dim, and far away */
static void check_outside_box(const demfem_locator *L, int dim, uint64_t *s)
{
  int bad = 0;
  for (int p = 0; p < 400; ++p) {
    double x[3];
    for (int i = 0; i < dim; ++i) x[i] = rnd(s);
    int axis = p % dim;
    double off = (p / dim) % 2 ? 1e-7 : 0.3;
    x[axis] = (p / (2 * dim)) % 2 ? 1 + off : -off;
    int32_t e = 7;
    double xi[3];
    demfem_error err;
    if (demfem_locate(L, x, &e, xi, &err) != DEMFEM_ERR_OUTSIDE || e != -1) ++bad;
  }
  double far[3] = {1e30, -5, 2}, nan3[3] = {NAN, 0.5, 0.5};
  int32_t e;
  double xi[3];
  demfem_error err;
  CHECK(demfem_locate(L, far, &e, xi, &err) == DEMFEM_ERR_OUTSIDE);
  CHECK(strstr(err.message, "outside") != NULL);
  CHECK(demfem_locate(L, nan3, &e, xi, &err) == DEMFEM_ERR_OUTSIDE);
  /* within the tolerance of a face: inside */
  double near_face[3] = {0.5, 0.5, 0.5};
  near_face[0] = 1.0 + 1e-14;
  CHECK(demfem_locate(L, near_face, &e, xi, &err) == DEMFEM_OK);
  CHECK(bad == 0);
}

/* m with coordinates mapped to off + scale * x (a new mesh; m destroyed) */
static demfem_mesh *moved(demfem_mesh *m, double off, double scale)
{
  if (!m) return NULL;
  int dim = demfem_mesh_dim(m);
  int32_t nn = demfem_mesh_num_nodes(m);
  double *x = malloc((size_t)nn * dim * sizeof *x);
  for (size_t i = 0; i < (size_t)nn * dim; ++i) x[i] = off + scale * demfem_mesh_coords(m)[i];
  demfem_mesh *out = NULL;
  CHECK(demfem_mesh_create(demfem_mesh_elem_type(m), nn, x, demfem_mesh_num_elems(m),
                           demfem_mesh_connectivity(m), &out, NULL) == DEMFEM_OK);
  free(x);
  demfem_mesh_destroy(m);
  return out;
}

static void test_type(demfem_elem_type t, int32_t n, double amp)
{
  uint64_t s = 12345u + (uint64_t)t;
  demfem_mesh *m = distorted_box(t, n, amp, &s);
  if (!m) return;
  demfem_locator *L = NULL;
  demfem_error err;
  CHECK(demfem_locator_create(m, &L, &err) == DEMFEM_OK);
  if (L) {
    check_inside_points(m, L, &s, 2000);
    check_nodes(m, L);
    check_outside_box(L, demfem_mesh_dim(m), &s);
  }
  demfem_locator_destroy(L);
  demfem_mesh_destroy(m);
}

/* A strongly distorted Q4 and H8 (one element each, non-parallelogram faces):
 * Newton needs several iterations; xi is checked against the construction. */
static void test_single_distorted(void)
{
  {
    const double x[4][2] = {{0, 0}, {2, 0.3}, {1.2, 1.1}, {-0.3, 0.9}};
    const int32_t c[4] = {0, 1, 2, 3};
    demfem_mesh *m = NULL;
    CHECK(demfem_mesh_create(DEMFEM_Q4, 4, &x[0][0], 1, c, &m, NULL) == DEMFEM_OK);
    demfem_locator *L = NULL;
    CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
    uint64_t s = 7;
    if (L) {
      check_inside_points(m, L, &s, 500);
      /* reference-element corners and edge midpoints, exactly */
      for (int k = 0; k < 9; ++k) {
        double xi0[2] = {(double)(k % 3) - 1, (double)(k / 3) - 1}, p[2], xi[2];
        int32_t e;
        map_point(m, 0, xi0, p);
        CHECK(demfem_locate(L, p, &e, xi, NULL) == DEMFEM_OK);
        CHECK_NEAR(xi[0], xi0[0], 1e-12);
        CHECK_NEAR(xi[1], xi0[1], 1e-12);
      }
      /* just outside each edge (xi = +-(1 + 1e-6)) */
      for (int k = 0; k < 4; ++k) {
        double xi0[2] = {0.3, -0.2}, p[2], xi[2];
        xi0[k % 2] = k < 2 ? 1 + 1e-6 : -1 - 1e-6;
        int32_t e;
        map_point(m, 0, xi0, p);
        CHECK(demfem_locate(L, p, &e, xi, NULL) == DEMFEM_ERR_OUTSIDE);
      }
    }
    demfem_locator_destroy(L);
    demfem_mesh_destroy(m);
  }
  {
    const double x[8][3] = {{0, 0, 0},       {1.5, 0.1, 0.2}, {1.2, 1.3, -0.1}, {-0.2, 1, 0.1},
                            {0.1, -0.2, 1},  {1.1, 0, 1.4},   {1.4, 1.2, 1.1},  {0.2, 0.9, 0.8}};
    const int32_t c[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    demfem_mesh *m = NULL;
    demfem_error err;
    demfem_code rc = demfem_mesh_create(DEMFEM_H8, 8, &x[0][0], 1, c, &m, &err);
    if (rc) fprintf(stderr, "H8: %s\n", err.message);
    CHECK(rc == DEMFEM_OK);
    demfem_locator *L = NULL;
    CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
    uint64_t s = 8;
    if (L) {
      check_inside_points(m, L, &s, 500);
      for (int k = 0; k < 6; ++k) {
        double xi0[3] = {0.1, -0.3, 0.4}, p[3], xi[3];
        xi0[k % 3] = k < 3 ? 1 + 1e-6 : -1 - 1e-6;
        int32_t e;
        map_point(m, 0, xi0, p);
        CHECK(demfem_locate(L, p, &e, xi, NULL) == DEMFEM_ERR_OUTSIDE);
      }
    }
    demfem_locator_destroy(L);
    demfem_mesh_destroy(m);
  }
}

/* Small elements far from the origin (size 1e-3 at x ~ 1e3): Newton's
 * stopping test must allow for the rounding of the coordinates */
static void test_far_from_origin(void)
{
  static const demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  for (int k = 0; k < 4; ++k) {
    uint64_t s = 99u + (uint64_t)k;
    int32_t n = types[k] == DEMFEM_T3 || types[k] == DEMFEM_Q4 ? 20 : 6;
    demfem_mesh *m = moved(distorted_box(types[k], n, 0.1, &s), 1000.0, n * 1e-3);
    demfem_locator *L = NULL;
    CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
    /* |x| / h = 1e6: xi0 itself is uncertain by ~2e-10 */
    if (L) check_inside_points_tol(m, L, &s, 2000, 1e-8);
    demfem_locator_destroy(L);
    demfem_mesh_destroy(m);
  }
}

/* Thin elements (aspect ratio 1e4, ill-conditioned Jacobian): still found */
static void test_thin(void)
{
  const double xq[4][2] = {{0, 0}, {1, 0}, {1.1, 1e-4}, {0.05, 1.2e-4}};
  const double xh[8][3] = {{0, 0, 0},      {1, 0, 0},      {1.1, 1e-4, 0},      {0.05, 1.2e-4, 0},
                           {0, 0, 1.1e-4}, {1, 0, 1e-4},   {1.1, 1e-4, 1.3e-4}, {0.05, 1.2e-4, 0.9e-4}};
  const int32_t c[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int t = 0; t < 2; ++t) {
    demfem_mesh *m = NULL;
    demfem_error err;
    demfem_code rc = t ? demfem_mesh_create(DEMFEM_H8, 8, &xh[0][0], 1, c, &m, &err)
                       : demfem_mesh_create(DEMFEM_Q4, 4, &xq[0][0], 1, c, &m, &err);
    if (rc) fprintf(stderr, "thin: %s\n", err.message);
    CHECK(rc == DEMFEM_OK);
    demfem_locator *L = NULL;
    CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
    uint64_t s = 9;
    if (L) check_inside_points(m, L, &s, 500);
    demfem_locator_destroy(L);
    demfem_mesh_destroy(m);
  }
}

/* A 4x4 Q4 box without its 2x2 centre: points in the hole are outside. */
static void test_hole(void)
{
  int32_t n[2] = {4, 4};
  double lo[2] = {0, 0}, hi[2] = {4, 4};
  demfem_mesh *box = NULL, *m = NULL;
  CHECK(demfem_mesh_create_box(DEMFEM_Q4, n, lo, hi, NULL, &box, NULL) == DEMFEM_OK);
  if (!box) return;
  const int32_t *cn = demfem_mesh_connectivity(box);
  const double *c = demfem_mesh_coords(box);
  int32_t conn[16 * 4], ne = 0;
  for (int32_t e = 0; e < demfem_mesh_num_elems(box); ++e) {
    double cx = 0, cy = 0;
    for (int a = 0; a < 4; ++a) cx += c[2 * cn[4 * e + a]] / 4, cy += c[2 * cn[4 * e + a] + 1] / 4;
    if (cx > 1 && cx < 3 && cy > 1 && cy < 3) continue;
    memcpy(conn + 4 * ne++, cn + 4 * e, 4 * sizeof *conn);
  }
  CHECK(ne == 12);
  CHECK(demfem_mesh_create(DEMFEM_Q4, demfem_mesh_num_nodes(box), c, ne, conn, &m, NULL) == DEMFEM_OK);
  demfem_locator *L = NULL;
  CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
  if (L) {
    int32_t e;
    double xi[2];
    CHECK(demfem_locate(L, (const double[]){2.0, 2.0}, &e, xi, NULL) == DEMFEM_ERR_OUTSIDE);
    CHECK(demfem_locate(L, (const double[]){1.0 + 1e-6, 2.5}, &e, xi, NULL) == DEMFEM_ERR_OUTSIDE);
    CHECK(demfem_locate(L, (const double[]){1.0 - 1e-6, 2.5}, &e, xi, NULL) == DEMFEM_OK);
    CHECK_NEAR(xi[0], 1.0 - 2e-6, 1e-12); /* element [0,1]x[2,3]: xi0 = 2 (x - 0.5) */
    CHECK_NEAR(xi[1], 0.0, 1e-12);
    /* on the hole's edge: inside (tolerance), in an element touching it */
    CHECK(demfem_locate(L, (const double[]){1.0, 2.5}, &e, xi, NULL) == DEMFEM_OK);
    CHECK_NEAR(xi[0], 1.0, 1e-12);
  }
  demfem_locator_destroy(L);
  demfem_mesh_destroy(m);
  demfem_mesh_destroy(box);
}

/* batch interface: inside points as demfem_locate, outside ones -1 and counted */
static void test_points(void)
{
  int32_t n[2] = {3, 2};
  double lo[2] = {0, 0}, hi[2] = {3, 2};
  demfem_mesh *m = NULL;
  CHECK(demfem_mesh_create_box(DEMFEM_Q4, n, lo, hi, NULL, &m, NULL) == DEMFEM_OK);
  demfem_locator *L = NULL;
  CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
  if (!L) return;
  const double x[5][2] = {{0.5, 0.5}, {5, 5}, {2.75, 1.25}, {-0.1, 1}, {1.5, 1.0}};
  int32_t elem[5];
  double xi[5][2];
  int64_t nout = -1;
  demfem_error err;
  CHECK(demfem_locate_points(L, 5, &x[0][0], elem, &xi[0][0], &nout, &err) == DEMFEM_OK);
  CHECK(nout == 2);
  CHECK(elem[1] == -1 && elem[3] == -1);
  CHECK(xi[1][0] == 0 && xi[1][1] == 0);
  for (int p = 0; p < 5; ++p) {
    if (p == 1 || p == 3) continue;
    int32_t e;
    double t[2];
    CHECK(demfem_locate(L, x[p], &e, t, NULL) == DEMFEM_OK);
    CHECK(e == elem[p] && t[0] == xi[p][0] && t[1] == xi[p][1]);
  }
  /* unit elements: (2.75, 1.25) is at xi = (0.5, -0.5) of the element [2,3]x[1,2] */
  CHECK_NEAR(xi[2][0], 0.5, 1e-14);
  CHECK_NEAR(xi[2][1], -0.5, 1e-14);
  CHECK(demfem_locate_points(L, 0, NULL, NULL, NULL, &nout, &err) == DEMFEM_OK && nout == 0);
  CHECK(demfem_locate_points(L, -1, &x[0][0], elem, &xi[0][0], NULL, &err) == DEMFEM_ERR_ARG);
  demfem_locator_destroy(L);
  demfem_mesh_destroy(m);
}

static void test_args(void)
{
  demfem_locator *L = (demfem_locator *)&L;
  CHECK(demfem_locator_create(NULL, &L, NULL) == DEMFEM_ERR_ARG);
  CHECK(L == NULL);
  int32_t e;
  double xi[3], x[3] = {0, 0, 0};
  CHECK(demfem_locate(NULL, x, &e, xi, NULL) == DEMFEM_ERR_ARG);
  demfem_locator_destroy(NULL);
}

/* interpolation rows: on distorted meshes of every type, rows of random points are
 * the shape functions of the containing element, so they sum to one and reproduce a
 * linear field exactly (the element is isoparametric); a point outside is named */
static void test_rows(demfem_elem_type t)
{
  uint64_t s = 0x51ed2701u + (uint64_t)t;
  demfem_mesh *m = distorted_box(t, 4, 0.2, &s);
  demfem_locator *L = NULL;
  CHECK(m && demfem_locator_create(m, &L, NULL) == DEMFEM_OK);
  if (!L) return;
  const int dim = demfem_elem_dim(t), npe = demfem_elem_num_nodes(t);
  const int n = 200;
  const double *Y = demfem_mesh_coords(m);
  double *x = malloc((size_t)n * dim * sizeof *x), *val = malloc((size_t)n * npe * sizeof *val);
  int32_t *ptr = malloc((size_t)(n + 1) * sizeof *ptr), *col = malloc((size_t)n * npe * sizeof *col);
  for (int p = 0; p < n; ++p)
    for (int d = 0; d < dim; ++d) x[p * dim + d] = 0.02 + 0.96 * rnd(&s);
  demfem_error err;
  CHECK(demfem_locate_rows(L, n, x, ptr, col, val, &err) == DEMFEM_OK);
  const double g[3] = {0.7, -1.3, 2.1}, c0 = 0.4;
  double e_sum = 0.0, e_lin = 0.0;
  for (int p = 0; p < n; ++p) {
    CHECK(ptr[p + 1] - ptr[p] == npe);
    double sum = 0.0, u = 0.0, u_exact = c0;
    for (int k = ptr[p]; k < ptr[p + 1]; ++k) {
      double ua = c0;
      for (int d = 0; d < dim; ++d) ua += g[d] * Y[(size_t)col[k] * dim + d];
      sum += val[k];
      u += val[k] * ua;
    }
    for (int d = 0; d < dim; ++d) u_exact += g[d] * x[p * dim + d];
    e_sum = fmax(e_sum, fabs(sum - 1.0));
    e_lin = fmax(e_lin, fabs(u - u_exact));
  }
  printf("rows %s: %d points, |sum N - 1| = %.1e, |N u - u(x)| (linear u) = %.1e\n",
         demfem_elem_name(t), n, e_sum, e_lin);
  CHECK(e_sum < 1e-13);
  CHECK(e_lin < 1e-12);
  x[3 * dim] = 1.5; /* point 3 leaves the unit box */
  CHECK(demfem_locate_rows(L, n, x, ptr, col, val, &err) == DEMFEM_ERR_OUTSIDE);
  CHECK(strstr(err.message, "point 3:") != NULL);
  CHECK(demfem_locate_rows(L, 0, NULL, ptr, NULL, NULL, &err) == DEMFEM_OK && ptr[0] == 0);
  CHECK(demfem_locate_rows(L, -1, x, ptr, col, val, &err) == DEMFEM_ERR_ARG);
  free(x), free(val), free(ptr), free(col);
  demfem_locator_destroy(L);
  demfem_mesh_destroy(m);
}

/* demfem_locate_face_nodes: the nodes at a few natural points, then the property a
 * distributed location relies on, on a distorted mesh: for points at the corners, edge
 * midpoints, face centres and inside each element, every element that contains the point
 * (each element tried alone, as a mesh of its own) has all the face's nodes of the element
 * the locator finds, and no element of lower index contains it. */
static void test_face_nodes(demfem_elem_type t, double amp)
{
  const double tol = 1e-6;
  if (t == DEMFEM_Q4) {
    const double c[2] = {1, 1}, edge[2] = {1, 0.3}, in[2] = {0.2, -0.4}, near[2] = {1 - 1e-7, 0.3},
                 off[2] = {1 - 1e-5, 0.3};
    CHECK(demfem_locate_face_nodes(t, c, tol) == 1u << 2);
    CHECK(demfem_locate_face_nodes(t, edge, tol) == ((1u << 1) | (1u << 2)));
    CHECK(demfem_locate_face_nodes(t, near, tol) == ((1u << 1) | (1u << 2)));
    CHECK(demfem_locate_face_nodes(t, in, tol) == 0xFu);
    CHECK(demfem_locate_face_nodes(t, off, tol) == 0xFu);
  } else if (t == DEMFEM_T3) {
    const double v0[2] = {0, 0}, e12[2] = {0.5, 0.5}, e01[2] = {0.3, 0}, in[2] = {0.2, 0.3};
    CHECK(demfem_locate_face_nodes(t, v0, tol) == 1u);
    CHECK(demfem_locate_face_nodes(t, e12, tol) == 6u);
    CHECK(demfem_locate_face_nodes(t, e01, tol) == 3u);
    CHECK(demfem_locate_face_nodes(t, in, tol) == 7u);
  } else if (t == DEMFEM_H8) {
    const double c6[3] = {1, 1, 1}, f[3] = {0.1, 0.2, -1}, in[3] = {0, 0.5, -0.5};
    CHECK(demfem_locate_face_nodes(t, c6, tol) == 1u << 6);
    CHECK(demfem_locate_face_nodes(t, f, tol) == 0xFu);
    CHECK(demfem_locate_face_nodes(t, in, tol) == 0xFFu);
  } else {
    const double v3[3] = {0, 0, 1}, f123[3] = {0.2, 0.3, 0.5}, in[3] = {0.1, 0.2, 0.3};
    CHECK(demfem_locate_face_nodes(t, v3, tol) == 1u << 3);
    CHECK(demfem_locate_face_nodes(t, f123, tol) == 0xEu);
    CHECK(demfem_locate_face_nodes(t, in, tol) == 0xFu);
  }

  uint64_t s = 99 + (uint64_t)t;
  demfem_mesh *m = distorted_box(t, 3, amp, &s);
  if (!m) return;
  const int dim = demfem_mesh_dim(m), npe = demfem_elem_num_nodes(t);
  const int32_t ne = demfem_mesh_num_elems(m);
  const int32_t *conn = demfem_mesh_connectivity(m);
  const double *Y = demfem_mesh_coords(m);
  demfem_error err;
  demfem_locator *L = NULL;
  CHECK(demfem_locator_create(m, &L, &err) == DEMFEM_OK);
  /* each element alone */
  demfem_mesh **one = calloc((size_t)ne, sizeof *one);
  demfem_locator **lone = calloc((size_t)ne, sizeof *lone);
  const int32_t id[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int32_t e = 0; e < ne; ++e) {
    double x[8 * 3];
    for (int a = 0; a < npe; ++a) memcpy(x + a * dim, Y + (size_t)conn[(size_t)e * npe + a] * dim, dim * sizeof *x);
    CHECK(demfem_mesh_create(t, npe, x, 1, id, &one[e], &err) == DEMFEM_OK);
    CHECK(demfem_locator_create(one[e], &lone[e], &err) == DEMFEM_OK);
  }
  /* the natural points: corners, edge and face midpoints, centre (Q4/H8: xi in {-1, 0, 1}^dim;
   * T3/T4: barycentric combinations of the corners), and random inside points */
  int checked = 0, shared = 0, bad_face = 0, bad_lowest = 0, lost = 0;
  for (int32_t e = 0; e < ne; ++e) {
    double pts[40][3];
    int np = 0;
    if (t == DEMFEM_Q4 || t == DEMFEM_H8) {
      const int nk = (dim == 2) ? 9 : 27;
      for (int k = 0; k < nk; ++k) {
        pts[np][0] = k % 3 - 1.0, pts[np][1] = (k / 3) % 3 - 1.0, pts[np][2] = (k / 9) - 1.0;
        np++;
      }
    } else {
      const int nv = dim + 1;
      for (int mask = 1; mask < (1 << nv); ++mask) { /* the centroid of each subset of corners */
        int cnt = 0;
        double b[4] = {0, 0, 0, 0};
        for (int v = 0; v < nv; ++v)
          if (mask & (1 << v)) b[v] = 1.0, cnt++;
        for (int i = 0; i < dim; ++i) pts[np][i] = b[i + 1] / cnt;
        np++;
      }
    }
    for (int k = 0; k < 3; ++k) random_xi(t, dim, &s, pts[np++]);
    for (int p = 0; p < np; ++p) {
      double x[3] = {0, 0, 0}, xi[3];
      map_point(m, e, pts[p], x);
      int32_t e0;
      if (demfem_locate(L, x, &e0, xi, &err) != DEMFEM_OK) {
        lost++;
        continue;
      }
      const unsigned f = demfem_locate_face_nodes(t, xi, tol);
      int holders = 0;
      for (int32_t e1 = 0; e1 < ne; ++e1) {
        int32_t z;
        double xi1[3];
        if (demfem_locate(lone[e1], x, &z, xi1, &err) != DEMFEM_OK) continue;
        holders++;
        if (e1 < e0) bad_lowest++;
        for (int a = 0; a < npe; ++a) {
          if (!(f & (1u << a))) continue;
          int found = 0;
          for (int b = 0; b < npe; ++b) found |= conn[(size_t)e1 * npe + b] == conn[(size_t)e0 * npe + a];
          if (!found) bad_face++;
        }
      }
      checked++;
      if (holders > 1) shared++;
    }
  }
  printf("  %s: %d points, %d in more than one element\n", demfem_elem_name(t), checked, shared);
  CHECK(lost == 0);
  CHECK(bad_face == 0);
  CHECK(bad_lowest == 0);
  CHECK(shared > checked / 3); /* the corners, edges and faces are shared */
  for (int32_t e = 0; e < ne; ++e) {
    demfem_locator_destroy(lone[e]);
    demfem_mesh_destroy(one[e]);
  }
  free(lone);
  free(one);
  demfem_locator_destroy(L);
  demfem_mesh_destroy(m);
}

int main(void)
{
  test_face_nodes(DEMFEM_T3, 0.15);
  test_face_nodes(DEMFEM_Q4, 0.3);
  test_face_nodes(DEMFEM_T4, 0.1);
  test_face_nodes(DEMFEM_H8, 0.3);
  test_type(DEMFEM_T3, 12, 0.15);
  test_type(DEMFEM_Q4, 12, 0.3);
  test_type(DEMFEM_T4, 5, 0.1);
  test_type(DEMFEM_H8, 6, 0.3);
  test_single_distorted();
  test_thin();
  test_far_from_origin();
  test_hole();
  test_points();
  test_args();
  test_rows(DEMFEM_T3);
  test_rows(DEMFEM_Q4);
  test_rows(DEMFEM_T4);
  test_rows(DEMFEM_H8);
  return demfem_test_summary("test_locate");
}
