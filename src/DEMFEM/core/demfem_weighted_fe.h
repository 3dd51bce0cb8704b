/* libdemfem: the continuum share of the energy partition
 * (doc/src/demfem_formulation.rst, section 4): internal force and lumped mass of a micropolar FE model with a
 * per-quadrature-point weight c_q = 1 - w(x_q) in [0, 1],
 *
 *   F_a   = sum_e sum_q c_q wd_q B_a(x_q)^T (sigma, m)(x_q)     (= K_c U)
 *   M_a   = rho     sum_e sum_q c_q wd_q N_a(x_q)   (translations)
 *           rho j   sum_e sum_q c_q wd_q N_a(x_q)   (rotations)
 *   U_c   = 1/2 U . K_c U                            (weighted strain energy)
 *   F0_a  = sum_e sum_q c_q wd_q B_a(x_q)^T sigma0(x_q)  (initial stress)
 *   Fb_a  = sum_e sum_q c_q wd_q N_a(x_q) (b, k)         (body force and couple)
 *
 * wd_q = det J(x_q) * (Gauss weight).  The caller evaluates its weight
 * profile at the quadrature points returned by demfem_wfe_qp_coords, so that
 * the FE quadrature and the particle contact weights see the same partition
 * (demfem_formulation.rst, sections 4 and 15.1).
 *
 * Quadrature: elements with c_q = 1 at every point of the chosen rule use the
 * library's fast full-rule kernel (demfem_elems_force); elements with c_q = 0
 * at every point are skipped (no stiffness, no mass); the others ("blended")
 * are integrated point by point with the chosen rule (`order` as in
 * demfem_quadrature: Gauss points per direction for Q4/H8, polynomial degree
 * for T3/T4; 2 = the full rule).  A linear weight is integrated exactly on
 * affine elements by the full rule (the integrands are then polynomials of
 * degree <= 2); smoother (cubic) weights need a higher order for exactness.
 *
 * DOF layout: that of demfem_fe.h / demfem_element.h, node-major
 * [num_nodes][ndof] (2d: ux, uy, phiz; 3d: ux, uy, uz, phix, phiy, phiz).
 * Units: those of the mesh and material (nothing is converted).
 *
 * The object borrows the mesh (it must outlive it) and copies the material,
 * which every element has until demfem_wfe_set_materials gives one per element.
 * Not thread-safe across simultaneous calls on one object only in the sense
 * that set_weights must not run concurrently with force/mass; force and mass
 * themselves do not modify the object.
 */
#ifndef DEMFEM_WEIGHTED_FE_H
#define DEMFEM_WEIGHTED_FE_H

#include <stdint.h>

#include "demfem_coupling.h"
#include "demfem_error.h"
#include "demfem_material.h"
#include "demfem_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_wfe demfem_wfe;

/* order: quadrature order of blended elements (see above; 2 = full rule).
 * Initial weights: c_q = 1 everywhere (the plain FE model). */
demfem_code demfem_wfe_create(const demfem_mesh *mesh, const demfem_material *mat, int order,
                              demfem_wfe **wfe, demfem_error *err);
void demfem_wfe_destroy(demfem_wfe *wfe);

/* A layered or graded continuum: element e gets mats[elem_mat[e]] (copied;
 * demfem_material_check_table's checks).  Stiffness, stress and mass (rho, j
 * per element) follow; the body load b, k is a density per volume and does
 * not (a density-proportional load is a lumped mass times an acceleration). */
demfem_code demfem_wfe_set_materials(demfem_wfe *wfe, int32_t nmat, const demfem_material *mats,
                                     const int32_t *elem_mat, demfem_error *err);

/* Quadrature points per element of the chosen rule and their reference
 * positions xq[num_elems][nqp][dim] (owned by the object). */
int demfem_wfe_num_qp(const demfem_wfe *wfe);
const double *demfem_wfe_qp_coords(const demfem_wfe *wfe);

/* c[num_elems][nqp]: the continuum share 1 - w at each point, finite (DEMFEM_ERR_ARG naming
 * element and point otherwise); in [0, 1] except the moment-fitted values of
 * demfem_wfe_cut_weights.  Copied. */
