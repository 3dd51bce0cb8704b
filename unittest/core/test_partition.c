/* The mesh partition of a distributed continuum (demfem_partition.h), every rank played in
 * one process.
 *
 * Meshes: Q4 and T3 boxes (2d), an H8 box (3d).  Owners: slabs along x, a 2 x 2 grid,
 * and a scattered assignment (node id hashed to a rank: many partners per rank, nodes of
 * one element on up to npe ranks), on 1 to 5 ranks.  Checked on every rank:
 *   1. the local numbering: owned nodes first, then halo, each in increasing global id;
 *      local_index inverts it and is -1 for nodes not held;
 *   2. holding: exactly the elements with an owned node (elem_index finds them, and is -1
 *      for the others); every node of a held element is local; over all ranks every
 *      element is counted exactly once;
 *   3. the exchange: what rank a sends to b is, in the same order, what b receives from a;
 *      every halo node is received exactly once, from its owner; after one emulated
 *      exchange from garbage, every halo value equals its owner's;
 *   4. owner computes: the internal force K u of the piece's mesh (demfem_fe), packed and
 *      unpacked as a rank receives it, at the owned nodes equals the global mesh's, for a
 *      random u (to 1e-13 of the largest force);
 *   5. the sets: each node set of the piece is the whole set's local nodes, each element
 *      set its held elements, each face set its faces with an owned node in the set's
 *      order; a traction on every face set loads the owned nodes as on the whole mesh;
 *      the piece's coordinates are the whole mesh's.
 * And errors: an owner out of range (the node named), a rank out of range, a piece that is
 * not one. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"
#include "demfem_partition.h"
#include "demfem_test.h"

static const demfem_material MAT = {.lambda = 2.0, .mu = 1.0, .kappa = 0.5, .alpha = 0.1,
                                    .beta = 0.3, .gamma = 0.05, .rho = 2.0, .j = 0.1};

enum { SLABS, GRID, SCATTERED };

/* the split's pieces as the ranks receive them: each rank's partition, and its mesh through
 * demfem_mesh_pack / unpack */
typedef struct pieces {
  int nranks, coords_ok;
  const double *X;
  int dim;
  demfem_partition **part;
  demfem_mesh **mesh;
} pieces;

static demfem_code keep(const demfem_mesh_piece *pc, void *ctx, demfem_error *err)
{
  pieces *c = ctx;
  for (int32_t l = 0; l < pc->n_nodes; l++)
    for (int d = 0; d < c->dim; d++)
      c->coords_ok &= pc->coords[(size_t) l * c->dim + d] == c->X[(size_t) pc->node_ids[l] * c->dim + d];
  demfem_code rc = demfem_partition_create(c->nranks, pc, &c->part[pc->rank], err);
  if (rc || !pc->mesh) return rc;
  const size_t n = demfem_mesh_packed_size(pc->mesh);
  void *buf = malloc(n);
  rc = buf ? demfem_mesh_pack(pc->mesh, buf, n, err) : DEMFEM_ERR_ALLOC;
  if (!rc) rc = demfem_mesh_unpack(buf, n, &c->mesh[pc->rank], err);
  free(buf);
  return rc;
}

static int owner_of(int how, int nranks, const double *X, int dim, const double *lo,
                    const double *hi, int32_t n)
{
  double t[3];
  for (int d = 0; d < dim; d++) t[d] = (X[d] - lo[d]) / (hi[d] - lo[d]);
  if (how == SLABS) {
    int r = (int) (t[0] * nranks);
    return r < nranks ? r : nranks - 1;
  }
  if (how == GRID) { /* 2 x (nranks / 2) ranks in x and y (nranks even) */
    int ny = nranks / 2, ix = t[0] < 0.5 ? 0 : 1, iy = (int) (t[1] * ny);
    return ix * ny + (iy < ny ? iy : ny - 1);
  }
  return (int) ((uint32_t) n * 2654435761u % (uint32_t) nranks);
}

