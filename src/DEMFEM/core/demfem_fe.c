/* libdemfem: FE model, assembly, static and explicit solvers (see demfem_fe.h). */
#include "demfem_fe.h"
#include "demfem_threads.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

struct demfem_fe {
  const demfem_mesh *mesh;
  demfem_material_table mat;
  demfem_elem_type type;
  int dim, npe, nd, nqp;
  int32_t nn, ne;
  int64_t ndof;
  unsigned char *fixed;
  double *fixval;
};

demfem_code demfem_fe_create(const demfem_mesh *mesh, const demfem_material *mat,
                             demfem_fe **fe, demfem_error *err)
{
  if (!fe) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_fe_create: fe is NULL");
  *fe = NULL;
  if (!mesh || !mat) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_fe_create: NULL mesh or material");
  int dim = demfem_mesh_dim(mesh);
  demfem_code rc = demfem_material_check(mat, dim, 0, err);
  if (rc) return rc;
  demfem_fe *f = calloc(1, sizeof *f);
  if (!f) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  f->mesh = mesh;
  if (demfem_material_table_init(&f->mat, mat, err)) {
    free(f);
    return DEMFEM_ERR_ALLOC;
  }
  f->type = demfem_mesh_elem_type(mesh);
  f->dim = dim;
  f->npe = demfem_elem_num_nodes(f->type);
  f->nd = demfem_ndof_per_node(dim);
  f->nn = demfem_mesh_num_nodes(mesh);
  f->ne = demfem_mesh_num_elems(mesh);
  f->ndof = (int64_t)f->nn * f->nd;
  double qx[DEMFEM_MAX_QP * 3], qw[DEMFEM_MAX_QP];
  demfem_quadrature(f->type, 2, &f->nqp, qx, qw, NULL);
  f->fixed = calloc((size_t)f->ndof, 1);
  f->fixval = calloc((size_t)f->ndof, sizeof *f->fixval);
  if (!f->fixed || !f->fixval) {
    demfem_fe_destroy(f);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  *fe = f;
  return DEMFEM_OK;
}

void demfem_fe_destroy(demfem_fe *fe)
{
  if (!fe) return;
  free(fe->fixed);
  free(fe->fixval);
  demfem_material_table_free(&fe->mat);
  free(fe);
}

const demfem_mesh *demfem_fe_mesh(const demfem_fe *fe) { return fe->mesh; }
const demfem_material *demfem_fe_elem_material(const demfem_fe *fe, int32_t e)
{
  return demfem_material_of(&fe->mat, e);
}

demfem_code demfem_fe_set_materials(demfem_fe *fe, int32_t nmat, const demfem_material *mats,
                                    const int32_t *elem_mat, demfem_error *err)
{
  if (!fe) return demfem_error_set(err, DEMFEM_ERR_ARG, "set_materials: fe is NULL");
  return demfem_material_table_set(&fe->mat, nmat, mats, fe->ne, elem_mat, fe->dim, err);
}

/* every material of the model, checked for dynamics (rho, j > 0) */
static demfem_code check_mass(const demfem_fe *fe, demfem_error *err)
{
  for (int32_t i = 0; i < fe->mat.nmat; ++i) {
    demfem_code rc = demfem_material_check(&fe->mat.mats[i], fe->dim, 1, err);
    if (rc)
      return fe->mat.nmat == 1 ? rc : demfem_error_set(err, rc, "material %d: %s", (int)i, err ? err->message : "");
  }
  return DEMFEM_OK;
}
int demfem_fe_ndof_per_node(const demfem_fe *fe) { return fe->nd; }
int64_t demfem_fe_num_dofs(const demfem_fe *fe) { return fe->ndof; }
int demfem_fe_num_qp(const demfem_fe *fe) { return fe->nqp; }

/* ---------------------------------------------------------------- Dirichlet */

demfem_code demfem_fe_fix_nodes(demfem_fe *fe, int32_t n, const int32_t *nodes, int comp,
                                double value, demfem_error *err)
{
  if (!fe || (n > 0 && !nodes)) return demfem_error_set(err, DEMFEM_ERR_ARG, "fix_nodes: NULL argument");
  if (comp < 0 || comp >= fe->nd)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "fix_nodes: component %d out of range [0, %d)",
                            comp, fe->nd);
  if (!isfinite(value)) return demfem_error_set(err, DEMFEM_ERR_ARG, "fix_nodes: non-finite value");
  for (int32_t i = 0; i < n; ++i)
    if (nodes[i] < 0 || nodes[i] >= fe->nn)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "fix_nodes: node %d out of range", (int)nodes[i]);
  for (int32_t i = 0; i < n; ++i) {
    int64_t d = (int64_t)nodes[i] * fe->nd + comp;
    fe->fixed[d] = 1;
    fe->fixval[d] = value;
  }
  return DEMFEM_OK;
}

demfem_code demfem_fe_fix_set(demfem_fe *fe, const char *node_set, int comp, double value,
                              demfem_error *err)
{
  if (!fe) return demfem_error_set(err, DEMFEM_ERR_ARG, "fix_set: fe is NULL");
  int32_t n;
  const int32_t *nodes;
  demfem_code rc = demfem_mesh_node_set(fe->mesh, node_set, &n, &nodes, err);
  if (rc) return rc;
  return demfem_fe_fix_nodes(fe, n, nodes, comp, value, err);
}

