/* libdemfem: a mesh partitioned over ranks (demfem_partition.h). */
#include "demfem_partition.h"

#include <stdlib.h>

struct demfem_partition {
  int nranks, me;
  int32_t n_owned, n_local;
  int32_t *local_nodes;         /* [n_local] global ids: owned, then halo */
  int32_t *by_global;           /* [n_local] local indices ordered by global id */
  int32_t n_elems;
  int32_t *elems;               /* [n_elems] held elements */
  unsigned char *counted;       /* [n_elems] */
  int n_nbr;
  int *nbr;                     /* [n_nbr] partner ranks, increasing */
  int32_t *send_ptr, *send_idx; /* CSR by partner: local indices */
  int32_t *recv_ptr, *recv_idx;
};

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *) a, y = *(const int64_t *) b;
  return (x > y) - (x < y);
}

/* sort and remove duplicates; returns the new count */
static size_t sort_unique(int64_t *k, size_t n)
{
  if (n == 0) return 0;
  qsort(k, n, sizeof *k, cmp_i64);
  size_t m = 1;
  for (size_t i = 1; i < n; i++)
    if (k[i] != k[m - 1]) k[m++] = k[i];
  return m;
}

void demfem_partition_destroy(demfem_partition *p)
{
  if (!p) return;
  free(p->local_nodes);
  free(p->by_global);
  free(p->elems);
  free(p->counted);
  free(p->nbr);
  free(p->send_ptr);
  free(p->send_idx);
  free(p->recv_ptr);
  free(p->recv_idx);
  free(p);
}

/* CSR lists by partner from keys rank * nn + global (sorted, unique); local[] maps global
 * ids to local indices */
static void fill_lists(const demfem_partition *p, const int64_t *keys, size_t n, int64_t nn,
                       const int32_t *local, int32_t *ptr, int32_t *idx)
{
  size_t j = 0;
  for (int k = 0; k < p->n_nbr; k++) {
    ptr[k] = (int32_t) j;
    while (j < n && keys[j] / nn == p->nbr[k]) {
      idx[j] = local[keys[j] % nn];
      j++;
    }
  }
  ptr[p->n_nbr] = (int32_t) j;
}

/* a block allocated for the worst case cut to what it holds (on failure it stays as it was) */
static void shrink(void **block, size_t bytes)
{
  void *smaller = realloc(*block, bytes);
  if (smaller) *block = smaller;
}

demfem_code demfem_partition_create(const demfem_mesh *mesh, int nranks, const int *node_owner,
                                    int me, demfem_partition **part, demfem_error *err)
{
  if (!part) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL output");
  *part = NULL;
  if (!mesh || !node_owner) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL argument");
  if (nranks < 1 || me < 0 || me >= nranks)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: rank %d of %d ranks", me, nranks);
  const int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const int npe = demfem_elem_num_nodes(demfem_mesh_elem_type(mesh));
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  for (int32_t n = 0; n < nn; n++)
    if (node_owner[n] < 0 || node_owner[n] >= nranks)
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "partition: node %d has owner %d, not a rank of 0..%d", (int) n,
                              node_owner[n], nranks - 1);

  demfem_partition *p = calloc(1, sizeof *p);
  int32_t *local = malloc(((size_t) nn + 1) * sizeof *local); /* scratch: global -> local */
  int64_t *send = NULL, *recv = NULL;
  if (!p || !local) goto nomem;
  p->nranks = nranks;
  p->me = me;

  /* held elements: those with an owned node */
  p->elems = malloc(((size_t) ne + 1) * sizeof *p->elems);
  p->counted = malloc((size_t) ne + 1);
  if (!p->elems || !p->counted) goto nomem;
  for (int32_t n = 0; n < nn; n++) local[n] = -1;
  for (int32_t e = 0; e < ne; e++) {
    const int32_t *c = conn + (size_t) e * npe;
    int held = 0;
    for (int a = 0; a < npe; a++) held |= node_owner[c[a]] == me;
    if (!held) continue;
    p->counted[p->n_elems] = node_owner[c[0]] == me;
    p->elems[p->n_elems++] = e;
    for (int a = 0; a < npe; a++) local[c[a]] = 0; /* held */
  }
  shrink((void **) &p->elems, ((size_t) p->n_elems + 1) * sizeof *p->elems);
  shrink((void **) &p->counted, (size_t) p->n_elems + 1);

  /* local nodes: owned (every node this rank owns, also one in no element), then halo */
  p->local_nodes = malloc(((size_t) nn + 1) * sizeof *p->local_nodes);
  if (!p->local_nodes) goto nomem;
  for (int32_t n = 0; n < nn; n++)
    if (node_owner[n] == me) p->local_nodes[p->n_owned++] = n;
  p->n_local = p->n_owned;
  for (int32_t n = 0; n < nn; n++)
    if (local[n] == 0 && node_owner[n] != me) p->local_nodes[p->n_local++] = n;
  shrink((void **) &p->local_nodes, ((size_t) p->n_local + 1) * sizeof *p->local_nodes);
  for (int32_t n = 0; n < nn; n++) local[n] = -1;
  for (int32_t l = 0; l < p->n_local; l++) local[p->local_nodes[l]] = l;
  p->by_global = malloc(((size_t) p->n_local + 1) * sizeof *p->by_global);
  if (!p->by_global) goto nomem;
  for (int32_t n = 0, j = 0; n < nn; n++)
    if (local[n] >= 0) p->by_global[j++] = local[n];

  /* send: owned nodes of held elements to the other holders of those elements */
  size_t ns = 0, nr = 0;
  send = malloc(((size_t) p->n_elems * npe * npe + 1) * sizeof *send);
  recv = malloc(((size_t) p->n_local - p->n_owned + 1) * sizeof *recv);
  if (!send || !recv) goto nomem;
  for (int32_t k = 0; k < p->n_elems; k++) {
    const int32_t *c = conn + (size_t) p->elems[k] * npe;
    for (int b = 0; b < npe; b++) {
      const int r = node_owner[c[b]];
      if (r == me) continue;
      for (int a = 0; a < npe; a++)
        if (node_owner[c[a]] == me) send[ns++] = (int64_t) r * nn + c[a];
    }
  }
  ns = sort_unique(send, ns);
  for (int32_t l = p->n_owned; l < p->n_local; l++) {
    const int32_t g = p->local_nodes[l];
    recv[nr++] = (int64_t) node_owner[g] * nn + g;
  }
  nr = sort_unique(recv, nr);

  /* partners: the ranks of both lists, merged */
  p->nbr = malloc((ns + nr + 1) * sizeof *p->nbr);
  if (!p->nbr) goto nomem;
  for (size_t i = 0, j = 0; i < ns || j < nr;) {
    const int rs = i < ns ? (int) (send[i] / nn) : nranks, rr = j < nr ? (int) (recv[j] / nn) : nranks;
    const int r = rs < rr ? rs : rr;
    p->nbr[p->n_nbr++] = r;
    while (i < ns && send[i] / nn == r) i++;
    while (j < nr && recv[j] / nn == r) j++;
  }
  p->send_ptr = malloc(((size_t) p->n_nbr + 1) * sizeof *p->send_ptr);
  p->recv_ptr = malloc(((size_t) p->n_nbr + 1) * sizeof *p->recv_ptr);
  p->send_idx = malloc((ns + 1) * sizeof *p->send_idx);
  p->recv_idx = malloc((nr + 1) * sizeof *p->recv_idx);
  if (!p->send_ptr || !p->recv_ptr || !p->send_idx || !p->recv_idx) goto nomem;
  fill_lists(p, send, ns, nn, local, p->send_ptr, p->send_idx);
  fill_lists(p, recv, nr, nn, local, p->recv_ptr, p->recv_idx);

  free(local);
  free(send);
  free(recv);
  *part = p;
  return DEMFEM_OK;

