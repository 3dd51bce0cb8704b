/* libdemfem: weighted (partition-of-unity) FE internal force and lumped mass.
 * See demfem_weighted_fe.h. */
#include "demfem_weighted_fe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_element.h"

struct demfem_wfe {
  const demfem_mesh *mesh;
  demfem_material_table mat;
  demfem_elem_type type;
  int dim, npe, nd, nq;
  int32_t ne, nn;
  double xi[DEMFEM_MAX_QP * 3], w[DEMFEM_MAX_QP];
  double *xq;       /* [ne][nq][dim] */
  double *c;        /* [ne][nq] */
  int32_t *full;    /* element lists by class */
  int32_t *blend;
  int32_t n_full, n_blend, n_empty;
};

static void gather_x(const demfem_wfe *W, int32_t e, double *xe)
{
  const int32_t *conn = demfem_mesh_connectivity(W->mesh) + (size_t)e * W->npe;
  const double *X = demfem_mesh_coords(W->mesh);
  for (int a = 0; a < W->npe; ++a)
    for (int i = 0; i < W->dim; ++i) xe[a * W->dim + i] = X[(size_t)conn[a] * W->dim + i];
}

static void classify(demfem_wfe *W)
{
  W->n_full = W->n_blend = W->n_empty = 0;
  for (int32_t e = 0; e < W->ne; ++e) {
    int all1 = 1, all0 = 1;
    for (int q = 0; q < W->nq; ++q) {
      double c = W->c[(size_t)e * W->nq + q];
      if (c != 1.0) all1 = 0;
      if (c != 0.0) all0 = 0;
    }
    if (all1)
      W->full[W->n_full++] = e;
    else if (all0)
      W->n_empty++;
    else
      W->blend[W->n_blend++] = e;
  }
}

demfem_code demfem_wfe_create(const demfem_mesh *mesh, const demfem_material *mat, int order,
                              demfem_wfe **wfe, demfem_error *err)
{
  if (!wfe) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_create: NULL output");
  *wfe = NULL;
  if (!mesh || !mat) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_create: NULL argument");
  demfem_wfe *W = calloc(1, sizeof *W);
  if (!W) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "wfe_create: out of memory");
  W->mesh = mesh;
  if (demfem_material_table_init(&W->mat, mat, err)) {
    free(W);
    return DEMFEM_ERR_ALLOC;
  }
  W->type = demfem_mesh_elem_type(mesh);
  W->dim = demfem_mesh_dim(mesh);
  W->npe = demfem_elem_num_nodes(W->type);
  W->nd = demfem_ndof_per_node(W->dim);
  W->ne = demfem_mesh_num_elems(mesh);
  W->nn = demfem_mesh_num_nodes(mesh);
  demfem_code rc = demfem_quadrature(W->type, order, &W->nq, W->xi, W->w, err);
  if (rc) {
    demfem_wfe_destroy(W);
    return rc;
  }
  size_t ne = (size_t)W->ne;
  W->xq = malloc((ne * W->nq * W->dim + 1) * sizeof *W->xq);
  W->c = malloc((ne * W->nq + 1) * sizeof *W->c);
  W->full = malloc((ne + 1) * sizeof *W->full);
  W->blend = malloc((ne + 1) * sizeof *W->blend);
  if (!W->xq || !W->c || !W->full || !W->blend) {
    demfem_wfe_destroy(W);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "wfe_create: out of memory");
  }
  double xe[DEMFEM_MAX_NPE * 3];
  for (int32_t e = 0; e < W->ne; ++e) {
    gather_x(W, e, xe);
    for (int q = 0; q < W->nq; ++q) {
      double det;
      rc = demfem_elem_geometry(W->type, xe, W->xi + q * W->dim, NULL, NULL,
                                W->xq + ((size_t)e * W->nq + q) * W->dim, &det, err);
      if (rc) {
        demfem_wfe_destroy(W);
        return demfem_error_set(err, rc, "wfe_create: element %d: Jacobian %g <= 0", (int)e, det);
      }
      W->c[(size_t)e * W->nq + q] = 1.0;
    }
  }
  classify(W);
  *wfe = W;
  return DEMFEM_OK;
}

void demfem_wfe_destroy(demfem_wfe *W)
{
  if (!W) return;
  free(W->xq);
  free(W->c);
  free(W->full);
  free(W->blend);
  demfem_material_table_free(&W->mat);
  free(W);
}

int demfem_wfe_num_qp(const demfem_wfe *W) { return W ? W->nq : 0; }
const double *demfem_wfe_qp_coords(const demfem_wfe *W) { return W ? W->xq : NULL; }