void demfem_fe_clear_fixed(demfem_fe *fe)
{
  memset(fe->fixed, 0, (size_t)fe->ndof);
  memset(fe->fixval, 0, (size_t)fe->ndof * sizeof *fe->fixval);
}

const unsigned char *demfem_fe_fixed_mask(const demfem_fe *fe) { return fe->fixed; }
const double *demfem_fe_fixed_values(const demfem_fe *fe) { return fe->fixval; }

int64_t demfem_fe_num_fixed(const demfem_fe *fe)
{
  int64_t c = 0;
  for (int64_t d = 0; d < fe->ndof; ++d) c += fe->fixed[d] != 0;
  return c;
}

void demfem_fe_apply_fixed(const demfem_fe *fe, double *U)
{
  for (int64_t d = 0; d < fe->ndof; ++d)
    if (fe->fixed[d]) U[d] = fe->fixval[d];
}

/* ---------------------------------------------------------------- operators */

static void gather_x(const demfem_fe *fe, int32_t e, double *xe)
{
  const int32_t *c = demfem_mesh_connectivity(fe->mesh) + (size_t)e * fe->npe;
  const double *x = demfem_mesh_coords(fe->mesh);
  for (int a = 0; a < fe->npe; ++a)
    for (int d = 0; d < fe->dim; ++d) xe[a * fe->dim + d] = x[(size_t)c[a] * fe->dim + d];
}

static void gather_u(const demfem_fe *fe, int32_t e, const double *U, double *ue)
{
  const int32_t *c = demfem_mesh_connectivity(fe->mesh) + (size_t)e * fe->npe;
  for (int a = 0; a < fe->npe; ++a)
    for (int d = 0; d < fe->nd; ++d) ue[a * fe->nd + d] = U[(size_t)c[a] * fe->nd + d];
}

demfem_code demfem_fe_internal_force(const demfem_fe *fe, const double *U, double *F,
                                     double *energy, demfem_error *err)
{
  if (!fe || !U || !F) return demfem_error_set(err, DEMFEM_ERR_ARG, "internal_force: NULL argument");
  memset(F, 0, (size_t)fe->ndof * sizeof *F);
  demfem_elems_force(fe->type, fe->mat.mats, fe->mat.elem_mat, fe->ne, NULL, demfem_mesh_connectivity(fe->mesh),
                     demfem_mesh_coords(fe->mesh), U, F, energy);
  return DEMFEM_OK;
}

demfem_code demfem_fe_lumped_mass(const demfem_fe *fe, double *M, demfem_error *err)
{
  if (!fe || !M) return demfem_error_set(err, DEMFEM_ERR_ARG, "lumped_mass: NULL argument");
  memset(M, 0, (size_t)fe->ndof * sizeof *M);
  const int32_t *conn = demfem_mesh_connectivity(fe->mesh);
  double xe[DEMFEM_MAX_NPE * 3], ml[DEMFEM_MAX_NPE];
  for (int32_t e = 0; e < fe->ne; ++e) {
    gather_x(fe, e, xe);
    demfem_code rc = demfem_elem_mass(fe->type, xe, ml, NULL, err);
    if (rc) return demfem_error_set(err, rc, "element %d: %s", (int)e, err ? err->message : "");
    const demfem_material *mat = demfem_fe_elem_material(fe, e);
    for (int a = 0; a < fe->npe; ++a) {
      double *Ma = M + (size_t)conn[(size_t)e * fe->npe + a] * fe->nd;
      for (int d = 0; d < fe->nd; ++d) Ma[d] += ml[a] * mat->rho * (d < fe->dim ? 1.0 : mat->j);
    }
  }
  return DEMFEM_OK;
}

static void scatter_add(const demfem_fe *fe, int32_t e, const double *fe_, double *F)
{
  const int32_t *c = demfem_mesh_connectivity(fe->mesh) + (size_t)e * fe->npe;
  for (int a = 0; a < fe->npe; ++a)
    for (int d = 0; d < fe->nd; ++d) F[(size_t)c[a] * fe->nd + d] += fe_[a * fe->nd + d];
}

demfem_code demfem_fe_body_load(const demfem_fe *fe, const char *elem_set, const double *b,
                                const double *c, double *F, demfem_error *err)
{
  if (!fe || !F) return demfem_error_set(err, DEMFEM_ERR_ARG, "body_load: NULL argument");
  int32_t n = fe->ne;
  const int32_t *ids = NULL;
  if (elem_set) {
    demfem_code rc = demfem_mesh_elem_set(fe->mesh, elem_set, &n, &ids, err);
    if (rc) return rc;
  }
  double xe[DEMFEM_MAX_NPE * 3], fl[DEMFEM_MAX_ELEM_DOF];
  for (int32_t i = 0; i < n; ++i) {
    int32_t e = ids ? ids[i] : i;
    gather_x(fe, e, xe);
    memset(fl, 0, sizeof fl);
    demfem_code rc = demfem_elem_body_load(fe->type, xe, b, c, fl, err);
    if (rc) return rc;
    scatter_add(fe, e, fl, F);
  }
  return DEMFEM_OK;
}