nomem:
  free(local);
  free(send);
  free(recv);
  demfem_partition_destroy(p);
  return demfem_error_set(err, DEMFEM_ERR_ALLOC, "partition: out of memory (%d nodes, %d elements)",
                          (int) nn, (int) ne);
}

int32_t demfem_partition_num_owned(const demfem_partition *p) { return p->n_owned; }
int32_t demfem_partition_num_local(const demfem_partition *p) { return p->n_local; }
const int32_t *demfem_partition_local_nodes(const demfem_partition *p) { return p->local_nodes; }
int32_t demfem_partition_num_elems(const demfem_partition *p) { return p->n_elems; }
const int32_t *demfem_partition_elems(const demfem_partition *p) { return p->elems; }
const unsigned char *demfem_partition_elem_counted(const demfem_partition *p) { return p->counted; }
int demfem_partition_num_neighbors(const demfem_partition *p) { return p->n_nbr; }
int demfem_partition_neighbor(const demfem_partition *p, int k) { return p->nbr[k]; }

int32_t demfem_partition_local_index(const demfem_partition *p, int32_t g)
{
  int32_t lo = 0, hi = p->n_local - 1;
  while (lo <= hi) {
    const int32_t mid = lo + (hi - lo) / 2, gm = p->local_nodes[p->by_global[mid]];
    if (gm == g) return p->by_global[mid];
    if (gm < g)
      lo = mid + 1;
    else
      hi = mid - 1;
  }
  return -1;
}

int32_t demfem_partition_send_list(const demfem_partition *p, int k, const int32_t **local)
{
  *local = p->send_idx + p->send_ptr[k];
  return p->send_ptr[k + 1] - p->send_ptr[k];
}

int32_t demfem_partition_recv_list(const demfem_partition *p, int k, const int32_t **local)
{
  *local = p->recv_idx + p->recv_ptr[k];
  return p->recv_ptr[k + 1] - p->recv_ptr[k];
}

demfem_code demfem_partition_local_mesh(const demfem_partition *p, const demfem_mesh *mesh,
                                        demfem_mesh **local, demfem_error *err)
{
  if (!p || !mesh || !local) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL argument");
  *local = NULL;
  const demfem_elem_type type = demfem_mesh_elem_type(mesh);
  const int dim = demfem_mesh_dim(mesh), npe = demfem_elem_num_nodes(type);
  const double *X = demfem_mesh_coords(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  double *Xl = malloc(((size_t) p->n_local * dim + 1) * sizeof *Xl);
  int32_t *cl = malloc(((size_t) p->n_elems * npe + 1) * sizeof *cl);
  demfem_code code = DEMFEM_OK;
  if (!Xl || !cl) {
    code = demfem_error_set(err, DEMFEM_ERR_ALLOC, "partition: out of memory (local mesh)");
  } else {
    for (int32_t l = 0; l < p->n_local; l++)
      for (int d = 0; d < dim; d++) Xl[(size_t) l * dim + d] = X[(size_t) p->local_nodes[l] * dim + d];
    for (int32_t k = 0; k < p->n_elems; k++)
      for (int a = 0; a < npe; a++)
        cl[(size_t) k * npe + a] = demfem_partition_local_index(p, conn[(size_t) p->elems[k] * npe + a]);
    code = demfem_mesh_create(type, p->n_local, Xl, p->n_elems, cl, local, err);
  }
  free(Xl);
  free(cl);
  return code;
}
