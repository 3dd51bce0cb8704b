/* libdemfem: micropolar finite-element kernels for T3/Q4 (plane strain) and
 * T4/H8 (3d), isoparametric, the same shape functions for u and phi.
 *
 * DOF layout (node-major), ndof = demfem_ndof_per_node(dim):
 *   2d: [node][3] = (ux, uy, phiz)
 *   3d: [node][6] = (ux, uy, uz, phix, phiy, phiz)
 * Element arrays: xe[npe][dim] node coordinates (mesh order, see
 * demfem_mesh.h), ue/fe[npe][ndof], Ke[npe*ndof][npe*ndof] row-major.
 * Stress output: full 3x3 row-major sig[k][l] and m[k][l] in both 2d and 3d,
 * with the index conventions of demfem_material.h (t_l = sig_kl n_k,
 * r_k = m_kl n_l).  In 2d (plane strain) sig_33 = lambda (eps11+eps22),
 * m_31, m_32 = beta phi,l and m_13, m_23 = gamma phi,l; other out-of-plane
 * entries are zero.
 *
 * Natural coordinates: T3 (0,0),(1,0),(0,1); Q4 [-1,1]^2; T4 unit tetrahedron
 * (0,0,0),(1,0,0),(0,1,0),(0,0,1); H8 [-1,1]^3; node order as in the mesh.
 * Default ("full") quadrature: T3 3-point (degree 2), Q4 2x2, T4 4-point
 * (degree 2), H8 2x2x2.  It integrates the stiffness (including the
 * N_a N_b kappa coupling on affine elements) and the consistent mass exactly,
 * and has no spurious zero-energy modes (unittest/core/test_element.c).
 *
 * Loads are densities: body force [F/L^3], body couple [F L/L^3], traction
 * [F/L^2], surface couple [F L/L^2], pressure [F/L^2] (acts against the
 * outward normal).  In 2d all are per unit thickness.
 */
#ifndef DEMFEM_ELEMENT_H
#define DEMFEM_ELEMENT_H

#include <stdint.h>

#include "demfem_error.h"
#include "demfem_material.h"
#include "demfem_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DEMFEM_MAX_QP 125     /* 5x5x5 Gauss */
#define DEMFEM_MAX_NPE 8
#define DEMFEM_MAX_ELEM_DOF 48 /* H8: 8 x 6 */

/* 3 in 2d, 6 in 3d (0 for other dim). */
int demfem_ndof_per_node(int dim);

/* Shape functions N[npe] and derivatives dN_dxi[npe][dim] at natural
 * coordinates xi[dim]; N or dN_dxi may be NULL.  DEMFEM_ERR_ARG for an
 * invalid type.  Also valid outside the reference element (extrapolation). */
demfem_code demfem_shape(demfem_elem_type type, const double *xi, double *N, double *dN_dxi);

/* Quadrature rule into caller buffers xi[DEMFEM_MAX_QP][dim], w[DEMFEM_MAX_QP].
 * order: Q4/H8: Gauss points per direction (1..5); T3: polynomial degree
 * (1: 1 point, 2: 3 points, 3-4: 6 points); T4: degree 1 (1 point) or 2
 * (4 points).  order 2 is the default full rule for every type.  Weights sum
 * to the reference volume (4, 8 for Q4/H8; 1/2, 1/6 for T3/T4). */
demfem_code demfem_quadrature(demfem_elem_type type, int order, int *npts, double *xi, double *w,
                              demfem_error *err);

/* Isoparametric map at xi: N[npe], dN_dx[npe][dim], x[dim] (each may be
 * NULL) and det J.  DEMFEM_ERR_MESH if det J <= 0. */
demfem_code demfem_elem_geometry(demfem_elem_type type, const double *xe, const double *xi,
                                 double *N, double *dN_dx, double *x, double *detJ,
                                 demfem_error *err);

/* Internal force fe = Ke ue (matrix-free, full quadrature); also returns
 * the strain energy 1/2 ue.Ke.ue in *energy if not NULL. */
demfem_code demfem_elem_force(demfem_elem_type type, const demfem_material *mat, const double *xe,
                              const double *ue, double *fe, double *energy, demfem_error *err);

/* Element stiffness Ke (symmetric, [nde][nde], nde = npe*ndof). */
demfem_code demfem_elem_stiffness(demfem_elem_type type, const demfem_material *mat,
                                  const double *xe, double *Ke, demfem_error *err);

/* Mass integrals: lumped[a] = int N_a dV (row sums), consistent[a][b] =
 * int N_a N_b dV (each may be NULL).  The DOF masses are rho*() for u and
 * rho*j*() for phi. */
demfem_code demfem_elem_mass(demfem_elem_type type, const double *xe, double *lumped,
                             double *consistent, demfem_error *err);

/* fe[npe][ndof] += int N_a (b, c) dV for a constant body force b[dim] and
 * body couple c[nrot] (nrot = 1 in 2d, 3 in 3d); either may be NULL. */
demfem_code demfem_elem_body_load(demfem_elem_type type, const double *xe, const double *b,
                                  const double *c, double *fe, demfem_error *err);

/* Boundary face of an element of `type` (2d: 2-node line, 3d: 3-node
 * triangle or 4-node quad), nodes xf[npf][dim] ordered outward (as stored by
 * demfem_mesh_add_face_set).  ff[npf][ndof] += int N_a (t - p n, r) dA for a
 * constant traction t[dim], surface couple r[nrot] and pressure p (t, r may
 * be NULL).  DEMFEM_ERR_MESH for a degenerate face. */
demfem_code demfem_face_load(demfem_elem_type type, const double *xf, const double *t,
                             const double *r, double pressure, double *ff, demfem_error *err);

/* Force stress and couple stress (3x3 each, see top) at natural coordinates
 * xi of an element with nodal values ue; sig or m may be NULL. */
demfem_code demfem_elem_stress_at(demfem_elem_type type, const demfem_material *mat,
                                  const double *xe, const double *ue, const double *xi, double *sig,
                                  double *m, demfem_error *err);

/* Multi-element internal force: F[node][ndof] += sum_e K_e u_e over
 * elements elems[0..n) (elems NULL: 0..n-1) of a mesh with connectivity conn
 * and coordinates coords, element e of material mat[elem_mat[e]] (elem_mat
 * NULL: mat[0] for every element); *energy (if not NULL) receives the strain
 * energy of those elements.  This is the hot loop of explicit dynamics; it does not
 * check Jacobians (demfem_mesh_create did). */
void demfem_elems_force(demfem_elem_type type, const demfem_material *mat,
                        const int32_t *elem_mat, int32_t n, const int32_t *elems, const int32_t *conn, const double *coords,
                        const double *U, double *F, double *energy);

#ifdef __cplusplus
}
#endif
#endif