demfem_code demfem_fe_face_load(const demfem_fe *fe, const char *face_set, const double *t,
                                const double *r, double pressure, double *F, demfem_error *err)
{
  if (!fe || !F || !face_set) return demfem_error_set(err, DEMFEM_ERR_ARG, "face_load: NULL argument");
  int32_t n;
  const int32_t *faces;
  demfem_code rc = demfem_mesh_face_set(fe->mesh, face_set, &n, &faces, err);
  if (rc) return rc;
  int npf = demfem_elem_face_num_nodes(fe->type);
  const double *x = demfem_mesh_coords(fe->mesh);
  double xf[4 * 3], ff[4 * 6];
  for (int32_t i = 0; i < n; ++i) {
    const int32_t *fc = faces + (size_t)i * npf;
    for (int a = 0; a < npf; ++a)
      for (int d = 0; d < fe->dim; ++d) xf[a * fe->dim + d] = x[(size_t)fc[a] * fe->dim + d];
    memset(ff, 0, sizeof ff);
    rc = demfem_face_load(fe->type, xf, t, r, pressure, ff, err);
    if (rc) return demfem_error_set(err, rc, "face set \"%s\", face %d: degenerate", face_set, (int)i);
    for (int a = 0; a < npf; ++a)
      for (int d = 0; d < fe->nd; ++d) F[(size_t)fc[a] * fe->nd + d] += ff[a * fe->nd + d];
  }
  return DEMFEM_OK;
}

