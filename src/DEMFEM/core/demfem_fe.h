/* libdemfem: micropolar finite-element model (mesh + material + DOFs),
 * sparse assembly, Dirichlet conditions, static solve (CHOLMOD) and explicit
 * central-difference dynamics with lumped mass.
 *
 * DOF layout: node-major, global DOF index = node * ndof + component, with
 *   2d: ndof = 3, components (ux, uy, phiz)
 *   3d: ndof = 6, components (ux, uy, uz, phix, phiy, phiz)
 * Every nodal vector (U, V, F, M) is double[num_nodes * ndof].
 * F_int = K U is the internal force; the equations are
 *   M A + a M V + K U = F_ext     (a: mass-proportional damping, C = a M)
 * Stress arrays are full 3x3 row-major per point (see demfem_element.h).
 *
 * Units: whatever the mesh and material use (consistent set); libdemfem never
 * converts.  Time in dynamics is in the same system (dt, a [1/T]).
 *
 * Ownership: demfem_fe borrows the mesh (it must outlive the model) and
 * copies the material.  No global state; one model may be used from one
 * thread at a time.
 */
#ifndef DEMFEM_FE_H
#define DEMFEM_FE_H

#include <stdint.h>

#include "demfem_element.h"
#include "demfem_error.h"
#include "demfem_material.h"
#include "demfem_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_fe demfem_fe;

/* Checks the material for the mesh's dimension (DEMFEM_ERR_MATERIAL naming
 * the failed condition); it is every element's until demfem_fe_set_materials.
 * rho and j are checked when dynamics (or the critical time step) needs them. */
demfem_code demfem_fe_create(const demfem_mesh *mesh, const demfem_material *mat,
                             demfem_fe **fe, demfem_error *err);
void demfem_fe_destroy(demfem_fe *fe);

const demfem_mesh *demfem_fe_mesh(const demfem_fe *fe);
/* A layered or graded continuum: element e gets mats[elem_mat[e]] (both
 * copied; demfem_material_check_table's checks).  Replaces the earlier
 * materials; every stiffness, mass, stress and time step uses them. */
demfem_code demfem_fe_set_materials(demfem_fe *fe, int32_t nmat, const demfem_material *mats,
                                    const int32_t *elem_mat, demfem_error *err);
const demfem_material *demfem_fe_elem_material(const demfem_fe *fe, int32_t e);
int demfem_fe_ndof_per_node(const demfem_fe *fe);
int64_t demfem_fe_num_dofs(const demfem_fe *fe); /* num_nodes * ndof */
int demfem_fe_num_qp(const demfem_fe *fe);       /* full-rule points per element */

/* ---- Dirichlet conditions: DOF component comp (0..ndof-1) of the given
 * nodes is held at value (static: prescribed; dynamics: fixed, v = 0).
 * Later calls override earlier ones on the same DOF. */
demfem_code demfem_fe_fix_nodes(demfem_fe *fe, int32_t n, const int32_t *nodes, int comp,
                                double value, demfem_error *err);
demfem_code demfem_fe_fix_set(demfem_fe *fe, const char *node_set, int comp, double value,
                              demfem_error *err);
void demfem_fe_clear_fixed(demfem_fe *fe);
/* fixed[dof] != 0 for prescribed DOFs, values[dof] their values. */
const unsigned char *demfem_fe_fixed_mask(const demfem_fe *fe);
const double *demfem_fe_fixed_values(const demfem_fe *fe);
int64_t demfem_fe_num_fixed(const demfem_fe *fe);
/* U[dof] = value for every prescribed DOF. */
void demfem_fe_apply_fixed(const demfem_fe *fe, double *U);

/* ---- Operators (all elements, full quadrature) */
/* F = K U (overwritten), energy = 1/2 U.K.U (may be NULL). */
demfem_code demfem_fe_internal_force(const demfem_fe *fe, const double *U, double *F,
                                     double *energy, demfem_error *err);
/* Lumped (row-sum) mass: M[node*ndof + c] = rho int N_a (c < dim), rho j int N_a. */
demfem_code demfem_fe_lumped_mass(const demfem_fe *fe, double *M, demfem_error *err);
/* F += body force b[dim] and body couple c[nrot] densities on an element set
 * (NULL: all elements); b or c may be NULL. */
demfem_code demfem_fe_body_load(const demfem_fe *fe, const char *elem_set, const double *b,
                                const double *c, double *F, demfem_error *err);
/* F += traction t[dim], surface couple r[nrot] and pressure p on a face set
 * (faces outward-oriented by the mesh); t or r may be NULL. */
demfem_code demfem_fe_face_load(const demfem_fe *fe, const char *face_set, const double *t,
                                const double *r, double pressure, double *F, demfem_error *err);
/* Stress at the full-rule quadrature points: sig, m [num_elems][nqp][9],
 * xq [num_elems][nqp][dim] positions (each may be NULL). */
demfem_code demfem_fe_stress_qp(const demfem_fe *fe, const double *U, double *sig, double *m,
                                double *xq, demfem_error *err);
/* Stress at the element centroids (the 1-point rule), the superconvergent
 * (Barlow) points of linear elements: sig, m [num_elems][9], xc
 * [num_elems][dim] (each may be NULL). */
demfem_code demfem_fe_stress_centroid(const demfem_fe *fe, const double *U, double *sig, double *m,
                                      double *xc, demfem_error *err);