demfem_code demfem_wfe_set_weights(demfem_wfe *W, const double *c, demfem_error *err)
{
  if (!W || !c) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_set_weights: NULL argument");
  for (int32_t e = 0; e < W->ne; ++e)
    for (int q = 0; q < W->nq; ++q) {
      double v = c[(size_t)e * W->nq + q];
      if (!isfinite(v))
        return demfem_error_set(err, DEMFEM_ERR_ARG,
                                "wfe_set_weights: continuum weight %g at element %d point %d "
                                "is not finite",
                                v, (int)e, q);
    }
  memcpy(W->c, c, (size_t)W->ne * W->nq * sizeof *c);
  classify(W);
  return DEMFEM_OK;
}

void demfem_wfe_counts(const demfem_wfe *W, int32_t *n_full, int32_t *n_blended, int32_t *n_empty)
{
  if (n_full) *n_full = W->n_full;
  if (n_blended) *n_blended = W->n_blend;
  if (n_empty) *n_empty = W->n_empty;
}

/* f[npe][nd] += wd * B^T (s, m) at one point with shape functions N[npe] and
 * gradients dN[npe][dim]:
 *   f_a,l     += wd (dN_a,k s_kl)                           l < dim
 *   f_a,rot_l += wd (dN_a,j m_lj + N_a t_l),  t = -e_lmn s_mn
 * (in 2d only l = z), the weak form of demfem_element.c's kernels; s, m 3x3. */
static void add_BT_stress(const demfem_wfe *W, const double *N, const double *dN, const double *s,
                          const double *m, double wd, double *f)
{
  double t[3] = {s[7] - s[5], s[2] - s[6], s[3] - s[1]};
  const int dim = W->dim, nd = W->nd;
  for (int a = 0; a < W->npe; ++a) {
    const double *d = dN + a * dim;
    double *fa = f + a * nd;
    for (int l = 0; l < dim; ++l) {
      double v = 0;
      for (int k = 0; k < dim; ++k) v += d[k] * s[3 * k + l];
      fa[l] += wd * v;
    }
    if (dim == 2) {
      fa[2] += wd * (d[0] * m[6] + d[1] * m[7] + N[a] * t[2]);
    } else {
      for (int l = 0; l < 3; ++l)
        fa[3 + l] += wd * (d[0] * m[3 * l] + d[1] * m[3 * l + 1] + d[2] * m[3 * l + 2] +
                           N[a] * t[l]);
    }
  }
}

/* f += cw * B^T (sigma, m)(ue) at xi of one element */
static void qp_force_general(const demfem_wfe *W, const demfem_material *mat, const double *xe,
                             const double *ue, const double *xi, double cw, double *f)
{
  double N[DEMFEM_MAX_NPE], dN[DEMFEM_MAX_NPE * 3], det, s[9], m[9];
  demfem_elem_geometry(W->type, xe, xi, N, dN, NULL, &det, NULL);
  demfem_elem_stress_at(W->type, mat, xe, ue, xi, s, m, NULL);
  add_BT_stress(W, N, dN, s, m, cw * det, f);
}

void demfem_wfe_force(const demfem_wfe *W, const double *U, double *F, double *energy)
{
  const size_t ndofs = (size_t)W->nn * W->nd;
  memset(F, 0, ndofs * sizeof *F);
  const int32_t *conn = demfem_mesh_connectivity(W->mesh);
  if (W->n_full)
    demfem_elems_force(W->type, W->mat.mats, W->mat.elem_mat, W->n_full, W->full, conn,
                       demfem_mesh_coords(W->mesh), U, F, NULL);
  double xe[DEMFEM_MAX_NPE * 3], ue[DEMFEM_MAX_ELEM_DOF], fe[DEMFEM_MAX_ELEM_DOF];
  for (int32_t k = 0; k < W->n_blend; ++k) {
    int32_t e = W->blend[k];
    const int32_t *ce = conn + (size_t)e * W->npe;
    gather_x(W, e, xe);
    for (int a = 0; a < W->npe; ++a)
      for (int d = 0; d < W->nd; ++d) ue[a * W->nd + d] = U[(size_t)ce[a] * W->nd + d];
    memset(fe, 0, sizeof fe);
    for (int q = 0; q < W->nq; ++q) {
      double c = W->c[(size_t)e * W->nq + q];
      if (c != 0.0)
        qp_force_general(W, demfem_material_of(&W->mat, e), xe, ue, W->xi + q * W->dim, c * W->w[q], fe);
    }
    for (int a = 0; a < W->npe; ++a)
      for (int d = 0; d < W->nd; ++d) F[(size_t)ce[a] * W->nd + d] += fe[a * W->nd + d];
  }
  if (energy) {
    double en = 0;
    for (size_t i = 0; i < ndofs; ++i) en += U[i] * F[i];
    *energy = 0.5 * en;
  }
}