/* Stress at the points of the quadrature rule of `order` (demfem_quadrature). */
static demfem_code stress_rule(const demfem_fe *fe, int order, const double *U, double *sig, double *m,
                               double *xq, demfem_error *err)
{
  if (!fe || !U) return demfem_error_set(err, DEMFEM_ERR_ARG, "stress: NULL argument");
  double qx[DEMFEM_MAX_QP * 3], qw[DEMFEM_MAX_QP], xe[DEMFEM_MAX_NPE * 3], ue[DEMFEM_MAX_ELEM_DOF];
  int nq;
  demfem_quadrature(fe->type, order, &nq, qx, qw, NULL);
  for (int32_t e = 0; e < fe->ne; ++e) {
    gather_x(fe, e, xe);
    gather_u(fe, e, U, ue);
    for (int q = 0; q < nq; ++q) {
      size_t k = (size_t)e * nq + q;
      demfem_code rc = demfem_elem_stress_at(fe->type, demfem_fe_elem_material(fe, e), xe, ue, qx + q * fe->dim,
                                             sig ? sig + 9 * k : NULL, m ? m + 9 * k : NULL, err);
      if (rc) return demfem_error_set(err, rc, "element %d: %s", (int)e, err ? err->message : "");
      if (xq) demfem_elem_geometry(fe->type, xe, qx + q * fe->dim, NULL, NULL, xq + fe->dim * k, NULL, NULL);
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_fe_stress_qp(const demfem_fe *fe, const double *U, double *sig, double *m,
                                double *xq, demfem_error *err)
{
  return stress_rule(fe, 2, U, sig, m, xq, err);
}

demfem_code demfem_fe_stress_centroid(const demfem_fe *fe, const double *U, double *sig, double *m,
                                      double *xc, demfem_error *err)
{
  return stress_rule(fe, 1, U, sig, m, xc, err);
}

demfem_code demfem_fe_stress_nodes(const demfem_fe *fe, const double *U, double *sig, double *m,
                                   demfem_error *err)
{
  if (!fe || !U) return demfem_error_set(err, DEMFEM_ERR_ARG, "stress_nodes: NULL argument");
  double *wsum = calloc((size_t)fe->nn, sizeof *wsum);
  if (!wsum) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  if (sig) memset(sig, 0, (size_t)fe->nn * 9 * sizeof *sig);
  if (m) memset(m, 0, (size_t)fe->nn * 9 * sizeof *m);
  double qx[DEMFEM_MAX_QP * 3], qw[DEMFEM_MAX_QP], xe[DEMFEM_MAX_NPE * 3], ue[DEMFEM_MAX_ELEM_DOF];
  int nq;
  demfem_quadrature(fe->type, 2, &nq, qx, qw, NULL);
  const int32_t *conn = demfem_mesh_connectivity(fe->mesh);
  demfem_code rc = DEMFEM_OK;
  for (int32_t e = 0; e < fe->ne && !rc; ++e) {
    gather_x(fe, e, xe);
    gather_u(fe, e, U, ue);
    for (int q = 0; q < nq && !rc; ++q) {
      double s[9], mm[9], N[DEMFEM_MAX_NPE], det;
      rc = demfem_elem_geometry(fe->type, xe, qx + q * fe->dim, N, NULL, NULL, &det, err);
      if (!rc) rc = demfem_elem_stress_at(fe->type, demfem_fe_elem_material(fe, e), xe, ue, qx + q * fe->dim, s, mm, err);
      if (rc) break;
      for (int a = 0; a < fe->npe; ++a) {
        int32_t node = conn[(size_t)e * fe->npe + a];
        double w = qw[q] * det * N[a];
        wsum[node] += w;
        for (int i = 0; i < 9; ++i) {
          if (sig) sig[(size_t)node * 9 + i] += w * s[i];
          if (m) m[(size_t)node * 9 + i] += w * mm[i];
        }
      }
    }
  }
  if (!rc)
    for (int32_t a = 0; a < fe->nn; ++a) {
      double iw = wsum[a] > 0 ? 1.0 / wsum[a] : 0.0;
      for (int i = 0; i < 9; ++i) {
        if (sig) sig[(size_t)a * 9 + i] *= iw;
        if (m) m[(size_t)a * 9 + i] *= iw;
      }
    }
  free(wsum);
  return rc;
}

/* ---------------------------------------------------------------- CSR */

void demfem_csr_destroy(demfem_csr *A)
{
  if (!A) return;
  free(A->rowptr);
  free(A->col);
  free(A->val);
  free(A);
}

void demfem_csr_matvec(const demfem_csr *A, const double *x, double *y)
{
  for (int64_t i = 0; i < A->n; ++i) {
    double s = 0;
    for (int64_t k = A->rowptr[i]; k < A->rowptr[i + 1]; ++k) s += A->val[k] * x[A->col[k]];
    y[i] = s;
  }
}

static int cmp_i32(const void *a, const void *b)
{
  int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
  return (x > y) - (x < y);
}

/* Sparsity of the DOF matrix: node graph through elements, nd x nd blocks. */
static demfem_code csr_pattern(const demfem_fe *fe, demfem_csr **out, demfem_error *err)
{
  const int32_t *conn = demfem_mesh_connectivity(fe->mesh);
  int32_t nn = fe->nn, ne = fe->ne, npe = fe->npe, nd = fe->nd;
  int64_t *n2e_ptr = calloc((size_t)nn + 1, sizeof *n2e_ptr);
  int32_t *n2e = malloc((size_t)ne * npe * sizeof *n2e);
  int64_t *nptr = calloc((size_t)nn + 1, sizeof *nptr);
  int32_t *mark = malloc((size_t)nn * sizeof *mark);
  demfem_csr *A = calloc(1, sizeof *A);
  int32_t *nbr = NULL, *buf = malloc((size_t)(64 * npe + 1) * sizeof *buf);
  demfem_code rc = DEMFEM_OK;
  if (!n2e_ptr || !n2e || !nptr || !mark || !A || !buf) goto oom;
  for (size_t k = 0; k < (size_t)ne * npe; ++k) n2e_ptr[conn[k] + 1]++;
  for (int32_t i = 0; i < nn; ++i) n2e_ptr[i + 1] += n2e_ptr[i];
  {
    int64_t *fill = malloc((size_t)nn * sizeof *fill);
    if (!fill) goto oom;
    memcpy(fill, n2e_ptr, (size_t)nn * sizeof *fill);
    for (int32_t e = 0; e < ne; ++e)
      for (int a = 0; a < npe; ++a) n2e[fill[conn[(size_t)e * npe + a]]++] = e;
    free(fill);
  }
  for (int32_t i = 0; i < nn; ++i) mark[i] = -1;
  /* pass 1: node degrees; pass 2: fill */
  for (int pass = 0; pass < 2; ++pass) {
    for (int32_t i = 0; i < nn; ++i) {
      int32_t cnt = 0;
      int64_t base = pass ? nptr[i] : 0;
      for (int64_t k = n2e_ptr[i]; k < n2e_ptr[i + 1]; ++k) {
        const int32_t *c = conn + (size_t)n2e[k] * npe;
        for (int a = 0; a < npe; ++a)
          if (mark[c[a]] != i) {
            mark[c[a]] = i;
            if (pass) nbr[base + cnt] = c[a];
            cnt++;
          }
      }
      if (pass)
        qsort(nbr + base, (size_t)cnt, sizeof *nbr, cmp_i32);
      else
        nptr[i + 1] = cnt;
    }
    if (!pass) {
      for (int32_t i = 0; i < nn; ++i) nptr[i + 1] += nptr[i];
      nbr = malloc((size_t)nptr[nn] * sizeof *nbr);
      if (!nbr) goto oom;
      for (int32_t i = 0; i < nn; ++i) mark[i] = -1;
    }
  }
  int64_t n = (int64_t)nn * nd, nnz = nptr[nn] * nd * nd;
  if (n > INT32_MAX || nnz > INT64_MAX / 2) {
    rc = demfem_error_set(err, DEMFEM_ERR_UNSUPPORTED, "matrix too large (%lld DOFs)", (long long)n);
    goto done;
  }
  A->n = n;
  A->rowptr = malloc(((size_t)n + 1) * sizeof *A->rowptr);
  A->col = malloc((size_t)nnz * sizeof *A->col);
  A->val = calloc((size_t)nnz, sizeof *A->val);
  if (!A->rowptr || !A->col || !A->val) goto oom;
  A->rowptr[0] = 0;
  for (int32_t i = 0; i < nn; ++i) {
    int64_t deg = nptr[i + 1] - nptr[i];
    for (int c = 0; c < nd; ++c) {
      int64_t r = (int64_t)i * nd + c, p = A->rowptr[r];
      for (int64_t k = 0; k < deg; ++k)
        for (int d = 0; d < nd; ++d) A->col[p + k * nd + d] = (int32_t)((int64_t)nbr[nptr[i] + k] * nd + d);
      A->rowptr[r + 1] = p + deg * nd;
    }
  }
  goto done;
oom:
  rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "assembly: out of memory");
done:
  free(n2e_ptr);
  free(n2e);
  free(nptr);
  free(mark);
  free(nbr);
  free(buf);
  if (rc) {
    demfem_csr_destroy(A);
    A = NULL;
  }
  *out = A;
  return rc;
}

/* position of column j in row i (columns sorted) */
static int64_t csr_find(const demfem_csr *A, int64_t i, int32_t j)
{
  int64_t lo = A->rowptr[i], hi = A->rowptr[i + 1] - 1;
  while (lo <= hi) {
    int64_t mid = (lo + hi) / 2;
    if (A->col[mid] < j)
      lo = mid + 1;
    else if (A->col[mid] > j)
      hi = mid - 1;
    else
      return mid;
  }
  return -1;
}

static demfem_code assemble(const demfem_fe *fe, int mass, demfem_csr **out, demfem_error *err)
{
  if (!fe || !out) return demfem_error_set(err, DEMFEM_ERR_ARG, "assemble: NULL argument");
  demfem_csr *A;
  demfem_code rc = csr_pattern(fe, &A, err);
  if (rc) return rc;
  int nde = fe->npe * fe->nd;
  double *Ke = malloc((size_t)nde * nde * sizeof *Ke), xe[DEMFEM_MAX_NPE * 3];
  double mc[DEMFEM_MAX_NPE * DEMFEM_MAX_NPE];
  if (!Ke) {
    demfem_csr_destroy(A);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  const int32_t *conn = demfem_mesh_connectivity(fe->mesh);
  for (int32_t e = 0; e < fe->ne && !rc; ++e) {
    gather_x(fe, e, xe);
    const demfem_material *mat = demfem_fe_elem_material(fe, e);
    if (mass) {
      rc = demfem_elem_mass(fe->type, xe, NULL, mc, err);
      if (!rc) {
        memset(Ke, 0, (size_t)nde * nde * sizeof *Ke);
        for (int a = 0; a < fe->npe; ++a)
          for (int b = 0; b < fe->npe; ++b)
            for (int d = 0; d < fe->nd; ++d)
              Ke[(size_t)(a * fe->nd + d) * nde + b * fe->nd + d] =
                  mc[a * fe->npe + b] * mat->rho * (d < fe->dim ? 1.0 : mat->j);
      }
    } else {
      rc = demfem_elem_stiffness(fe->type, mat, xe, Ke, err);
    }
    if (rc) {
      rc = demfem_error_set(err, rc, "element %d: %s", (int)e, err ? err->message : "");
      break;
    }
    const int32_t *c = conn + (size_t)e * fe->npe;
    for (int a = 0; a < fe->npe; ++a)
      for (int d = 0; d < fe->nd; ++d) {
        int64_t row = (int64_t)c[a] * fe->nd + d;
        /* the nd columns of one node are contiguous in the row */
        for (int b = 0; b < fe->npe; ++b) {
          int64_t p = csr_find(A, row, (int32_t)((int64_t)c[b] * fe->nd));
          const double *k = Ke + (size_t)(a * fe->nd + d) * nde + b * fe->nd;
          for (int d2 = 0; d2 < fe->nd; ++d2) A->val[p + d2] += k[d2];
        }
      }
  }
  free(Ke);
  if (rc) {
    demfem_csr_destroy(A);
    return rc;
  }
  *out = A;
  return DEMFEM_OK;
}

demfem_code demfem_fe_assemble_stiffness(const demfem_fe *fe, demfem_csr **K, demfem_error *err)
{
  return assemble(fe, 0, K, err);
}

demfem_code demfem_fe_assemble_mass(const demfem_fe *fe, demfem_csr **M, demfem_error *err)
{
  return assemble(fe, 1, M, err);
}

/* ---------------------------------------------------------------- static solve */

demfem_code demfem_fe_solve_static(const demfem_fe *fe, const double *F_ext, double *U,
                                   demfem_error *err)
{
  if (!fe || !U) return demfem_error_set(err, DEMFEM_ERR_ARG, "solve_static: NULL argument");
  demfem_csr *K = NULL;
  demfem_code rc = demfem_fe_assemble_stiffness(fe, &K, err);
  if (rc) return rc;
  demfem_threads_guard threads = demfem_threads_serial_begin();
  int64_t n = fe->ndof, nf = 0;
  int32_t *map = malloc((size_t)n * sizeof *map);
  double *b = NULL, *scale = NULL, *up = malloc((size_t)n * sizeof *up);
  cholmod_common cm;
  cholmod_sparse *A = NULL;
  cholmod_factor *L = NULL;
  cholmod_dense *B = NULL, *X = NULL;
  int started = 0;
  if (!map || !up) goto oom;
  for (int64_t d = 0; d < n; ++d) {
    map[d] = fe->fixed[d] ? -1 : (int32_t)nf++;
    up[d] = fe->fixed[d] ? fe->fixval[d] : 0.0;
  }
  if (nf == 0) {
    memcpy(U, up, (size_t)n * sizeof *U);
    goto done;
  }
  b = malloc((size_t)nf * sizeof *b);
  scale = malloc((size_t)nf * sizeof *scale);
  if (!b || !scale) goto oom;
  /* b_f = F_f - K_fp u_p; diagonal scaling s = diag(K_ff)^-1/2 */
  int64_t nnz = 0;
  for (int64_t i = 0; i < n; ++i) {
    if (map[i] < 0) continue;
    double s = F_ext ? F_ext[i] : 0.0, diag = 0;
    for (int64_t k = K->rowptr[i]; k < K->rowptr[i + 1]; ++k) {
      int32_t j = K->col[k];
      if (map[j] < 0)
        s -= K->val[k] * up[j];
      else if (j >= i)
        nnz++;
      if (j == i) diag = K->val[k];
    }
    if (!(diag > 0)) {
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                            "singular system: DOF %lld (node %lld, component %d) has no stiffness "
                            "(K_ii = %g)",
                            (long long)i, (long long)(i / fe->nd), (int)(i % fe->nd), diag);
      goto done;
    }
    b[map[i]] = s;
    scale[map[i]] = 1.0 / sqrt(diag);
  }
  cholmod_start(&cm);
  started = 1;
  cm.print = 0;
  cm.error_handler = NULL;
  /* upper triangle, compressed column (= CSR of the lower triangle of a symmetric matrix) */
  A = cholmod_allocate_sparse((size_t)nf, (size_t)nf, (size_t)nnz, 1, 1, 1, CHOLMOD_REAL, &cm);
  if (!A) goto oom;
  {
    int *Ap = A->p, *Ai = A->i;
    double *Ax = A->x;
    int64_t p = 0;
    /* column j of the upper triangle = row j's entries with col <= j (symmetry) */
    for (int64_t i = 0; i < n; ++i) {
      if (map[i] < 0) continue;
      Ap[map[i]] = (int)p;
      for (int64_t k = K->rowptr[i]; k < K->rowptr[i + 1]; ++k) {
        int32_t j = K->col[k];
        if (map[j] < 0 || j > i) continue;
        Ai[p] = map[j];
        Ax[p] = K->val[k] * scale[map[i]] * scale[map[j]];
        p++;
      }
    }
    Ap[nf] = (int)p;
  }
  demfem_csr_destroy(K);
  K = NULL;
  L = cholmod_analyze(A, &cm);
  if (!L) {
    rc = demfem_error_set(err, cm.status == CHOLMOD_OUT_OF_MEMORY ? DEMFEM_ERR_ALLOC : DEMFEM_ERR_INTERNAL,
                          "CHOLMOD analyze failed (status %d)", cm.status);
    goto done;
  }
  cholmod_factorize(A, L, &cm);
  if (cm.status == CHOLMOD_NOT_POSDEF || L->minor < L->n) {
    rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                          "singular or indefinite system: non-positive pivot at column %d of %lld "
                          "free DOFs (missing Dirichlet conditions?)",
                          (int)L->minor, (long long)nf);
    goto done;
  }
  if (cm.status < CHOLMOD_OK) {
    rc = demfem_error_set(err, cm.status == CHOLMOD_OUT_OF_MEMORY ? DEMFEM_ERR_ALLOC : DEMFEM_ERR_INTERNAL,
                          "CHOLMOD factorize failed (status %d)", cm.status);
    goto done;
  }
  {
    double rcond = cholmod_rcond(L, &cm);
    /* the scaled matrix has unit diagonal; a rigid mode leaves a pivot at
     * round-off level (~1e-16), a well-posed FE system stays far above 1e-12 */
    if (!(rcond > 1e-12)) {
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                            "singular system: reciprocal pivot ratio %.3g < 1e-12 (rigid-body "
                            "mode? missing Dirichlet conditions)",
                            rcond);
      goto done;
    }
  }
  B = cholmod_allocate_dense((size_t)nf, 1, (size_t)nf, CHOLMOD_REAL, &cm);
  if (!B) goto oom;
  for (int64_t i = 0; i < nf; ++i) ((double *)B->x)[i] = b[i] * scale[i];
  X = cholmod_solve(CHOLMOD_A, L, B, &cm);
  if (!X) {
    rc = demfem_error_set(err, DEMFEM_ERR_INTERNAL, "CHOLMOD solve failed (status %d)", cm.status);
    goto done;
  }
  for (int64_t d = 0; d < n; ++d)
    U[d] = map[d] < 0 ? up[d] : ((double *)X->x)[map[d]] * scale[map[d]];
  goto done;
oom:
  rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "static solve: out of memory");
