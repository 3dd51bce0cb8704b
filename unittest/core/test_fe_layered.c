/* Per-element materials (demfem_fe_set_materials, demfem_wfe_set_materials).
 *
 * 1. A column in uniaxial strain (u_x = 0 and phi = 0 everywhere, u_y = 0 at
 *    the bottom, traction -p on the top) whose P-wave modulus
 *    M = lambda + 2 mu + kappa varies from element row to element row.  The
 *    exact solution is piecewise linear, u_y(y) = -p int_0^y dy'/M(y'), which
 *    linear elements reproduce at the nodes when every row has one material:
 *    the nodal error must be round-off.  Q4 and H8, two layers and a graded
 *    modulus (one material per row, M growing like depth^(1/3) as Hertz
 *    contacts under gravity would give).
 * 2. The weighted model with the same table: c = 1 equals the plain model's
 *    internal force, c = 1/2 half of it (the point-by-point kernel sees the
 *    element's material), the lumped mass sums to sum_e rho_e V_e and its
 *    rotational part to sum_e rho_e j_e V_e.
 * 3. The critical time step: rho / 4 in every element through the table
 *    halves it, exactly as a uniform material does.
 * 4. Bad tables: an index out of range, a material that is not positive
 *    definite (named by its index). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"
#include "demfem_test.h"
#include "demfem_weighted_fe.h"

static const demfem_material BASE = {.lambda = 2.0, .mu = 1.0, .kappa = 0.5, .alpha = 0.1,
                                     .beta = 0.3, .gamma = 0.05, .rho = 2.0, .j = 0.1};
static const int NROW = 8;
static const double H = 4.0, P = 0.7;

/* the material of element row r: the moduli scaled by s_r */
static demfem_material scaled(double s)
{
  demfem_material m = BASE;
  m.lambda *= s, m.mu *= s, m.kappa *= s, m.alpha *= s, m.beta *= s, m.gamma *= s;
  return m;
}

static double row_scale(int layered, int r)
{
  if (layered) return r < NROW / 2 ? 1.0 : 4.0;
  double depth = H - (r + 0.5) * H / NROW; /* graded: M ~ depth^(1/3) */
  return cbrt(depth);
}

