/* libdemfem: a mesh partitioned over ranks, for a distributed continuum.
 *
 * Purely combinatorial: no MPI here.  The caller (a LAMMPS adapter, or a test that plays
 * every rank in one process) gives each node an owner rank; this object tells one rank
 * which elements and nodes it holds and which node values it exchanges with whom.
 *
 * Ownership and holding ("owner computes"):
 *   - every node has exactly one owner, node_owner[n] in [0, nranks) (fix demfem: the rank
 *     whose subdomain holds the node's reference position);
 *   - a rank holds every element that has a node it owns, and every node of those elements:
 *     so the element sums (internal force, mass, loads) of each owned node are complete on
 *     its owner, and no partial nodal sums need to be sent back;
 *   - held nodes that another rank owns are this rank's halo; each step their values (e.g.
 *     the displacements) come from their owners: one forward exchange;
 *   - exactly one holder counts an element in a global sum (e.g. the strain energy): the
 *     owner of its first node (demfem_partition_elem_counted).
 * Splitting: the rank that read the mesh cuts it into one piece per rank
 * (demfem_partition_split), which it sends there; each rank makes its partition from its
 * piece alone (demfem_partition_create).  The lists depend only on the mesh and the owners,
 * so the two sides of every exchange agree: the nodes that rank a sends to b are, in the
 * same order (increasing global id), those b receives from a.
 *
 * Local numbering: local nodes 0 .. num_owned-1 are the owned nodes, then the halo nodes,
 * each group in increasing global id.  Local elements are the held elements in
 * increasing global id.  Memory: O(held elements + held nodes) per rank; the split, on the
 * rank that holds the whole mesh, O(mesh) plus one piece at a time.
 */
#ifndef DEMFEM_PARTITION_H
#define DEMFEM_PARTITION_H

#include <stdint.h>

#include "demfem_error.h"
#include "demfem_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_partition demfem_partition;

/* One rank's piece of the mesh: its local nodes (owned, then halo), with their global ids,
 * owners and reference positions [n_nodes][dim]; its held elements' global ids; and those
 * elements as a mesh in the local numbering (NULL when the rank holds no element, e.g. no
 * node or only nodes of no element) carrying every named set of the whole mesh, in the
 * whole mesh's order of sets, restricted to the piece: a node set to its local nodes and an
 * element set to its held elements (each in the local order), a face set to the faces with
 * a node the rank owns (in the set's order; every element around such a face is held, so
 * the piece orients it as the whole mesh does).  Arrays borrowed for the callback's
 * duration (demfem_partition_split) or owned by the caller (a received piece). */
typedef struct demfem_mesh_piece {
  int rank;
  int32_t n_nodes, n_owned, n_elems;
  const int32_t *node_ids;
  const int *node_owner;
  const double *coords;
  const int32_t *elem_ids;
  demfem_mesh *mesh;
} demfem_mesh_piece;

/* Called once per rank, in increasing rank, with that rank's piece; a failure stops the
 * split and is returned by it. */
typedef demfem_code (*demfem_piece_fn)(const demfem_mesh_piece *piece, void *ctx,
                                       demfem_error *err);

/* Cut the mesh into nranks pieces by node_owner[num_nodes] (each in [0, nranks)).
 * DEMFEM_ERR_ARG for nranks < 1 or an owner out of range (the message names the node).
 * Cost O(mesh + sets) once, then O(piece) per rank. */
demfem_code demfem_partition_split(const demfem_mesh *mesh, int nranks, const int *node_owner,
                                   demfem_piece_fn emit, void *ctx, demfem_error *err);

/* The partition of rank piece->rank of nranks from its piece alone.  DEMFEM_ERR_ARG for a
 * rank out of range, an owner out of range, or a piece that is not one (global ids not
 * increasing within the owned and the halo nodes, an owned node's owner not the rank, a
 * halo node's the rank, an element without an owned node). */
demfem_code demfem_partition_create(int nranks, const demfem_mesh_piece *piece,
                                    demfem_partition **part, demfem_error *err);
void demfem_partition_destroy(demfem_partition *part);

int32_t demfem_partition_num_owned(const demfem_partition *part);
int32_t demfem_partition_num_local(const demfem_partition *part); /* owned + halo */
/* [num_local] the global id of each local node */
const int32_t *demfem_partition_local_nodes(const demfem_partition *part);
/* the local index of global node g, or -1 if this rank does not hold it (binary search) */
int32_t demfem_partition_local_index(const demfem_partition *part, int32_t g);

int32_t demfem_partition_num_elems(const demfem_partition *part);
/* [num_elems] the global id of each held element */
const int32_t *demfem_partition_elems(const demfem_partition *part);
/* the local index of global element e, or -1 if this rank does not hold it (binary search) */
int32_t demfem_partition_elem_index(const demfem_partition *part, int32_t e);
/* [num_elems] 1 where this rank counts the element in global sums, else 0 */
const unsigned char *demfem_partition_elem_counted(const demfem_partition *part);

/* Exchange partners, in increasing rank: the ranks this rank sends to or receives from. */
int demfem_partition_num_neighbors(const demfem_partition *part);
int demfem_partition_neighbor(const demfem_partition *part, int k);
/* The local indices of the owned nodes whose values go to neighbour k, and of the halo
 * nodes whose values come from it, in increasing global id; returns the count (may be 0). */
int32_t demfem_partition_send_list(const demfem_partition *part, int k, const int32_t **local);
int32_t demfem_partition_recv_list(const demfem_partition *part, int k, const int32_t **local);

#ifdef __cplusplus
}
#endif
#endif