done:
  if (started) {
    cholmod_free_dense(&X, &cm);
    cholmod_free_dense(&B, &cm);
    cholmod_free_factor(&L, &cm);
    cholmod_free_sparse(&A, &cm);
    cholmod_finish(&cm);
  }
  demfem_csr_destroy(K);
  free(map);
  free(b);
  free(scale);
  free(up);
  demfem_threads_serial_end(threads);
  return rc;
}

/* ---------------------------------------------------------------- critical dt */

demfem_code demfem_fe_critical_dt(const demfem_fe *fe, demfem_dt_method method, double *dt,
                                  demfem_error *err)
{
  if (!fe || !dt) return demfem_error_set(err, DEMFEM_ERR_ARG, "critical_dt: NULL argument");
  demfem_code rc = check_mass(fe, err);
  if (rc) return rc;
  int64_t n = fe->ndof;
  double *M = malloc((size_t)n * sizeof *M);
  double *x = malloc((size_t)n * sizeof *x), *y = malloc((size_t)n * sizeof *y);
  if (!M || !x || !y) {
    free(M), free(x), free(y);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  rc = demfem_fe_lumped_mass(fe, M, err);
  double lam = 0;
  if (!rc && method == DEMFEM_DT_POWER) {
    /* power iteration on the symmetric M^-1/2 K M^-1/2 over free DOFs;
     * deterministic start with all frequencies present */
    double nrm = 0;
    for (int64_t i = 0; i < n; ++i) {
      x[i] = fe->fixed[i] ? 0.0 : sin(12.9898 * (double)i + 78.233) + 0.1;
      nrm += x[i] * x[i];
    }
    double prev = 0;
    for (int it = 0; it < 2000 && nrm > 0; ++it) {
      nrm = 1 / sqrt(nrm);
      for (int64_t i = 0; i < n; ++i) x[i] *= nrm;
      for (int64_t i = 0; i < n; ++i) y[i] = x[i] / sqrt(M[i]);
      demfem_fe_internal_force(fe, y, x, NULL, NULL);
      double r = 0;
      nrm = 0;
      for (int64_t i = 0; i < n; ++i) {
        double z = fe->fixed[i] ? 0.0 : x[i] / sqrt(M[i]);
        r += z * y[i] * sqrt(M[i]); /* Rayleigh quotient with unit previous vector */
        x[i] = z;
        nrm += z * z;
      }
      lam = r;
      if (it > 20 && fabs(lam - prev) <= 1e-10 * lam) break;
      prev = lam;
    }
  } else if (!rc) {
    /* Gershgorin: lambda_max <= max_i sum_j |K_ij| / sqrt(M_i M_j), with
     * |K_ij| <= sum_e |K^e_ij| (row sums accumulated element by element) */
    int nde = fe->npe * fe->nd;
    double *Ke = malloc((size_t)nde * nde * sizeof *Ke), xe[DEMFEM_MAX_NPE * 3];
    const int32_t *conn = demfem_mesh_connectivity(fe->mesh);
    if (!Ke) rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
    memset(y, 0, (size_t)n * sizeof *y);
    for (int32_t e = 0; e < fe->ne && !rc; ++e) {
      gather_x(fe, e, xe);
      rc = demfem_elem_stiffness(fe->type, demfem_fe_elem_material(fe, e), xe, Ke, err);
      const int32_t *c = conn + (size_t)e * fe->npe;
      for (int i = 0; i < nde && !rc; ++i) {
        int64_t gi = (int64_t)c[i / fe->nd] * fe->nd + i % fe->nd;
        if (fe->fixed[gi]) continue;
        for (int j = 0; j < nde; ++j) {
          int64_t gj = (int64_t)c[j / fe->nd] * fe->nd + j % fe->nd;
          if (!fe->fixed[gj]) y[gi] += fabs(Ke[(size_t)i * nde + j]) / sqrt(M[gi] * M[gj]);
        }
      }
    }
    free(Ke);
    for (int64_t i = 0; i < n; ++i) lam = fmax(lam, y[i]);
  }
  free(M), free(x), free(y);
  if (rc) return rc;
  if (!(lam > 0)) return demfem_error_set(err, DEMFEM_ERR_SINGULAR, "critical_dt: no stiffness on free DOFs");
  *dt = 2.0 / sqrt(lam);
  return DEMFEM_OK;
}

/* ---------------------------------------------------------------- dynamics */

struct demfem_dyn {
  const demfem_fe *fe;
  double dt, a, t;
  double *u, *v, *f, *fint, *fext, *m, *im;
  double strain;
};

demfem_code demfem_dyn_create(const demfem_fe *fe, double dt, double damping, demfem_dyn **dyn,
                              demfem_error *err)
{
  if (!dyn) return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_create: dyn is NULL");
  *dyn = NULL;
  if (!fe) return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_create: fe is NULL");
  if (!(dt > 0) || !(damping >= 0) || !isfinite(dt) || !isfinite(damping))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_create: need dt > 0 and damping >= 0 (got %g, %g)",
                            dt, damping);
  demfem_code rc = check_mass(fe, err);
  if (rc) return rc;
  demfem_dyn *d = calloc(1, sizeof *d);
  if (!d) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  size_t n = (size_t)fe->ndof;
  d->fe = fe;
  d->dt = dt;
  d->a = damping;
  d->u = calloc(n, sizeof(double));
  d->v = calloc(n, sizeof(double));
  d->f = calloc(n, sizeof(double));
  d->fint = calloc(n, sizeof(double));
  d->fext = calloc(n, sizeof(double));
  d->m = calloc(n, sizeof(double));
  d->im = calloc(n, sizeof(double));
  if (!d->u || !d->v || !d->f || !d->fint || !d->fext || !d->m || !d->im) {
    demfem_dyn_destroy(d);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  rc = demfem_fe_lumped_mass(fe, d->m, err);
  if (rc) {
    demfem_dyn_destroy(d);
    return rc;
  }
  for (size_t i = 0; i < n; ++i) d->im[i] = (fe->fixed[i] || !(d->m[i] > 0)) ? 0.0 : 1.0 / d->m[i];
  demfem_fe_apply_fixed(fe, d->u);
  *dyn = d;
  return demfem_dyn_init(d, err);
}

void demfem_dyn_destroy(demfem_dyn *d)
{
  if (!d) return;
  free(d->u), free(d->v), free(d->f), free(d->fint), free(d->fext), free(d->m), free(d->im);
  free(d);
}

double *demfem_dyn_u(demfem_dyn *d) { return d->u; }
double *demfem_dyn_v(demfem_dyn *d) { return d->v; }
const double *demfem_dyn_mass(const demfem_dyn *d) { return d->m; }
double demfem_dyn_time(const demfem_dyn *d) { return d->t; }

demfem_code demfem_dyn_set_force(demfem_dyn *d, const double *F_ext, demfem_error *err)
{
  if (!d) return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_set_force: dyn is NULL");
  size_t n = (size_t)d->fe->ndof;
  if (F_ext)
    memcpy(d->fext, F_ext, n * sizeof(double));
  else
    memset(d->fext, 0, n * sizeof(double));
  return demfem_dyn_init(d, err);
}

static void dyn_forces(demfem_dyn *d)
{
  const demfem_fe *fe = d->fe;
  int64_t n = fe->ndof;
  memset(d->fint, 0, (size_t)n * sizeof(double));
  demfem_elems_force(fe->type, fe->mat.mats, fe->mat.elem_mat, fe->ne, NULL, demfem_mesh_connectivity(fe->mesh),
                     demfem_mesh_coords(fe->mesh), d->u, d->fint, &d->strain);
  for (int64_t i = 0; i < n; ++i) d->f[i] = d->fext[i] - d->fint[i];
}

demfem_code demfem_dyn_init(demfem_dyn *d, demfem_error *err)
{
  if (!d) return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_init: dyn is NULL");
  const demfem_fe *fe = d->fe;
  for (int64_t i = 0; i < fe->ndof; ++i)
    if (fe->fixed[i]) d->u[i] = fe->fixval[i], d->v[i] = 0;
  dyn_forces(d);
  return DEMFEM_OK;
}

demfem_code demfem_dyn_step(demfem_dyn *d, int64_t nsteps, demfem_error *err)
{
  if (!d || nsteps < 0) return demfem_error_set(err, DEMFEM_ERR_ARG, "dyn_step: invalid argument");
  const int64_t n = d->fe->ndof;
  const double h = 0.5 * d->dt, dt = d->dt, a = d->a, den = 1.0 / (1.0 + a * h);
  double *restrict u = d->u, *restrict v = d->v, *restrict f = d->f;
  const double *restrict im = d->im;
  for (int64_t s = 0; s < nsteps; ++s) {
    for (int64_t i = 0; i < n; ++i) {
      if (im[i] == 0) continue; /* prescribed DOF */
      v[i] += h * (f[i] * im[i] - a * v[i]);
      u[i] += dt * v[i];
    }
    dyn_forces(d);
    for (int64_t i = 0; i < n; ++i)
      if (im[i] != 0) v[i] = (v[i] + h * f[i] * im[i]) * den;
    d->t += dt;
  }
  for (int64_t i = 0; i < n; ++i)
    if (!isfinite(u[i]))
      return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "explicit dynamics diverged (DOF %lld not finite): dt %g above the "
                              "critical time step?",
                              (long long)i, d->dt);
  return DEMFEM_OK;
}

void demfem_dyn_energy(const demfem_dyn *d, double *kinetic, double *strain, double *external)
{
  double T = 0, P = 0;
  for (int64_t i = 0; i < d->fe->ndof; ++i) {
    T += 0.5 * d->m[i] * d->v[i] * d->v[i];
    P -= d->fext[i] * d->u[i];
  }
  if (kinetic) *kinetic = T;
  if (strain) *strain = d->strain;
  if (external) *external = P;
}

double demfem_dyn_residual(const demfem_dyn *d)
{
  double r = 0;
  for (int64_t i = 0; i < d->fe->ndof; ++i)
    if (d->im[i] != 0) r = fmax(r, fabs(d->f[i]));
  return r;
}
