/* libdemfem: a mesh partitioned over ranks (demfem_partition.h). */
#include "demfem_partition.h"

#include <stdlib.h>

#include "demfem_element.h"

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

/* CSR lists by partner from keys rank * 2^31 + global id (sorted, unique) */
static void fill_lists(const demfem_partition *p, const int64_t *keys, size_t n, int32_t *ptr,
                       int32_t *idx)
{
  size_t j = 0;
  for (int k = 0; k < p->n_nbr; k++) {
    ptr[k] = (int32_t) j;
    while (j < n && (keys[j] >> 31) == p->nbr[k]) {
      idx[j] = demfem_partition_local_index(p, (int32_t) (keys[j] & 0x7fffffff));
      j++;
    }
  }
  ptr[p->n_nbr] = (int32_t) j;
}

static int64_t key(int rank, int32_t g) { return ((int64_t) rank << 31) | g; }

demfem_code demfem_partition_create(int nranks, const demfem_mesh_piece *pc,
                                    demfem_partition **part, demfem_error *err)
{
  if (!part) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL output");
  *part = NULL;
  if (!pc || (pc->n_nodes > 0 && (!pc->node_ids || !pc->node_owner)) ||
      (pc->n_elems > 0 && (!pc->elem_ids || !pc->mesh)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL argument");
  const int me = pc->rank;
  if (nranks < 1 || me < 0 || me >= nranks)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: rank %d of %d ranks", me, nranks);
  const int32_t nl = pc->n_nodes, no = pc->n_owned, ne = pc->n_elems;
  const int npe = pc->mesh ? demfem_elem_num_nodes(demfem_mesh_elem_type(pc->mesh)) : 0;
  const int32_t *conn = pc->mesh ? demfem_mesh_connectivity(pc->mesh) : NULL;
  if (no < 0 || no > nl || (pc->mesh && (demfem_mesh_num_nodes(pc->mesh) != nl ||
                                         demfem_mesh_num_elems(pc->mesh) != ne)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: the piece's sizes disagree");
  for (int32_t l = 0; l < nl; l++) {
    const int r = pc->node_owner[l];
    if (r < 0 || r >= nranks)
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "partition: node %d has owner %d, not a rank of 0..%d",
                              (int) pc->node_ids[l], r, nranks - 1);
    if ((r == me) != (l < no) || (l != 0 && l != no && pc->node_ids[l] <= pc->node_ids[l - 1]))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: not a piece of rank %d (local "
                              "node %d)", me, (int) l);
  }
  for (int32_t k = 0; k < ne; k++) {
    int held = 0;
    for (int a = 0; a < npe; a++) held |= conn[(size_t) k * npe + a] < no;
    if (!held || (k > 0 && pc->elem_ids[k] <= pc->elem_ids[k - 1]))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: not a piece of rank %d "
                              "(element %d)", me, (int) pc->elem_ids[k]);
  }

  demfem_partition *p = calloc(1, sizeof *p);
  int64_t *send = NULL, *recv = NULL;
  if (!p) goto nomem;
  p->nranks = nranks;
  p->me = me;
  p->n_owned = no;
  p->n_local = nl;
  p->n_elems = ne;
  p->local_nodes = malloc(((size_t) nl + 1) * sizeof *p->local_nodes);
  p->by_global = malloc(((size_t) nl + 1) * sizeof *p->by_global);
  p->elems = malloc(((size_t) ne + 1) * sizeof *p->elems);
  p->counted = malloc((size_t) ne + 1);
  if (!p->local_nodes || !p->by_global || !p->elems || !p->counted) goto nomem;
  for (int32_t l = 0; l < nl; l++) p->local_nodes[l] = pc->node_ids[l];
  for (int32_t i = 0, j = no, k = 0; k < nl; k++) /* merge the two increasing groups */
    p->by_global[k] = (j >= nl || (i < no && pc->node_ids[i] < pc->node_ids[j])) ? i++ : j++;
  for (int32_t k = 0; k < ne; k++) {
    p->elems[k] = pc->elem_ids[k];
    p->counted[k] = conn[(size_t) k * npe] < no;
  }

  /* send: owned nodes of held elements to the other holders of those elements */
  size_t ns = 0, nr = 0;
  send = malloc(((size_t) ne * npe * npe + 1) * sizeof *send);
  recv = malloc(((size_t) nl - no + 1) * sizeof *recv);
  if (!send || !recv) goto nomem;
  for (int32_t k = 0; k < ne; k++) {
    const int32_t *c = conn + (size_t) k * npe;
    for (int b = 0; b < npe; b++) {
      const int r = pc->node_owner[c[b]];
      if (r == me) continue;
      for (int a = 0; a < npe; a++)
        if (c[a] < no) send[ns++] = key(r, pc->node_ids[c[a]]);
    }
  }
  ns = sort_unique(send, ns);
  for (int32_t l = no; l < nl; l++) recv[nr++] = key(pc->node_owner[l], pc->node_ids[l]);
  nr = sort_unique(recv, nr);

  /* partners: the ranks of both lists, merged */
  p->nbr = malloc((ns + nr + 1) * sizeof *p->nbr);
  if (!p->nbr) goto nomem;
  for (size_t i = 0, j = 0; i < ns || j < nr;) {
    const int rs = i < ns ? (int) (send[i] >> 31) : nranks, rr = j < nr ? (int) (recv[j] >> 31) : nranks;
    const int r = rs < rr ? rs : rr;
    p->nbr[p->n_nbr++] = r;
    while (i < ns && (send[i] >> 31) == r) i++;
    while (j < nr && (recv[j] >> 31) == r) j++;
  }
  p->send_ptr = malloc(((size_t) p->n_nbr + 1) * sizeof *p->send_ptr);
  p->recv_ptr = malloc(((size_t) p->n_nbr + 1) * sizeof *p->recv_ptr);
  p->send_idx = malloc((ns + 1) * sizeof *p->send_idx);
  p->recv_idx = malloc((nr + 1) * sizeof *p->recv_idx);
  if (!p->send_ptr || !p->recv_ptr || !p->send_idx || !p->recv_idx) goto nomem;
  fill_lists(p, send, ns, p->send_ptr, p->send_idx);
  fill_lists(p, recv, nr, p->recv_ptr, p->recv_idx);

  free(send);
  free(recv);
  *part = p;
  return DEMFEM_OK;

nomem:
  free(send);
  free(recv);
  demfem_partition_destroy(p);
  return demfem_error_set(err, DEMFEM_ERR_ALLOC, "partition: out of memory (%d local nodes, %d "
                          "elements)", (int) nl, (int) ne);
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

int32_t demfem_partition_elem_index(const demfem_partition *p, int32_t e)
{
  int32_t lo = 0, hi = p->n_elems - 1;
  while (lo <= hi) {
    const int32_t mid = lo + (hi - lo) / 2;
    if (p->elems[mid] == e) return mid;
    if (p->elems[mid] < e)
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


/* ---- the split */

/* CSR: items per bucket (csr_add counts, csr_start, csr_add fills) */
typedef struct csr {
  int64_t *ptr; /* [n + 1] */
  int32_t *val;
} csr;

static int csr_alloc(csr *c, int64_t n)
{
  c->ptr = calloc((size_t) n + 2, sizeof *c->ptr);
  c->val = NULL;
  return c->ptr != NULL;
}
static int csr_start(csr *c, int64_t n) /* counts in ptr[b + 2] -> starts in ptr[b + 1] */
{
  for (int64_t b = 0; b < n; b++) c->ptr[b + 2] += c->ptr[b + 1];
  c->val = malloc(((size_t) c->ptr[n + 1] + 1) * sizeof *c->val);
  return c->val != NULL;
}
static void csr_add(csr *c, int64_t b, int32_t v, int fill)
{
  if (fill)
    c->val[c->ptr[b + 1]++] = v;
  else
    c->ptr[b + 2]++;
}
static void csr_free(csr *c)
{
  free(c->ptr);
  free(c->val);
}

/* node sets and element sets alike: sets of items (nodes, elements) that a piece restricts
 * to its own items */
typedef demfem_code (*get_set_fn)(const demfem_mesh *, const char *, int32_t *, const int32_t **,
                                  demfem_error *);
typedef demfem_code (*add_set_fn)(demfem_mesh *, const char *, int32_t, const int32_t *,
                                  demfem_error *);
static const struct {
  demfem_set_kind kind;
  get_set_fn get;
  add_set_fn add;
} ITEM_SETS[2] = {{DEMFEM_SET_NODE, demfem_mesh_node_set, demfem_mesh_add_node_set},
                  {DEMFEM_SET_ELEM, demfem_mesh_elem_set, demfem_mesh_add_elem_set}};

/* the distinct owners of the nodes nodes[n] into r[] (at most n); returns their count */
static int owners_of(const int32_t *nodes, int n, const int *owner, int *r)
{
  int m = 0;
  for (int a = 0; a < n; a++) {
    int seen = 0;
    for (int b = 0; b < m; b++) seen |= r[b] == owner[nodes[a]];
    if (!seen) r[m++] = owner[nodes[a]];
  }
  return m;
}

demfem_code demfem_partition_split(const demfem_mesh *mesh, int nranks, const int *owner,
                                   demfem_piece_fn emit, void *ctx, demfem_error *err)
{
  if (!mesh || !owner || !emit) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: NULL argument");
  if (nranks < 1) return demfem_error_set(err, DEMFEM_ERR_ARG, "partition: %d ranks", nranks);
  const demfem_elem_type type = demfem_mesh_elem_type(mesh);
  const int dim = demfem_mesh_dim(mesh), npe = demfem_elem_num_nodes(type);
  const int npf = demfem_elem_face_num_nodes(type);
  const int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  const double *X = demfem_mesh_coords(mesh);
  for (int32_t n = 0; n < nn; n++)
    if (owner[n] < 0 || owner[n] >= nranks)
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "partition: node %d has owner %d, not a rank of 0..%d", (int) n,
                              owner[n], nranks - 1);
  const int nsets[3] = {demfem_mesh_num_sets(mesh, DEMFEM_SET_NODE),
                        demfem_mesh_num_sets(mesh, DEMFEM_SET_ELEM),
                        demfem_mesh_num_sets(mesh, DEMFEM_SET_FACE)};
  int r[DEMFEM_MAX_NPE];
  demfem_code code = DEMFEM_OK;
  /* buckets: each rank's owned nodes and held elements; the sets of each node (item[0]) and
   * element (item[1]); each (face set, rank)'s faces, in the set's order */
  csr own = {0}, held = {0}, item[2] = {{0}, {0}}, fset = {0};
  int32_t *loc = malloc(((size_t) nn + 1) * sizeof *loc); /* global -> local, -1 */
  int32_t *ids = malloc(((size_t) nn + 1) * sizeof *ids);
  int *lown = malloc(((size_t) nn + 1) * sizeof *lown);
  double *lx = malloc(((size_t) nn * dim + 1) * sizeof *lx);
  int32_t *eids = malloc(((size_t) ne + 1) * sizeof *eids);
  int32_t *lconn = malloc(((size_t) ne * npe + 1) * sizeof *lconn);
  size_t nlist = (size_t) (nn > ne ? nn : ne); /* the longest set of a piece */
  for (int s = 0; s < nsets[2]; s++) {
    int32_t n;
    const int32_t *v;
    demfem_mesh_face_set(mesh, demfem_mesh_set_name(mesh, DEMFEM_SET_FACE, s), &n, &v, NULL);
    if ((size_t) n * npf > nlist) nlist = (size_t) n * npf;
  }
  int32_t *list = malloc((nlist + 1) * sizeof *list);
  const int64_t nfb = (int64_t) nsets[2] * nranks;
  if (!loc || !ids || !lown || !lx || !eids || !lconn || !list || !csr_alloc(&own, nranks) ||
      !csr_alloc(&held, nranks) || !csr_alloc(&item[0], nn) || !csr_alloc(&item[1], ne) ||
      !csr_alloc(&fset, nfb))
    goto nomem;
  for (int32_t n = 0; n < nn; n++) loc[n] = -1;
  for (int fill = 0; fill < 2; fill++) { /* count, then fill */
    if (fill && (!csr_start(&own, nranks) || !csr_start(&held, nranks) ||
                 !csr_start(&item[0], nn) || !csr_start(&item[1], ne) || !csr_start(&fset, nfb)))
      goto nomem;
    for (int32_t n = 0; n < nn; n++) csr_add(&own, owner[n], n, fill);
    for (int32_t e = 0; e < ne; e++) {
      const int m = owners_of(conn + (size_t) e * npe, npe, owner, r);
      for (int k = 0; k < m; k++) csr_add(&held, r[k], e, fill);
    }
    for (int t = 0; t < 2; t++)
      for (int s = 0; s < nsets[t]; s++) {
        int32_t n;
        const int32_t *v;
        ITEM_SETS[t].get(mesh, demfem_mesh_set_name(mesh, ITEM_SETS[t].kind, s), &n, &v, NULL);
        for (int32_t i = 0; i < n; i++) csr_add(&item[t], v[i], s, fill);
      }
    for (int s = 0; s < nsets[2]; s++) {
      int32_t n;
      const int32_t *v;
      demfem_mesh_face_set(mesh, demfem_mesh_set_name(mesh, DEMFEM_SET_FACE, s), &n, &v, NULL);
      for (int32_t f = 0; f < n; f++) {
        const int m = owners_of(v + (size_t) f * npf, npf, owner, r);
        for (int k = 0; k < m; k++) csr_add(&fset, (int64_t) s * nranks + r[k], f, fill);
      }
    }
  }
  /* (filling moved every start to the next bucket's: ptr[b] .. ptr[b + 1] is bucket b) */

  for (int p = 0; p < nranks && code == DEMFEM_OK; p++) {
    /* local nodes: owned (increasing, as bucketed), then the halo (sorted) */
    int32_t nl = 0;
    for (int64_t k = own.ptr[p]; k < own.ptr[p + 1]; k++) loc[ids[nl] = own.val[k]] = nl, nl++;
    const int32_t no = nl;
    for (int64_t k = held.ptr[p]; k < held.ptr[p + 1]; k++)
      for (int a = 0; a < npe; a++) {
        const int32_t g = conn[(size_t) held.val[k] * npe + a];
        if (loc[g] < 0) loc[g] = 0, ids[nl++] = g; /* (numbered below) */
      }
    int64_t *halo = malloc(((size_t) (nl - no) + 1) * sizeof *halo);
    if (!halo) goto nomem;
    for (int32_t l = no; l < nl; l++) halo[l - no] = ids[l];
    sort_unique(halo, (size_t) (nl - no));
    for (int32_t l = no; l < nl; l++) loc[ids[l] = (int32_t) halo[l - no]] = l;
    free(halo);
    for (int32_t l = 0; l < nl; l++) {
      lown[l] = owner[ids[l]];
      for (int d = 0; d < dim; d++) lx[(size_t) l * dim + d] = X[(size_t) ids[l] * dim + d];
    }
    const int32_t nh = (int32_t) (held.ptr[p + 1] - held.ptr[p]);
    for (int32_t k = 0; k < nh; k++) {
      eids[k] = held.val[held.ptr[p] + k];
      for (int a = 0; a < npe; a++) lconn[(size_t) k * npe + a] = loc[conn[(size_t) eids[k] * npe + a]];
    }
    demfem_mesh *pm = NULL;
    if (nh > 0) code = demfem_mesh_create(type, nl, lx, nh, lconn, &pm, err);
    /* the sets, in the whole mesh's order: node and element sets on the piece's own items
     * (its local nodes, its held elements: global ids gid[t]), in the local order */
    const int32_t nitems[2] = {nl, nh}, *gid[2] = {ids, eids};
    for (int t = 0; t < 2; t++)
      for (int s = 0; s < nsets[t] && pm && code == DEMFEM_OK; s++) {
        int32_t m = 0;
        for (int32_t l = 0; l < nitems[t]; l++)
          for (int64_t k = item[t].ptr[gid[t][l]]; k < item[t].ptr[gid[t][l] + 1]; k++)
            if (item[t].val[k] == s) list[m++] = l;
        code = ITEM_SETS[t].add(pm, demfem_mesh_set_name(mesh, ITEM_SETS[t].kind, s), m, list, err);
      }
    for (int s = 0; s < nsets[2] && pm && code == DEMFEM_OK; s++) {
      const char *name = demfem_mesh_set_name(mesh, DEMFEM_SET_FACE, s);
      int32_t n, m = 0;
      const int32_t *v;
      demfem_mesh_face_set(mesh, name, &n, &v, NULL);
      const int64_t b = (int64_t) s * nranks + p;
      for (int64_t k = fset.ptr[b]; k < fset.ptr[b + 1]; k++, m++)
        for (int a = 0; a < npf; a++) list[(size_t) m * npf + a] = loc[v[(size_t) fset.val[k] * npf + a]];
      code = demfem_mesh_add_face_set(pm, name, m, list, err);
    }
    if (code == DEMFEM_OK) {
      const demfem_mesh_piece piece = {p, nl, no, nh, ids, lown, lx, eids, pm};
      code = emit(&piece, ctx, err);
    }
    demfem_mesh_destroy(pm);
    for (int32_t l = 0; l < nl; l++) loc[ids[l]] = -1;
  }
  goto done;

nomem:
  code = demfem_error_set(err, DEMFEM_ERR_ALLOC, "partition: out of memory (split of %d nodes, %d "
                          "elements)", (int) nn, (int) ne);
done:
  free(loc);
  free(ids);
  free(lown);
  free(lx);
  free(eids);
  free(lconn);
  free(list);
  csr_free(&own);
  csr_free(&held);
  csr_free(&item[0]);
  csr_free(&item[1]);
  csr_free(&fset);
  return code;
}