/* 5. the sets of rank r's piece mesh lm (model lfe) against the whole mesh's (model fe) */
static int check_sets(const demfem_mesh *mesh, const demfem_fe *fe, const demfem_partition *p,
                      const demfem_mesh *lm, const demfem_fe *lfe, const int *owner, int r,
                      double fmax, double *worst_load)
{
  const int npf = demfem_elem_face_num_nodes(demfem_mesh_elem_type(mesh));
  const int32_t nl = demfem_partition_num_local(p), no = demfem_partition_num_owned(p);
  const int32_t nh = demfem_partition_num_elems(p), *el = demfem_partition_elems(p);
  const int32_t *g = demfem_partition_local_nodes(p);
  int ok = 1;
  for (int kind = 0; kind < 3; kind++) {
    const demfem_set_kind k = (demfem_set_kind) kind;
    ok &= demfem_mesh_num_sets(lm, k) == demfem_mesh_num_sets(mesh, k);
    for (int s = 0; s < demfem_mesh_num_sets(mesh, k); s++) {
      const char *name = demfem_mesh_set_name(mesh, k, s);
      int32_t n, m;
      const int32_t *v, *w;
      ok &= strcmp(name, demfem_mesh_set_name(lm, k, s)) == 0;
      if (k == DEMFEM_SET_NODE) {
        demfem_mesh_node_set(mesh, name, &n, &v, NULL);
        demfem_mesh_node_set(lm, name, &m, &w, NULL);
        int32_t expect = 0; /* every local node of the set, once, in the local order */
        char *in = calloc((size_t) demfem_mesh_num_nodes(mesh), 1);
        for (int32_t i = 0; i < n; i++) in[v[i]] = 1;
        for (int32_t l = 0; l < nl; l++)
          if (in[g[l]]) ok &= expect < m && w[expect] == l, expect++;
        ok &= expect == m;
        free(in);
      } else if (k == DEMFEM_SET_ELEM) {
        demfem_mesh_elem_set(mesh, name, &n, &v, NULL);
        demfem_mesh_elem_set(lm, name, &m, &w, NULL);
        int32_t expect = 0;
        char *in = calloc((size_t) demfem_mesh_num_elems(mesh), 1);
        for (int32_t i = 0; i < n; i++) in[v[i]] = 1;
        for (int32_t e = 0; e < nh; e++)
          if (in[el[e]]) ok &= expect < m && w[expect] == e, expect++;
        ok &= expect == m;
        free(in);
      } else {
        demfem_mesh_face_set(mesh, name, &n, &v, NULL);
        demfem_mesh_face_set(lm, name, &m, &w, NULL);
        int32_t j = 0; /* the faces with an owned node, in order, oriented alike */
        for (int32_t f = 0; f < n; f++) {
          int own = 0;
          for (int a = 0; a < npf; a++) own |= owner[v[(size_t) f * npf + a]] == r;
          if (!own) continue;
          for (int a = 0; a < npf; a++) ok &= j < m && g[w[(size_t) j * npf + a]] == v[(size_t) f * npf + a];
          j++;
        }
        ok &= j == m;
        /* a traction on it, at the owned nodes */
        const int nd = demfem_fe_ndof_per_node(fe);
        const double t[3] = {0.3, -0.7, 0.2};
        double *F = calloc((size_t) demfem_mesh_num_nodes(mesh) * nd, sizeof *F);
        double *Fl = calloc((size_t) nl * nd, sizeof *Fl);
        ok &= demfem_fe_face_load(fe, name, t, NULL, 0.0, F, NULL) == DEMFEM_OK;
        ok &= demfem_fe_face_load(lfe, name, t, NULL, 0.0, Fl, NULL) == DEMFEM_OK;
        for (int32_t l = 0; l < no; l++)
          for (int c = 0; c < nd; c++) {
            const double d = fabs(Fl[(size_t) l * nd + c] - F[(size_t) g[l] * nd + c]);
            *worst_load = *worst_load > d ? *worst_load : d;
          }
        ok &= *worst_load <= 1e-13 * fmax;
        free(F);
        free(Fl);
      }
    }
  }
  return ok;
}