static void column(demfem_elem_type type, int layered)
{
  int dim = demfem_elem_dim(type), nd = demfem_ndof_per_node(dim);
  int32_t n[3] = {2, NROW, 1};
  double lo[3] = {0, 0, 0}, hi[3] = {1.0, H, 1.0};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  demfem_fe *fe = NULL;
  CHECK(demfem_mesh_create_box(type, n, lo, hi, NULL, &mesh, &err) == DEMFEM_OK);
  CHECK(demfem_fe_create(mesh, &BASE, &fe, &err) == DEMFEM_OK);
  if (!fe) return;
  int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const double *X = demfem_mesh_coords(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  int npe = demfem_elem_num_nodes(type);

  /* one material per element row, found from the element's centroid */
  demfem_material mats[8];
  for (int r = 0; r < NROW; ++r) mats[r] = scaled(row_scale(layered, r));
  int32_t *em = malloc(sizeof *em * ne);
  for (int32_t e = 0; e < ne; ++e) {
    double yc = 0;
    for (int a = 0; a < npe; ++a) yc += X[(size_t)conn[(size_t)e * npe + a] * dim + 1] / npe;
    em[e] = (int32_t)floor(yc / (H / NROW));
  }
  CHECK(demfem_fe_set_materials(fe, NROW, mats, em, &err) == DEMFEM_OK);

  int32_t *all = malloc(sizeof *all * nn);
  for (int32_t a = 0; a < nn; ++a) all[a] = a;
  for (int d = 0; d < nd; ++d)
    if (d != 1) CHECK(demfem_fe_fix_nodes(fe, nn, all, d, 0.0, &err) == DEMFEM_OK);
  CHECK(demfem_fe_fix_set(fe, "ylo", 1, 0.0, &err) == DEMFEM_OK);
  size_t ndofs = (size_t)nn * nd;
  double *F = calloc(ndofs, sizeof *F), *U = calloc(ndofs, sizeof *U);
  double t[3] = {0, -P, 0};
  CHECK(demfem_fe_face_load(fe, "yhi", t, NULL, 0.0, F, &err) == DEMFEM_OK);
  CHECK(demfem_fe_solve_static(fe, F, U, &err) == DEMFEM_OK);

  /* exact: -p sum over the rows below of h / M_r (+ the part of the current row) */
  double worst = 0, top = 0, h = H / NROW;
  for (int32_t a = 0; a < nn; ++a) {
    double y = X[(size_t)a * dim + 1], u = 0;
    for (int r = 0; r < NROW; ++r) {
      double part = fmin(fmax(y - r * h, 0.0), h);
      double M = mats[r].lambda + 2 * mats[r].mu + mats[r].kappa;
      u -= P * part / M;
    }
    worst = fmax(worst, fabs(U[(size_t)a * nd + 1] - u));
    top = fmax(top, fabs(u));
  }
  CHECK(worst <= 1e-12 * top);
  printf("  %s column, %s: top settlement %.6f, nodal error %.1e of it\n", demfem_elem_name(type),
         layered ? "two layers (M x 4 above)" : "graded M ~ depth^(1/3)", top, worst / top);

  /* the uniform model differs: the table is used */
  demfem_fe *fe1 = NULL;
  CHECK(demfem_fe_create(mesh, &BASE, &fe1, &err) == DEMFEM_OK);
  double *F1 = calloc(ndofs, sizeof *F1), *F2 = calloc(ndofs, sizeof *F2);
  CHECK(demfem_fe_internal_force(fe1, U, F1, NULL, &err) == DEMFEM_OK);
  CHECK(demfem_fe_internal_force(fe, U, F2, NULL, &err) == DEMFEM_OK);
  double diff = 0;
  for (size_t i = 0; i < ndofs; ++i) diff = fmax(diff, fabs(F1[i] - F2[i]));
  CHECK(diff > 1e-3 * P);
  demfem_fe_destroy(fe1);

  free(em), free(all), free(F), free(U), free(F1), free(F2);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

static double maxabs(const double *a, size_t n)
{
  double m = 0;
  for (size_t i = 0; i < n; ++i) m = fmax(m, fabs(a[i]));
  return m;
}

/* the weighted model and the time step with a per-element table */
static void weighted(demfem_elem_type type)
{
  int dim = demfem_elem_dim(type), nd = demfem_ndof_per_node(dim);
  int32_t n[3] = {3, 4, 2};
  double lo[3] = {0, 0, 0}, hi[3] = {3.0, 2.0, 1.0}, grade[3] = {1.5, 0.7, 1.2};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  demfem_fe *fe = NULL;
  demfem_wfe *W = NULL;
  CHECK(demfem_mesh_create_box(type, n, lo, hi, grade, &mesh, &err) == DEMFEM_OK);
  CHECK(demfem_fe_create(mesh, &BASE, &fe, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_create(mesh, &BASE, 2, &W, &err) == DEMFEM_OK);
  if (!fe || !W) return;
  int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  size_t ndofs = (size_t)nn * nd;

  /* a material per element: moduli, rho and j all different */
  demfem_material *mats = malloc(sizeof *mats * ne);
  int32_t *em = malloc(sizeof *em * ne);
  for (int32_t e = 0; e < ne; ++e) {
    mats[e] = scaled(1.0 + 0.37 * e);
    mats[e].rho = BASE.rho * (1.0 + 0.11 * (e % 5));
    mats[e].j = BASE.j * (1.0 + 0.05 * (e % 3));
    em[e] = ne - 1 - e; /* not the identity */
  }
  CHECK(demfem_fe_set_materials(fe, ne, mats, em, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_set_materials(W, ne, mats, em, &err) == DEMFEM_OK);

  double *U = malloc(ndofs * sizeof *U), *F0 = malloc(ndofs * sizeof *F0);
  double *F1 = malloc(ndofs * sizeof *F1), *M = malloc(ndofs * sizeof *M);
  for (size_t i = 0; i < ndofs; ++i) U[i] = sin(1.3 * i + 0.4);
  double e0, e1;
  CHECK(demfem_fe_internal_force(fe, U, F0, &e0, &err) == DEMFEM_OK);
  demfem_wfe_force(W, U, F1, &e1);
  double fs = maxabs(F0, ndofs), d_full = 0, d_half = 0;
  for (size_t i = 0; i < ndofs; ++i) d_full = fmax(d_full, fabs(F1[i] - F0[i]));
  CHECK(d_full <= 1e-13 * fs);
  CHECK_NEAR(e1, e0, 1e-12 * fabs(e0));
  int nq = demfem_wfe_num_qp(W);
  double *c = malloc(sizeof *c * (size_t)ne * nq);
  for (size_t i = 0; i < (size_t)ne * nq; ++i) c[i] = 0.5;
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  demfem_wfe_force(W, U, F1, NULL);
  for (size_t i = 0; i < ndofs; ++i) d_half = fmax(d_half, fabs(F1[i] - 0.5 * F0[i]));
  CHECK(d_half <= 1e-13 * fs);

  /* lumped mass at c = 1/2: half of sum_e rho_e V_e (element volumes from a unit body load) */
  demfem_wfe_lumped_mass(W, M);
  double mt = 0, mr = 0, mt_ref = 0, mr_ref = 0;
  for (int32_t a = 0; a < nn; ++a) mt += M[(size_t)a * nd], mr += M[(size_t)a * nd + nd - 1];
  const double *X = demfem_mesh_coords(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  int npe = demfem_elem_num_nodes(type);
  for (int32_t e = 0; e < ne; ++e) {
    /* box cells: the extents' product; T3 halves a cell along a diagonal and T4 cuts it in six
     * tets about the main diagonal, each spanning the whole cell */
    double ext[3] = {0, 0, 1}, mn[3] = {1e30, 1e30, 1e30}, mx[3] = {-1e30, -1e30, -1e30};
    for (int a = 0; a < npe; ++a)
      for (int d = 0; d < dim; ++d) {
        double x = X[(size_t)conn[(size_t)e * npe + a] * dim + d];
        mn[d] = fmin(mn[d], x), mx[d] = fmax(mx[d], x);
      }
    for (int d = 0; d < dim; ++d) ext[d] = mx[d] - mn[d];
    double V = ext[0] * ext[1] * ext[2] * (type == DEMFEM_T3 ? 0.5 : type == DEMFEM_T4 ? 1.0 / 6 : 1.0);
    const demfem_material *m = &mats[em[e]];
    mt_ref += 0.5 * m->rho * V, mr_ref += 0.5 * m->rho * m->j * V;
  }
  CHECK_NEAR(mt, mt_ref, 1e-12 * mt_ref);
  CHECK_NEAR(mr, mr_ref, 1e-12 * mr_ref);

  /* critical time step: rho / 4 everywhere through a table halves it */
  double dt0, dt1;
  demfem_fe *fe_u = NULL;
  CHECK(demfem_fe_create(mesh, &BASE, &fe_u, &err) == DEMFEM_OK);
  CHECK(demfem_fe_critical_dt(fe_u, DEMFEM_DT_BOUND, &dt0, &err) == DEMFEM_OK);
  demfem_material light = BASE;
  light.rho /= 4;
  int32_t *zero = calloc(ne, sizeof *zero);
  CHECK(demfem_fe_set_materials(fe_u, 1, &light, zero, &err) == DEMFEM_OK);
  CHECK(demfem_fe_critical_dt(fe_u, DEMFEM_DT_BOUND, &dt1, &err) == DEMFEM_OK);
  CHECK_NEAR(dt1, 0.5 * dt0, 1e-13 * dt0);
  const double dt_ratio = dt1 / dt0;

  /* bad tables */
  em[2] = ne;
  CHECK(demfem_fe_set_materials(fe, ne, mats, em, &err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err.message, "element 2 has material") != NULL);
  em[2] = 0;
  mats[1].kappa = -1.0;
  CHECK(demfem_wfe_set_materials(W, ne, mats, em, &err) == DEMFEM_ERR_MATERIAL);
  CHECK(strstr(err.message, "material 1:") != NULL && strstr(err.message, "kappa") != NULL);
  mats[1].kappa = BASE.kappa;
  mats[3].rho = 0.0; /* statics accept it, dynamics do not */
  CHECK(demfem_fe_set_materials(fe, ne, mats, em, &err) == DEMFEM_OK);
  CHECK(demfem_fe_critical_dt(fe, DEMFEM_DT_BOUND, &dt1, &err) == DEMFEM_ERR_MATERIAL);
  CHECK(strstr(err.message, "material 3:") != NULL && strstr(err.message, "rho") != NULL);
  printf("  %s: %d elements, one material each: |F_w - F| %.1e, |F_w(1/2) - F/2| %.1e of |F|; "
         "mass %.12g (exact %.12g); dt(rho/4)/dt %.15f\n",
         demfem_elem_name(type), (int)ne, d_full / fs, d_half / fs, mt, mt_ref, dt_ratio);

  free(mats), free(em), free(U), free(F0), free(F1), free(M), free(c), free(zero);
  demfem_fe_destroy(fe_u);
  demfem_wfe_destroy(W);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

int main(void)
{
  column(DEMFEM_Q4, 1);
  column(DEMFEM_Q4, 0);
  column(DEMFEM_H8, 1);
  column(DEMFEM_H8, 0);
  weighted(DEMFEM_T3);
  weighted(DEMFEM_Q4);
  weighted(DEMFEM_T4);
  weighted(DEMFEM_H8);
  return demfem_test_summary("test_fe_layered");
}