demfem_code demfem_wfe_set_weights(demfem_wfe *wfe, const double *c, demfem_error *err);

/* Element counts by class after set_weights: full (c = 1), blended, empty (c = 0). */
void demfem_wfe_counts(const demfem_wfe *wfe, int32_t *n_full, int32_t *n_blended,
                       int32_t *n_empty);

/* F = K_c U (overwritten, [num_nodes][ndof]); *energy = 1/2 U.F if not NULL. */
void demfem_wfe_force(const demfem_wfe *wfe, const double *U, double *F, double *energy);

/* Weighted lumped mass M[num_nodes][ndof] (overwritten); M_a = 0 for a node
 * whose support has c = 0 everywhere. */
void demfem_wfe_lumped_mass(const demfem_wfe *wfe, double *M);

/* F[num_nodes][ndof] += the continuum share of a constant body force density
 * b[dim] [force/volume] and body couple density k[nrot] [force length/volume]
 * (nrot = 1 in 2d, 3 in 3d; either may be NULL): int (1 - w) N_a (b, k) dV
 * (demfem_formulation.rst, section 16). */
demfem_code demfem_wfe_body_load(const demfem_wfe *wfe, const double *b, const double *k,
                                 double *F, demfem_error *err);

/* F[num_nodes][ndof] += int (1 - w) B_a^T (sigma0, 0) dV: the internal force of
 * an initial stress sigma0 in the reference state (linear theory: it adds
 * sigma0 : eps to the energy density and F0 . U to the energy; no initial
 * stiffness).  sig0[num_elems][nqp][9] is the 3x3 stress (row-major sig_kl,
 * traction t_l = sig_kl n_k, demfem_element.h) at the points of
 * demfem_wfe_qp_coords; in 2d only the in-plane block enters (and the skew
 * part, on the microrotation).  DEMFEM_ERR_ARG for a non-finite component,
 * naming it. */
demfem_code demfem_wfe_prestress_force(const demfem_wfe *wfe, const double *sig0, double *F,
                                       demfem_error *err);

/* Elements that a band end crosses (demfem_formulation.rst, section 4.2).  The continuum
 * share 1 - w of a built-in profile (demfem_coupling.h, section 5) has a kink (a jump for the
 * step) at s = s0 and s = s1, and no Gauss rule integrates it exactly across one.  For element
 * e, demfem_wfe_cut_weights sets *status to
 *   DEMFEM_CUT_NONE       neither s0 nor s1 lies strictly inside the element's s range: c
 *                         untouched;
 *   DEMFEM_CUT_FITTED     c[nqp] (the points of demfem_quadrature(type, order)) such that
 *                         sum_q c_q wq_q p(xi_q) = int (1 - w) p dxi for every p of the space of
 *                         the element's integrands (Q4, H8: degree <= 2 in each reference
 *                         coordinate; T3: total degree <= 2), which makes the weighted force,
 *                         stiffness, mass and body loads of the element exact (for a uniform
 *                         initial stress the prestress force too); the right-hand sides are
 *                         integrated exactly over the pieces of the element between the band
 *                         ends (clipped in the reference element, where s is affine: polygons
 *                         in 2d, tetrahedra in 3d), and c is the solution closest to the
 *                         pointwise values 1 - w(x_q).  Fitted values may lie outside [0, 1]:
 *                         they are quadrature weights, not shares;
 *   DEMFEM_CUT_POINTWISE  crossed, but not fitted: a non-affine element (a Q4 that is not a
 *                         parallelogram, an H8 that is not a parallelepiped: the integrands
 *                         are not polynomials), a rule with too few points (Q4, T3 and H8 need
 *                         order >= 3), or a T4 (its rules have 1 or 4 points, the space 10
 *                         monomials): c untouched.
 * DEMFEM_ERR_ARG for a bad element, direction or band. */
enum { DEMFEM_CUT_NONE = 0, DEMFEM_CUT_FITTED = 1, DEMFEM_CUT_POINTWISE = 2 };
demfem_code demfem_wfe_cut_weights(const demfem_mesh *mesh, int32_t e, int order,
                                   demfem_weight_profile profile, const double *dir, double s0,
                                   double s1, double *c, int *status, demfem_error *err);

#ifdef __cplusplus
}
#endif
#endif
