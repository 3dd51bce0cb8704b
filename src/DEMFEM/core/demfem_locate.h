/* libdemfem: point location in a mesh.
 *
 * demfem_locate finds the element containing a point x (reference
 * configuration, same length unit as the mesh coordinates) and the point's
 * natural coordinates xi in that element:
 *   T3: xi[2], N = (1 - xi0 - xi1, xi0, xi1), inside: xi0, xi1 >= 0, xi0 + xi1 <= 1
 *   T4: xi[3], N = (1 - xi0 - xi1 - xi2, xi0, xi1, xi2), inside likewise
 *   Q4: xi[2] in [-1, 1]^2, bilinear, node a at the corner (+-1, +-1) in
 *       Gmsh order (-1,-1), (1,-1), (1,1), (-1,1)
 *   H8: xi[3] in [-1, 1]^3, trilinear, nodes 0-3 at xi2 = -1 as in Q4, 4-7 at xi2 = +1
 * T3/T4 are inverted in closed form, Q4/H8 by a damped Newton iteration
 * from the element centre (converged after a step |dxi| < 1e-9, whose error is
 * then O(|dxi|^2), or when the residual is at
 * round-off: 1e-14 element sizes + 32 eps |x|), after an exact convex-hull
 * pre-test that rejects most candidate elements without Newton.
 *
 * Tolerance: a point is inside an element when its xi lies in the reference
 * element enlarged by DEMFEM_LOCATE_TOL in natural coordinates (i.e. within
 * about 1e-10 times the element size outside it), so points on shared faces
 * and at mesh corners are found.  xi is returned as computed (it may exceed
 * the reference element by up to the tolerance).  Anything farther out is
 * DEMFEM_ERR_OUTSIDE: nothing is ever extrapolated or snapped.  When several
 * elements contain the point (faces, corners), the lowest element index wins.
 *
 * Search: a uniform grid over the mesh bounding box, with cells about the
 * mean element size (at most ~4 cells per element); each cell lists the
 * elements whose bounding box meets it.  A query visits one cell, so its cost
 * does not grow with the mesh size (for meshes whose element sizes do not vary
 * by orders of magnitude; strongly graded meshes put more elements per cell
 * in the fine region).
 *
 * The locator keeps a pointer to the mesh (which must outlive it and not
 * change).  demfem_locate does not modify the locator: concurrent queries
 * from several threads are safe.
 */
#ifndef DEMFEM_LOCATE_H
#define DEMFEM_LOCATE_H

#include <stdint.h>

#include "demfem_error.h"
#include "demfem_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DEMFEM_LOCATE_TOL 1e-10

typedef struct demfem_locator demfem_locator;

demfem_code demfem_locator_create(const demfem_mesh *mesh, demfem_locator **loc, demfem_error *err);
void demfem_locator_destroy(demfem_locator *loc);

/* x[dim] -> *elem (0-based) and xi[dim].  Returns DEMFEM_ERR_OUTSIDE (with
 * *elem = -1) when no element contains x; DEMFEM_ERR_INTERNAL if a Newton
 * iteration fails to converge on an element that may contain x (not seen on
 * elements with positive Jacobian). */
demfem_code demfem_locate(const demfem_locator *loc, const double *x, int32_t *elem, double *xi,
                          demfem_error *err);

/* Locate n points x[n][dim] at once (e.g. all particles of a coupled run):
 * elem[n] and xi[n][dim] as for demfem_locate, with elem = -1 and xi = 0
 * for points outside the mesh, counted in *num_outside (may be NULL).
 * Outside points are not an error here; DEMFEM_ERR_INTERNAL (naming the
 * point) and DEMFEM_ERR_ARG are. */
demfem_code demfem_locate_points(const demfem_locator *loc, int64_t n, const double *x,
                                 int32_t *elem, double *xi, int64_t *num_outside,
                                 demfem_error *err);

/* Interpolation rows of n reference points x[n][dim]: row p of the CSR
 * matrix (row_ptr[n + 1], cols[n * npe], vals[n * npe], npe = nodes per
 * element) holds the shape functions N_a(x_p) of the npe nodes of the element
 * that contains x_p, in the element's node order, so that the row interpolates
 * a nodal field at x_p (u^h(x_p) = sum_a N_a u_a).  Every row has exactly npe
 * entries.  A point outside the mesh is DEMFEM_ERR_OUTSIDE naming its index p
 * and coordinates; the arrays are then undefined. */
demfem_code demfem_locate_rows(const demfem_locator *loc, int64_t n, const double *x,
                               int32_t *row_ptr, int32_t *cols, double *vals, demfem_error *err);

/* The nodes of the smallest closed face of the element (the element itself, a face, an edge
 * or a vertex) that holds the point at natural coordinates xi, to a tolerance tol in natural
 * coordinates: bit a of the result is element node a.  T3/T4: the nodes whose barycentric
 * coordinate exceeds tol; Q4/H8: the corners on the sides of the reference square or cube
 * that xi lies within tol of (none: every corner).  In a conforming mesh every element that
 * contains the point (to DEMFEM_LOCATE_TOL, well below tol) shares this face, so it has all
 * these nodes: whoever holds every element around one of them holds every element that
 * contains the point (a distributed mesh's point location relies on it). */
unsigned demfem_locate_face_nodes(demfem_elem_type type, const double *xi, double tol);

/* Grid statistics, for benchmarks: cells per axis (dim entries), and the mean
 * and maximum number of elements listed per cell. */
void demfem_locator_stats(const demfem_locator *loc, int32_t *cells, double *mean_per_cell,
                          int32_t *max_per_cell);

#ifdef __cplusplus
}
#endif
#endif
