/* libdemfem: finite-element meshes.
 *
 * A mesh holds one element type (T3 or Q4 in 2d, T4 or H8 in 3d), the nodal
 * reference coordinates, the connectivity, and named sets of nodes, elements
 * and boundary faces (Gmsh physical groups, or the faces of a built-in box).
 *
 * Units: coordinates are lengths in the caller's unit system (LAMMPS units
 * when embedded in fix demfem); libdemfem never converts units.
 *
 * Array layouts (all row-major, 0-based indices, int32_t so that meshes of up
 * to 2^31-1 nodes/elements are addressable):
 *   coords[num_nodes][dim]                 node reference positions
 *   conn[num_elems][nodes_per_elem]        element -> node, in Gmsh/VTK order:
 *     T3: 3 corners counter-clockwise       Q4: 4 corners counter-clockwise
 *     T4: corners 0,1,2 counter-clockwise seen from corner 3
 *     H8: bottom face 0-3 counter-clockwise seen from +z, then top face
 *         4-7 above 0-3 (node 4 above node 0, ...)
 *   faces[n][nodes_per_face]               boundary facets (2d: 2-node lines,
 *     3d: 3-node triangles for T4, 4-node quads for H8), any orientation;
 *     the library orients them outward from the adjacent element.
 *
 * Elements must have positive Jacobian everywhere (counter-clockwise /
 * right-handed ordering): demfem_mesh_create rejects inverted or degenerate
 * elements with their id.
 */
#ifndef DEMFEM_MESH_H
#define DEMFEM_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum demfem_elem_type {
  DEMFEM_T3 = 0, /* 3-node triangle, 2d */
  DEMFEM_Q4 = 1, /* 4-node quadrilateral, 2d */
  DEMFEM_T4 = 2, /* 4-node tetrahedron, 3d */
  DEMFEM_H8 = 3  /* 8-node hexahedron, 3d */
} demfem_elem_type;

/* Spatial dimension (2 or 3), nodes per element, nodes per boundary face. */
int demfem_elem_dim(demfem_elem_type type);
int demfem_elem_num_nodes(demfem_elem_type type);
int demfem_elem_face_num_nodes(demfem_elem_type type);
const char *demfem_elem_name(demfem_elem_type type); /* "T3", "Q4", "T4", "H8" */

typedef struct demfem_mesh demfem_mesh;

/* Create a mesh from arrays (copied).  Checks: dim matches the element type,
 * connectivity indices in range, no element repeats a node, every element's
 * Jacobian determinant positive at its corners (else DEMFEM_ERR_MESH naming the
 * element). */
demfem_code demfem_mesh_create(demfem_elem_type type, int32_t num_nodes, const double *coords,
                               int32_t num_elems, const int32_t *conn, demfem_mesh **mesh,
                               demfem_error *err);

/* Grading of one box axis: the element sizes along it form a geometric
 * progression whose coarsest element is `ratio` (>= 1) times its finest, with
 * the finest at side LO (x = lo), HI (x = hi), or BOTH ends (sizes symmetric
 * about the middle, coarsest at the middle; needs n >= 3 unless ratio = 1).
 * With n elements and s = ratio^(1/m) the sizes are h_i = h_0 s^k(i), i = 0..n-1,
 *   LO: k = i, m = n-1;   HI: k = n-1-i, m = n-1;
 *   BOTH: k = min(i, n-1-i), m = floor((n-1)/2);
 * h_0 scaled so that they sum to hi - lo.  ratio = 1 is uniform. */
typedef enum demfem_grade_side {
  DEMFEM_GRADE_LO = 0,
  DEMFEM_GRADE_HI = 1,
  DEMFEM_GRADE_BOTH = 2
} demfem_grade_side;
typedef struct demfem_grade {
  double ratio;
  demfem_grade_side side;
} demfem_grade;

/* Structured box [lo, hi] with n[d] elements along axis d (n[2] ignored in
 * 2d), graded per axis by grade[d] (dim entries; NULL: uniform).  T3 splits
 * each quad into two triangles, T4 each hex into six tets.  Named sets
 * created: node sets and face sets "xlo", "xhi", "ylo", "yhi" (and "zlo",
 * "zhi" in 3d), element set "all".  Node ids are i + (n0+1) (j + (n1+1) k)
 * for the node at axis indices (i, j, k). */
demfem_code demfem_mesh_create_box_graded(demfem_elem_type type, const int32_t *n,
                                          const double *lo, const double *hi,
                                          const demfem_grade *grade, demfem_mesh **mesh,
                                          demfem_error *err);

/* The same box with one number per axis: grading[d] > 0 is the ratio of the
 * last to the first element size along d (>= 1: finest at lo, < 1: finest at
 * hi; ignored when n[d] = 1), i.e. grade {g, LO} or {1/g, HI} above.  grading
 * may be NULL (uniform).  Kept for fix demfem's "grade g1 g2 [g3]". */
demfem_code demfem_mesh_create_box(demfem_elem_type type, const int32_t *n, const double *lo,
                                   const double *hi, const double *grading, demfem_mesh **mesh,
                                   demfem_error *err);

