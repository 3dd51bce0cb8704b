/* libdemfem: isotropic linear micropolar (Cosserat) material.
 *
 * Conventions (doc/src/demfem_formulation.rst, section 2, Eringen's strain measures):
 *   strain      eps_kl = u_l,k + e_lkm phi_m          (first index: derivative)
 *   wryness     kap_kl = phi_k,l                       (second index: derivative)
 *   stress      sig_kl = lam eps_mm d_kl + (mu+kap) eps_kl + mu eps_lk
 *   couple str. m_kl   = alpha kap_mm d_kl + beta kap_kl + gamma kap_lk
 *   energy      W = 1/2 sig_kl eps_kl + 1/2 m_kl kap_kl
 * so that traction t_l = sig_kl n_k and surface couple r_k = m_kl n_l.
 * ("kap" is the constant kappa here; the wryness is written kap_kl.)
 *
 * Splitting eps and kap into trace, symmetric deviator and skew parts gives
 *   W = 1/2 (3lam+2mu+kappa)/3 tr(eps)^2 + 1/2 (2mu+kappa) |dev sym eps|^2
 *     + 1/2 kappa |skw eps|^2
 *     + 1/2 (3alpha+beta+gamma)/3 tr(kap)^2 + 1/2 (beta+gamma) |dev sym kap|^2
 *     + 1/2 (beta-gamma) |skw kap|^2,
 * hence positive definiteness (3d) iff
 *   3lam+2mu+kappa > 0, 2mu+kappa > 0, kappa > 0,
 *   3alpha+beta+gamma > 0, beta+gamma > 0, beta-gamma > 0.
 * NOTE: with m_kl paired with phi_k,l (as here) beta multiplies the full
 * gradient phi_k,l phi_k,l.  Eringen (and the paper, eq. 11, m_lk paired with
 * phi_k,l) pair m_kl with phi_l,k; there the roles of beta and gamma swap:
 *   beta_here = gamma_Eringen, gamma_here = beta_Eringen, m_here = m_Eringen^T,
 * and Eringen's conditions read gamma_E >= |beta_E|.
 *
 * Plane strain (u = (u1,u2,0), phi = (0,0,phi3)): phi_m,m = 0 and phi_l,3 = 0,
 * so m_3l = beta phi3,l, m_l3 = gamma phi3,l (no work) and the curvature
 * energy is 1/2 beta phi3,l phi3,l: the plane-strain curvature modulus is beta
 * (gamma_Eringen).  Positive definiteness of the plane-strain energy:
 * in-plane bulk lam+mu+kappa/2 > 0 (the energy has 1/2 (lam + (2mu+kappa)/2)
 * (eps11+eps22)^2), 2mu+kappa > 0, kappa > 0, beta > 0; alpha and gamma are
 * not used in 2d and not checked.
 *
 * Units: lam, mu, kappa are stresses [F/L^2]; alpha, beta, gamma are
 * [F] (stress x length^2); rho is mass density [M/L^3]; j is the
 * microinertia [L^2], so that the rotational inertia density is rho*j.  In 2d
 * every integrated quantity (force, energy, mass) is per unit thickness.
 */
#ifndef DEMFEM_MATERIAL_H
#define DEMFEM_MATERIAL_H

#include <stdint.h>

#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_material {
  double lambda, mu, kappa; /* force-stress moduli */
  double alpha, beta, gamma; /* couple-stress moduli (2d uses beta only) */
  double rho;  /* mass density */
  double j;    /* microinertia (length^2) */
} demfem_material;

/* Check a material for use in `dim` (2 or 3) dimensions.  On failure returns
 * DEMFEM_ERR_MATERIAL with a message naming the violated condition and its
 * value, e.g. "kappa > 0 violated: kappa = -1".  rho > 0 and j > 0 are only
 * required when need_mass is nonzero (dynamics). */
demfem_code demfem_material_check(const demfem_material *mat, int dim, int need_mass,
                                  demfem_error *err);

/* A material per element (a layered or graded continuum): element e has material
 * mats[elem_mat[e]], e < num_elems.  Checks every material as demfem_material_check
 * (the message names material i) and every index (in [0, nmat)). */
demfem_code demfem_material_check_table(int32_t nmat, const demfem_material *mats,
                                        int32_t num_elems, const int32_t *elem_mat, int dim,
                                        int need_mass, demfem_error *err);

/* The materials an FE object keeps: one for every element (elem_mat NULL), or
 * a checked copy of a table as above. */
typedef struct demfem_material_table {
  int32_t nmat;
  demfem_material *mats; /* [nmat] */
  int32_t *elem_mat;     /* [num_elems] index into mats, or NULL: mats[0] everywhere */
} demfem_material_table;

/* t = mat for every element (DEMFEM_ERR_ALLOC only). */
demfem_code demfem_material_table_init(demfem_material_table *t, const demfem_material *mat,
                                       demfem_error *err);
/* t = checked copies of mats[nmat] and elem_mat[num_elems] (demfem_material_check_table);
 * t is unchanged on failure. */
demfem_code demfem_material_table_set(demfem_material_table *t, int32_t nmat,
                                      const demfem_material *mats, int32_t num_elems,
                                      const int32_t *elem_mat, int dim, demfem_error *err);
void demfem_material_table_free(demfem_material_table *t);
/* the material of element e */
static inline const demfem_material *demfem_material_of(const demfem_material_table *t,
                                                        int32_t e)
{
  return t->elem_mat ? &t->mats[t->elem_mat[e]] : t->mats;
}

/* Constants from Forest's / MOOSE's Cosserat convention
 *   sig = lam_F tr(e) 1 + 2 mu_F sym(e) + 2 muc_F skw(e)
 *   m   = alpha_F tr(k) 1 + 2 beta_F sym(k) + 2 gamma_F skw(k)   (k = grad phi)
 * (MOOSE ComputeCosseratElasticityTensor 'general_isotropic' (l, m, c) means
 * C = l dd + m (d_ik d_jl + d_il d_jk) + c e_ijm e_klm).  Mapping, derived by
 * matching sym/skew parts of the quadratic forms:
 *   lambda = lam_F, mu = mu_F - muc_F, kappa = 2 muc_F,
 *   alpha = alpha_F, beta = beta_F + gamma_F, gamma = beta_F - gamma_F.
 * (Forest's relative rotation has the same sign as ours, so no sign flips.) */
void demfem_material_from_forest(double lam_F, double mu_F, double muc_F, double alpha_F,
                                 double beta_F, double gamma_F, demfem_material *mat);

#ifdef __cplusplus
}
#endif
#endif
