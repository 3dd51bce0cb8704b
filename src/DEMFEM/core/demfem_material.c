/* libdemfem: micropolar material checks (see demfem_material.h). */
#include "demfem_material.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static demfem_code fail(demfem_error *err, const char *cond, const char *expr, double v)
{
  return demfem_error_set(err, DEMFEM_ERR_MATERIAL,
                          "micropolar material not positive definite: %s violated (%s = %g)", cond,
                          expr, v);
}

demfem_code demfem_material_check(const demfem_material *m, int dim, int need_mass,
                                  demfem_error *err)
{
  if (!m) return demfem_error_set(err, DEMFEM_ERR_ARG, "material is NULL");
  if (dim != 2 && dim != 3)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "material check: dim = %d (must be 2 or 3)", dim);
  const double c[8] = {m->lambda, m->mu, m->kappa, m->alpha, m->beta, m->gamma, m->rho, m->j};
  for (int i = 0; i < 8; ++i)
    if (!isfinite(c[i]))
      return demfem_error_set(err, DEMFEM_ERR_MATERIAL, "material constant %d is not finite", i);
  if (dim == 3) {
    if (!(3 * m->lambda + 2 * m->mu + m->kappa > 0))
      return fail(err, "3*lambda+2*mu+kappa > 0", "3*lambda+2*mu+kappa",
                  3 * m->lambda + 2 * m->mu + m->kappa);
  } else {
    if (!(m->lambda + m->mu + 0.5 * m->kappa > 0))
      return fail(err, "lambda+mu+kappa/2 > 0 (plane-strain bulk)", "lambda+mu+kappa/2",
                  m->lambda + m->mu + 0.5 * m->kappa);
  }
  if (!(2 * m->mu + m->kappa > 0)) return fail(err, "2*mu+kappa > 0", "2*mu+kappa", 2 * m->mu + m->kappa);
  if (!(m->kappa > 0)) return fail(err, "kappa > 0", "kappa", m->kappa);
  if (dim == 3) {
    if (!(3 * m->alpha + m->beta + m->gamma > 0))
      return fail(err, "3*alpha+beta+gamma > 0", "3*alpha+beta+gamma",
                  3 * m->alpha + m->beta + m->gamma);
    if (!(m->beta + m->gamma > 0)) return fail(err, "beta+gamma > 0", "beta+gamma", m->beta + m->gamma);
    if (!(m->beta - m->gamma > 0)) return fail(err, "beta-gamma > 0", "beta-gamma", m->beta - m->gamma);
  } else {
    if (!(m->beta > 0)) return fail(err, "beta > 0 (plane-strain curvature modulus)", "beta", m->beta);
  }
  if (need_mass) {
    if (!(m->rho > 0)) return demfem_error_set(err, DEMFEM_ERR_MATERIAL, "density rho > 0 violated (rho = %g)", m->rho);
    if (!(m->j > 0)) return demfem_error_set(err, DEMFEM_ERR_MATERIAL, "microinertia j > 0 violated (j = %g)", m->j);
  }
  return DEMFEM_OK;
}

demfem_code demfem_material_check_table(int32_t nmat, const demfem_material *mats,
                                        int32_t num_elems, const int32_t *elem_mat, int dim,
                                        int need_mass, demfem_error *err)
{
  if (nmat < 1 || !mats || !elem_mat)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "material table: need nmat >= 1, materials and indices");
  for (int32_t i = 0; i < nmat; ++i) {
    demfem_code rc = demfem_material_check(&mats[i], dim, need_mass, err);
    if (rc) return demfem_error_set(err, rc, "material %d: %s", (int)i, err ? err->message : "");
  }
  for (int32_t e = 0; e < num_elems; ++e)
    if (elem_mat[e] < 0 || elem_mat[e] >= nmat)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "element %d has material %d (of %d)", (int)e,
                              (int)elem_mat[e], (int)nmat);
  return DEMFEM_OK;
}

demfem_code demfem_material_table_init(demfem_material_table *t, const demfem_material *mat,
                                       demfem_error *err)
{
  t->elem_mat = NULL;
  t->nmat = 1;
  if (!(t->mats = malloc(sizeof *t->mats)))
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "material table: out of memory");
  t->mats[0] = *mat;
  return DEMFEM_OK;
}

demfem_code demfem_material_table_set(demfem_material_table *t, int32_t nmat,
                                      const demfem_material *mats, int32_t num_elems,
                                      const int32_t *elem_mat, int dim, demfem_error *err)
{
  demfem_code rc = demfem_material_check_table(nmat, mats, num_elems, elem_mat, dim, 0, err);
  if (rc) return rc;
  demfem_material *m = malloc((size_t)nmat * sizeof *m);
  int32_t *em = malloc((size_t)num_elems * sizeof *em + 1);
  if (!m || !em) {
    free(m), free(em);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "material table: out of memory");
  }
  memcpy(m, mats, (size_t)nmat * sizeof *m);
  memcpy(em, elem_mat, (size_t)num_elems * sizeof *em);
  demfem_material_table_free(t);
  t->nmat = nmat, t->mats = m, t->elem_mat = em;
  return DEMFEM_OK;
}

void demfem_material_table_free(demfem_material_table *t)
{
  free(t->mats), free(t->elem_mat);
  t->mats = NULL, t->elem_mat = NULL, t->nmat = 0;
}

void demfem_material_from_forest(double lam_F, double mu_F, double muc_F, double alpha_F,
                                 double beta_F, double gamma_F, demfem_material *mat)
{
  mat->lambda = lam_F;
  mat->mu = mu_F - muc_F;
  mat->kappa = 2 * muc_F;
  mat->alpha = alpha_F;
  mat->beta = beta_F + gamma_F;
  mat->gamma = beta_F - gamma_F;
}