/* Part of a boundary: add node set and face set `name` holding the nodes of
 * node set `parent` and the faces of face set `parent` that lie in the
 * axis-aligned box lo[d] <= x_d <= hi[d] (dim entries each; -HUGE_VAL and
 * HUGE_VAL leave an axis open).  A face is in when all its nodes are; a node
 * within 1e-10 x the mesh's bounding-box diagonal of the box counts as in.
 * Either parent set may be missing, not both (DEMFEM_ERR_NOT_FOUND); a set
 * that would be empty is not created (a single node has no face), and
 * nothing in the box at all is DEMFEM_ERR_ARG.  E.g. a punch: the part of
 * "ylo" with a <= x <= b.  *num_nodes, *num_faces (may be NULL) receive the
 * sizes of the new sets. */
demfem_code demfem_mesh_add_subset(demfem_mesh *mesh, const char *name, const char *parent,
                                   const double *lo, const double *hi, int32_t *num_nodes,
                                   int32_t *num_faces, demfem_error *err);

/* Total length (2d) or area (3d) of a face set; H8 quads are taken as two
 * triangles (exact for planar faces). */
demfem_code demfem_mesh_face_set_measure(const demfem_mesh *mesh, const char *name, double *measure,
                                         demfem_error *err);

/* on[num_nodes] = 1 for the nodes on the mesh boundary (nodes of element
 * faces that belong to one element only), else 0. */
demfem_code demfem_mesh_boundary_nodes(const demfem_mesh *mesh, unsigned char *on,
                                       demfem_error *err);

void demfem_mesh_destroy(demfem_mesh *mesh);

int demfem_mesh_dim(const demfem_mesh *mesh);
demfem_elem_type demfem_mesh_elem_type(const demfem_mesh *mesh);
int32_t demfem_mesh_num_nodes(const demfem_mesh *mesh);
int32_t demfem_mesh_num_elems(const demfem_mesh *mesh);
const double *demfem_mesh_coords(const demfem_mesh *mesh);       /* [num_nodes][dim] */
const int32_t *demfem_mesh_connectivity(const demfem_mesh *mesh); /* [num_elems][nodes_per_elem] */

/* Named sets (names unique per kind, copied; adding an existing name fails
 * with DEMFEM_ERR_ARG).  Lookup of an unknown name fails with
 * DEMFEM_ERR_NOT_FOUND and a message listing the names that exist. */
demfem_code demfem_mesh_add_node_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *nodes, demfem_error *err);
demfem_code demfem_mesh_add_elem_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *elems, demfem_error *err);
demfem_code demfem_mesh_add_face_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *faces, demfem_error *err);
demfem_code demfem_mesh_node_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **nodes, demfem_error *err);
demfem_code demfem_mesh_elem_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **elems, demfem_error *err);
demfem_code demfem_mesh_face_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **faces, demfem_error *err);

/* Extensions (libdemfem core engineer).
 *
 * Face sets are stored outward-oriented: each face's nodes are rewritten in
 * the order of the adjacent element's local face (2d: element to the left of
 * edge a->b; 3d: right-hand normal points out of the element).  A face whose
 * nodes are not all the nodes of one element face is rejected with
 * DEMFEM_ERR_MESH.  elems[n] gives the adjacent element of each face.
 * (For a face shared by two elements the first one found is used.) */
demfem_code demfem_mesh_face_set_elems(const demfem_mesh *mesh, const char *name, int32_t *n,
                                       const int32_t **elems, demfem_error *err);

typedef enum demfem_set_kind { DEMFEM_SET_NODE = 0, DEMFEM_SET_ELEM = 1, DEMFEM_SET_FACE = 2 } demfem_set_kind;

/* Number of sets of one kind and the name of set i (NULL if out of range),
 * in insertion order. */
int demfem_mesh_num_sets(const demfem_mesh *mesh, demfem_set_kind kind);
const char *demfem_mesh_set_name(const demfem_mesh *mesh, demfem_set_kind kind, int i);

/* Serialization, to hand a mesh to other processes of the same machine type
 * (fix demfem: rank 0 reads a Gmsh file and broadcasts it).  The buffer holds
 * the element type, coordinates, connectivity and every set (name, ids and,
 * for face sets, the adjacent elements) in insertion order, in the native
 * byte order; it starts with a magic number, so that a buffer from a machine
 * of the other byte order is rejected.  demfem_mesh_packed_size gives its
 * size in bytes; demfem_mesh_pack writes it into buf[size] (size smaller than
 * that: DEMFEM_ERR_ARG); demfem_mesh_unpack makes a new mesh from it, equal
 * to the packed one bitwise: same arrays, set names, ids and order (the face
 * sets keep their stored orientation and adjacent elements, not recomputed).
 * A malformed buffer (truncated, trailing bytes, ids out of range) is
 * DEMFEM_ERR_PARSE; the mesh checks of demfem_mesh_create apply.  Cost linear
 * in the size. */
size_t demfem_mesh_packed_size(const demfem_mesh *mesh);
demfem_code demfem_mesh_pack(const demfem_mesh *mesh, void *buf, size_t size, demfem_error *err);
demfem_code demfem_mesh_unpack(const void *buf, size_t size, demfem_mesh **mesh,
                               demfem_error *err);

#ifdef __cplusplus
}
#endif
#endif