/* F += int (1 - w) N_a (b, k) dV, with b and k scaled by the element's rho and rho j when
 * per_mass (the lumped mass: a unit acceleration of every DOF) */
static void add_body_load(const demfem_wfe *W, const double *b, const double *k, int per_mass,
                          double *F)
{
  const int32_t *conn = demfem_mesh_connectivity(W->mesh);
  double xe[DEMFEM_MAX_NPE * 3], N[DEMFEM_MAX_NPE];
  for (int32_t e = 0; e < W->ne; ++e) {
    gather_x(W, e, xe);
    const int32_t *ce = conn + (size_t)e * W->npe;
    const demfem_material *mat = demfem_material_of(&W->mat, e);
    const double sb = per_mass ? mat->rho : 1.0, sk = per_mass ? mat->rho * mat->j : 1.0;
    for (int q = 0; q < W->nq; ++q) {
      double c = W->c[(size_t)e * W->nq + q], det;
      if (c == 0.0) continue;
      demfem_elem_geometry(W->type, xe, W->xi + q * W->dim, N, NULL, NULL, &det, NULL);
      double wd = c * W->w[q] * det;
      for (int a = 0; a < W->npe; ++a) {
        double *Fa = F + (size_t)ce[a] * W->nd;
        if (b)
          for (int i = 0; i < W->dim; ++i) Fa[i] += wd * N[a] * b[i] * sb;
        if (k)
          for (int i = 0; i < W->nd - W->dim; ++i) Fa[W->dim + i] += wd * N[a] * k[i] * sk;
      }
    }
  }
}

void demfem_wfe_lumped_mass(const demfem_wfe *W, double *M)
{
  memset(M, 0, (size_t)W->nn * W->nd * sizeof *M);
  const double one[3] = {1.0, 1.0, 1.0};
  add_body_load(W, one, one, 1, M);
}

demfem_code demfem_wfe_body_load(const demfem_wfe *W, const double *b, const double *k, double *F,
                                 demfem_error *err)
{
  if (!W || !F) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_body_load: NULL argument");
  add_body_load(W, b, k, 0, F);
  return DEMFEM_OK;
}

demfem_code demfem_wfe_set_materials(demfem_wfe *W, int32_t nmat, const demfem_material *mats,
                                     const int32_t *elem_mat, demfem_error *err)
{
  if (!W) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_set_materials: NULL object");
  return demfem_material_table_set(&W->mat, nmat, mats, W->ne, elem_mat, W->dim, err);
}

demfem_code demfem_wfe_prestress_force(const demfem_wfe *W, const double *sig0, double *F,
                                       demfem_error *err)
{
  if (!W || !sig0 || !F)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_prestress_force: NULL argument");
  const size_t n = (size_t)W->ne * W->nq * 9;
  for (size_t i = 0; i < n; ++i)
    if (!isfinite(sig0[i]))
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "wfe_prestress_force: initial stress component %d at element %d "
                              "point %d is not finite",
                              (int)(i % 9), (int)(i / 9 / W->nq), (int)(i / 9 % W->nq));
  const int32_t *conn = demfem_mesh_connectivity(W->mesh);
  const double zero[9] = {0};
  double xe[DEMFEM_MAX_NPE * 3], N[DEMFEM_MAX_NPE], dN[DEMFEM_MAX_NPE * 3];
  double fe[DEMFEM_MAX_ELEM_DOF];
  for (int32_t e = 0; e < W->ne; ++e) {
    gather_x(W, e, xe);
    const int32_t *ce = conn + (size_t)e * W->npe;
    memset(fe, 0, sizeof fe);
    for (int q = 0; q < W->nq; ++q) {
      double c = W->c[(size_t)e * W->nq + q], det;
      if (c == 0.0) continue;
      demfem_elem_geometry(W->type, xe, W->xi + q * W->dim, N, dN, NULL, &det, NULL);
      add_BT_stress(W, N, dN, sig0 + ((size_t)e * W->nq + q) * 9, zero, c * W->w[q] * det, fe);
    }
    for (int a = 0; a < W->npe; ++a)
      for (int d = 0; d < W->nd; ++d) F[(size_t)ce[a] * W->nd + d] += fe[a * W->nd + d];
  }
  return DEMFEM_OK;
}