/* Nodal stress by lumped L2 projection (exact for piecewise-constant and
 * homogeneous fields): sig, m [num_nodes][9] (each may be NULL). */
demfem_code demfem_fe_stress_nodes(const demfem_fe *fe, const double *U, double *sig, double *m,
                                   demfem_error *err);
/* Nodal stress by superconvergent patch recovery (Zienkiewicz and Zhu,
 * IJNME 33 (1992) 1331): at each interior node, a linear polynomial fitted by
 * least squares to the stresses at the superconvergent points of the elements
 * around it (Q4, H8: element centroids; T3, T4: interior edge / face
 * midpoints, mean of the two elements), evaluated at the node; at a boundary
 * node, the mean of the fits of the interior-node patches that contain it.
 * Exact for homogeneous fields; measured second order up to the boundary on
 * Q4, T3 and H8 meshes, where the L2 projection above is first order (T4:
 * first order at the boundary; doc/src/libdemfem.rst).  A node in no
 * interior patch uses its own patch plus the elements around its nodes; a
 * node where that cannot carry a linear fit keeps the L2 value.
 * sig, m [num_nodes][9] (each may be NULL). */
demfem_code demfem_fe_stress_recover(const demfem_fe *fe, const double *U, double *sig, double *m,
                                     demfem_error *err);

/* ---- Sparse matrices (CSR, both triangles stored, 0-based, sorted columns) */
typedef struct demfem_csr {
  int64_t n;       /* rows = columns */
  int64_t *rowptr; /* [n+1] */
  int32_t *col;    /* [nnz] */
  double *val;     /* [nnz] */
} demfem_csr;
void demfem_csr_destroy(demfem_csr *A);
/* y = A x */
void demfem_csr_matvec(const demfem_csr *A, const double *x, double *y);
/* Full stiffness (no boundary conditions) and consistent mass. */
demfem_code demfem_fe_assemble_stiffness(const demfem_fe *fe, demfem_csr **K, demfem_error *err);
demfem_code demfem_fe_assemble_mass(const demfem_fe *fe, demfem_csr **M, demfem_error *err);

/* ---- Static solve: K U = F_ext with the prescribed DOFs, by CHOLMOD on the
 * free-free block (symmetrically diagonal-scaled).  F_ext may be NULL (0);
 * U receives the full solution (prescribed values included).  A singular
 * system (e.g. missing Dirichlet conditions: rigid modes) is reported as
 * DEMFEM_ERR_SINGULAR: a non-positive pivot, a DOF with no stiffness, or a
 * reciprocal pivot ratio below 1e-12 (see doc/src/libdemfem.rst). */
demfem_code demfem_fe_solve_static(const demfem_fe *fe, const double *F_ext, double *U,
                                   demfem_error *err);

/* ---- Critical time step of central differences with lumped mass,
 * dt_crit = 2 / sqrt(lambda_max(M^-1 K)) over free DOFs.
 *   DEMFEM_DT_POWER: power iteration on M^-1 K (converges from below to
 *     lambda_max, so dt is slightly optimistic; use a safety factor ~0.9)
 *   DEMFEM_DT_BOUND: Gershgorin bound from element matrices (rigorous
 *     lower bound on dt_crit, often 1.5-3x pessimistic). */
typedef enum { DEMFEM_DT_POWER = 0, DEMFEM_DT_BOUND = 1 } demfem_dt_method;
demfem_code demfem_fe_critical_dt(const demfem_fe *fe, demfem_dt_method method, double *dt,
                                  demfem_error *err);

/* ---- Explicit dynamics: velocity Verlet (= central differences) with
 * lumped mass and damping C = a M (dynamic relaxation when a > 0):
 *   v+ = v + dt/2 (f/M - a v);  u += dt v+;  f = F_ext - K u;
 *   v  = (v+ + dt/2 f/M) / (1 + a dt/2)
 * Prescribed DOFs stay at their values with zero velocity. */
typedef struct demfem_dyn demfem_dyn;
demfem_code demfem_dyn_create(const demfem_fe *fe, double dt, double damping, demfem_dyn **dyn,
                              demfem_error *err);
void demfem_dyn_destroy(demfem_dyn *dyn);
/* State arrays [num_dofs], writable: set u and v, then call demfem_dyn_init. */
double *demfem_dyn_u(demfem_dyn *dyn);
double *demfem_dyn_v(demfem_dyn *dyn);
const double *demfem_dyn_mass(const demfem_dyn *dyn);
/* Constant external force (copied; NULL: zero). */
demfem_code demfem_dyn_set_force(demfem_dyn *dyn, const double *F_ext, demfem_error *err);
/* Apply prescribed values and compute forces for the current state. */
demfem_code demfem_dyn_init(demfem_dyn *dyn, demfem_error *err);
demfem_code demfem_dyn_step(demfem_dyn *dyn, int64_t nsteps, demfem_error *err);
double demfem_dyn_time(const demfem_dyn *dyn);
/* Energies at the current full step: kinetic 1/2 v.M.v, strain 1/2 u.K.u,
 * and potential of the external force -F_ext.u (each may be NULL). */
void demfem_dyn_energy(const demfem_dyn *dyn, double *kinetic, double *strain, double *external);
/* max |F_ext - K u| over free DOFs (equilibrium residual). */
double demfem_dyn_residual(const demfem_dyn *dyn);

#ifdef __cplusplus
}
#endif
#endif