static void check_partition(demfem_elem_type type, int how, int nranks)
{
  const int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  int32_t n[3] = {7, 5, 3};
  const double lo[3] = {0, 0, 0}, hi[3] = {3.5, 2.0, 1.2};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  demfem_fe *fe = NULL;
  CHECK(demfem_mesh_create_box(type, n, lo, hi, NULL, &mesh, &err) == DEMFEM_OK);
  if (!mesh) return;
  /* sets beyond the box's own: the odd elements, in decreasing id; an interior face set
   * (the faces of "xlo" moved two node planes along x: faces between two elements) */
  const int32_t ne0 = demfem_mesh_num_elems(mesh);
  int32_t *odd = malloc(((size_t) ne0 / 2 + 1) * sizeof *odd), nodd = 0;
  for (int32_t e = ne0 - 1; e >= 0; e--)
    if (e % 2) odd[nodd++] = e;
  CHECK(demfem_mesh_add_elem_set(mesh, "odd", nodd, odd, &err) == DEMFEM_OK);
  free(odd);
  {
    int32_t nf;
    const int32_t *xlo;
    CHECK(demfem_mesh_face_set(mesh, "xlo", &nf, &xlo, &err) == DEMFEM_OK);
    const int npf = demfem_elem_face_num_nodes(type);
    int32_t *mid = malloc((size_t) nf * npf * sizeof *mid);
    for (int32_t k = 0; k < nf * npf; k++) mid[k] = xlo[k] + 2;
    CHECK(demfem_mesh_add_face_set(mesh, "mid", nf, mid, &err) == DEMFEM_OK);
    free(mid);
  }
  CHECK(demfem_fe_create(mesh, &MAT, &fe, &err) == DEMFEM_OK);
  if (!fe) return;
  const int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  const double *X = demfem_mesh_coords(mesh);
  const int nd = demfem_fe_ndof_per_node(fe);
  int *owner = malloc((size_t) nn * sizeof *owner);
  double *u = malloc((size_t) nn * nd * sizeof *u), *F = malloc((size_t) nn * nd * sizeof *F);
  int *counted = calloc((size_t) ne, sizeof *counted);
  demfem_partition **part = calloc((size_t) nranks, sizeof *part);
  demfem_mesh **piece_mesh = calloc((size_t) nranks, sizeof *piece_mesh);
  srand(12345);
  for (int32_t a = 0; a < nn; a++) owner[a] = owner_of(how, nranks, X + (size_t) a * dim, dim, lo, hi, a);
  pieces got = {nranks, 1, X, dim, part, piece_mesh};
  CHECK(demfem_partition_split(mesh, nranks, owner, keep, &got, &err) == DEMFEM_OK);
  CHECK(got.coords_ok);
  for (int64_t k = 0; k < (int64_t) nn * nd; k++) u[k] = rand() / (double) RAND_MAX - 0.5;
  CHECK(demfem_fe_internal_force(fe, u, F, NULL, &err) == DEMFEM_OK);
  double fmax = 0.0;
  for (int64_t k = 0; k < (int64_t) nn * nd; k++) fmax = fmax > fabs(F[k]) ? fmax : fabs(F[k]);

  for (int r = 0; r < nranks; r++) {
    demfem_partition *p = part[r];
    CHECK(p != NULL);
    if (!p) continue;
    const int32_t no = demfem_partition_num_owned(p), nl = demfem_partition_num_local(p);
    const int32_t *g = demfem_partition_local_nodes(p);
    /* 1. numbering */
    int ok = 1, nown = 0;
    for (int32_t a = 0; a < nn; a++) nown += owner[a] == r;
    CHECK(no == nown);
    for (int32_t l = 0; l < nl; l++) {
      ok &= (owner[g[l]] == r) == (l < no);
      if (l > 0 && l != no) ok &= g[l] > g[l - 1];
      ok &= demfem_partition_local_index(p, g[l]) == l;
    }
    CHECK(ok);
    /* 2. holding */
    const int32_t nh = demfem_partition_num_elems(p), *el = demfem_partition_elems(p);
    const unsigned char *cnt = demfem_partition_elem_counted(p);
    int32_t expect = 0, k = 0;
    ok = 1;
    for (int32_t e = 0; e < ne; e++) {
      int held = 0;
      for (int a = 0; a < npe; a++) held |= owner[conn[(size_t) e * npe + a]] == r;
      if (!held) {
        ok &= demfem_partition_elem_index(p, e) == -1;
        continue;
      }
      expect++;
      ok &= k < nh && el[k] == e && demfem_partition_elem_index(p, e) == k;
      if (k < nh) counted[e] += cnt[k];
      for (int a = 0; a < npe; a++) ok &= demfem_partition_local_index(p, conn[(size_t) e * npe + a]) >= 0;
      k++;
    }
    CHECK(ok);
    CHECK(nh == expect);
    int held_nodes = 0;
    for (int32_t a = 0; a < nn; a++) held_nodes += demfem_partition_local_index(p, a) >= 0;
    CHECK(held_nodes == nl);
  }
  int once = 1;
  for (int32_t e = 0; e < ne; e++) once &= counted[e] == 1;
  CHECK(once);

  /* 3. the exchange, both sides */
  double **val = calloc((size_t) nranks, sizeof *val);
  for (int r = 0; r < nranks; r++) {
    if (!part[r]) continue;
    const int32_t nl = demfem_partition_num_local(part[r]), no = demfem_partition_num_owned(part[r]);
    const int32_t *g = demfem_partition_local_nodes(part[r]);
    val[r] = malloc((size_t) nl * nd * sizeof **val);
    for (int32_t l = 0; l < nl; l++)
      for (int c = 0; c < nd; c++) val[r][(size_t) l * nd + c] = l < no ? u[(size_t) g[l] * nd + c] : NAN;
  }
  int symmetric = 1, received_once = 1;
  for (int b = 0; b < nranks; b++) {
    if (!part[b]) continue;
    const demfem_partition *pb = part[b];
    const int32_t nl = demfem_partition_num_local(pb), no = demfem_partition_num_owned(pb);
    int *times = calloc((size_t) nl, sizeof *times);
    for (int k = 0; k < demfem_partition_num_neighbors(pb); k++) {
      const int a = demfem_partition_neighbor(pb, k);
      const int32_t *ri, *si = NULL;
      const int32_t m = demfem_partition_recv_list(pb, k, &ri);
      /* a's list for b */
      int32_t ms = 0;
      if (part[a])
        for (int j = 0; j < demfem_partition_num_neighbors(part[a]); j++)
          if (demfem_partition_neighbor(part[a], j) == b) ms = demfem_partition_send_list(part[a], j, &si);
      symmetric &= ms == m;
      for (int32_t i = 0; i < m && i < ms; i++) {
        const int32_t ga = demfem_partition_local_nodes(part[a])[si[i]];
        const int32_t gb = demfem_partition_local_nodes(pb)[ri[i]];
        symmetric &= ga == gb && owner[ga] == a && ri[i] >= no;
        times[ri[i]]++;
        for (int c = 0; c < nd; c++) val[b][(size_t) ri[i] * nd + c] = val[a][(size_t) si[i] * nd + c];
      }
    }
    for (int32_t l = no; l < nl; l++) received_once &= times[l] == 1;
    free(times);
  }
  CHECK(symmetric);
  CHECK(received_once);

  /* 4. owner computes */
  double worst = 0.0, worst_load = 0.0;
  int exchanged = 1, sets_ok = 1;
  for (int r = 0; r < nranks; r++) {
    if (!part[r]) continue;
    demfem_mesh *lm = piece_mesh[r];
    demfem_fe *lfe = NULL;
    CHECK(lm && demfem_fe_create(lm, &MAT, &lfe, &err) == DEMFEM_OK);
    const int32_t nl = demfem_partition_num_local(part[r]), no = demfem_partition_num_owned(part[r]);
    const int32_t *g = demfem_partition_local_nodes(part[r]);
    for (int64_t k = 0; k < (int64_t) nl * nd; k++)
      exchanged &= val[r][k] == u[(size_t) g[k / nd] * nd + k % nd];
    double *Fl = malloc((size_t) nl * nd * sizeof *Fl);
    if (lfe && demfem_fe_internal_force(lfe, val[r], Fl, NULL, &err) == DEMFEM_OK)
      for (int32_t l = 0; l < no; l++)
        for (int c = 0; c < nd; c++) {
          const double d = fabs(Fl[(size_t) l * nd + c] - F[(size_t) g[l] * nd + c]);
          worst = worst > d ? worst : d;
        }
    else
      CHECK(0);
    free(Fl);
    sets_ok &= check_sets(mesh, fe, part[r], lm, lfe, owner, r, fmax, &worst_load);
    demfem_fe_destroy(lfe);
    demfem_mesh_destroy(lm);
  }
  CHECK(sets_ok);
  CHECK(exchanged);
  CHECK(worst <= 1e-13 * fmax);
  printf("%s, owners %s, %d ranks: largest owned-node force difference %.2g of %.3g, face "
         "load %.2g\n", demfem_elem_name(type),
         how == SLABS ? "slabs" : how == GRID ? "grid" : "scattered", nranks, worst, fmax,
         worst_load);

  for (int r = 0; r < nranks; r++) {
    demfem_partition_destroy(part[r]);
    free(val[r]);
  }
  free(val);
  free(part);
  free(piece_mesh);
  free(counted);
  free(owner);
  free(u);
  free(F);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

static demfem_code first_piece(const demfem_mesh_piece *pc, void *ctx, demfem_error *err)
{
  (void) err;
  if (pc->rank == 1) *(demfem_mesh_piece *) ctx = *pc; /* (its arrays die with the call) */
  return DEMFEM_OK;
}

/* a piece that is rank 1's with its ids and owners changed: must be refused */
static demfem_code bad_piece(const demfem_mesh_piece *pc, void *ctx, demfem_error *err)
{
  (void) ctx;
  if (pc->rank != 1) return DEMFEM_OK;
  demfem_partition *p = NULL;
  demfem_mesh_piece q = *pc;
  q.rank = 2;
  CHECK(demfem_partition_create(2, &q, &p, err) == DEMFEM_ERR_ARG && p == NULL);
  CHECK(strstr(err->message, "rank 2 of 2") != NULL);
  q.rank = 0; /* the owned nodes are not rank 0's */
  CHECK(demfem_partition_create(2, &q, &p, err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err->message, "not a piece of rank 0") != NULL);
  int32_t ids[16];
  for (int32_t l = 0; l < pc->n_nodes && l < 16; l++) ids[l] = pc->node_ids[l];
  ids[1] = ids[0]; /* not increasing */
  q = *pc;
  q.node_ids = ids;
  CHECK(demfem_partition_create(2, &q, &p, err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err->message, "not a piece of rank 1 (local node 1)") != NULL);
  CHECK(demfem_partition_create(2, pc, &p, err) == DEMFEM_OK);
  demfem_partition_destroy(p);
  return DEMFEM_OK;
}

static void bad_input(void)
{
  int32_t n[2] = {2, 2};
  const double lo[2] = {0, 0}, hi[2] = {1, 1};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  CHECK(demfem_mesh_create_box(DEMFEM_Q4, n, lo, hi, NULL, &mesh, &err) == DEMFEM_OK);
  int owner[9] = {0, 0, 0, 1, 1, 1, 0, 2, 0};
  demfem_mesh_piece piece = {-1, 0, 0, 0, NULL, NULL, NULL, NULL, NULL};
  CHECK(demfem_partition_split(mesh, 2, owner, first_piece, &piece, &err) == DEMFEM_ERR_ARG);
  CHECK(piece.rank == -1 && strstr(err.message, "node 7 has owner 2") != NULL);
  owner[7] = 1;
  CHECK(demfem_partition_split(mesh, 2, owner, bad_piece, NULL, &err) == DEMFEM_OK);
  demfem_mesh_destroy(mesh);
}

int main(void)
{
  const demfem_elem_type types[3] = {DEMFEM_Q4, DEMFEM_T3, DEMFEM_H8};
  for (int t = 0; t < 3; t++)
    for (int P = 1; P <= 5; P++) {
      check_partition(types[t], SLABS, P);
      check_partition(types[t], SCATTERED, P);
      if (P % 2 == 0) check_partition(types[t], GRID, P);
    }
  bad_input();
  return demfem_test_summary("test_partition");
}
