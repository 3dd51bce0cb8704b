/* libdemfem: finite-element meshes (see demfem_mesh.h for the contract). */
#include "demfem_mesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct named_set {
  char *name;
  int32_t n;
  int32_t *ids;   /* nodes/elems: [n]; faces: [n][nodes_per_face] */
  int32_t *elems; /* faces only: adjacent element of each face [n] */
} named_set;

typedef struct set_list {
  int count, cap;
  named_set *sets;
} set_list;

struct demfem_mesh {
  demfem_elem_type type;
  int dim, npe, npf;
  int32_t num_nodes, num_elems;
  double *coords;
  int32_t *conn;
  set_list node_sets, elem_sets, face_sets;
  /* node -> elements (CSR), built lazily for face orientation */
  int32_t *n2e_ptr, *n2e;
};

int demfem_elem_dim(demfem_elem_type type)
{
  switch (type) {
    case DEMFEM_T3:
    case DEMFEM_Q4: return 2;
    case DEMFEM_T4:
    case DEMFEM_H8: return 3;
  }
  return 0;
}

int demfem_elem_num_nodes(demfem_elem_type type)
{
  switch (type) {
    case DEMFEM_T3: return 3;
    case DEMFEM_Q4: return 4;
    case DEMFEM_T4: return 4;
    case DEMFEM_H8: return 8;
  }
  return 0;
}

int demfem_elem_face_num_nodes(demfem_elem_type type)
{
  switch (type) {
    case DEMFEM_T3:
    case DEMFEM_Q4: return 2;
    case DEMFEM_T4: return 3;
    case DEMFEM_H8: return 4;
  }
  return 0;
}

const char *demfem_elem_name(demfem_elem_type type)
{
  switch (type) {
    case DEMFEM_T3: return "T3";
    case DEMFEM_Q4: return "Q4";
    case DEMFEM_T4: return "T4";
    case DEMFEM_H8: return "H8";
  }
  return "?";
}

static int valid_type(demfem_elem_type type) { return demfem_elem_dim(type) != 0; }

/* Local faces, numbered so that each is ordered outward (right-hand rule in 3d;
 * in 2d the element lies to the left of edge a->b). */
static const int faces_t3[3][2] = {{0, 1}, {1, 2}, {2, 0}};
static const int faces_q4[4][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
static const int faces_t4[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
static const int faces_h8[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                   {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

static int num_local_faces(demfem_elem_type t)
{
  switch (t) {
    case DEMFEM_T3: return 3;
    case DEMFEM_Q4: return 4;
    case DEMFEM_T4: return 4;
    case DEMFEM_H8: return 6;
  }
  return 0;
}

static const int *local_face(demfem_elem_type t, int f)
{
  switch (t) {
    case DEMFEM_T3: return faces_t3[f];
    case DEMFEM_Q4: return faces_q4[f];
    case DEMFEM_T4: return faces_t4[f];
    case DEMFEM_H8: return faces_h8[f];
  }
  return NULL;
}

/* Corner natural coordinates of Q4/H8 (Gmsh/VTK order). */
static const double q4_xi[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
static const double h8_xi[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                   {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};

/* Jacobian determinant at local corner c (T3/T4: constant, c ignored). */
static double corner_detj(demfem_elem_type type, const double *x, int c)
{
  /* x: element node coords [npe][dim] */
  double J[3][3] = {{0}};
  switch (type) {
    case DEMFEM_T3:
      for (int i = 0; i < 2; ++i) {
        J[0][i] = x[2 + i] - x[i];
        J[1][i] = x[4 + i] - x[i];
      }
      return J[0][0] * J[1][1] - J[0][1] * J[1][0];
    case DEMFEM_T4:
      for (int i = 0; i < 3; ++i)
        for (int r = 0; r < 3; ++r) J[r][i] = x[3 * (r + 1) + i] - x[i];
      break;
    case DEMFEM_Q4: {
      const double *xi = q4_xi[c];
      for (int a = 0; a < 4; ++a) {
        double dN0 = 0.25 * q4_xi[a][0] * (1 + q4_xi[a][1] * xi[1]);
        double dN1 = 0.25 * q4_xi[a][1] * (1 + q4_xi[a][0] * xi[0]);
        for (int i = 0; i < 2; ++i) {
          J[0][i] += dN0 * x[2 * a + i];
          J[1][i] += dN1 * x[2 * a + i];
        }
      }
      return J[0][0] * J[1][1] - J[0][1] * J[1][0];
    }
    case DEMFEM_H8: {
      const double *xi = h8_xi[c];
      for (int a = 0; a < 8; ++a) {
        const double *s = h8_xi[a];
        double d[3] = {0.125 * s[0] * (1 + s[1] * xi[1]) * (1 + s[2] * xi[2]),
                       0.125 * s[1] * (1 + s[0] * xi[0]) * (1 + s[2] * xi[2]),
                       0.125 * s[2] * (1 + s[0] * xi[0]) * (1 + s[1] * xi[1])};
        for (int r = 0; r < 3; ++r)
          for (int i = 0; i < 3; ++i) J[r][i] += d[r] * x[3 * a + i];
      }
      break;
    }
  }
  return J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
         J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
         J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
}

static demfem_code check_element(const demfem_mesh *m, int32_t e, demfem_error *err)
{
  const int32_t *c = m->conn + (size_t)e * m->npe;
  double x[8 * 3];
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int a = 0; a < m->npe; ++a) {
    if (c[a] < 0 || c[a] >= m->num_nodes)
      return demfem_error_set(err, DEMFEM_ERR_MESH,
                              "element %d: node index %d out of range [0, %d)", (int)e, (int)c[a],
                              (int)m->num_nodes);
    for (int b = 0; b < a; ++b)
      if (c[b] == c[a])
        return demfem_error_set(err, DEMFEM_ERR_MESH,
                                "element %d: degenerate, node %d repeated (local %d and %d)",
                                (int)e, (int)c[a], b, a);
    for (int i = 0; i < m->dim; ++i) {
      double v = m->coords[(size_t)c[a] * m->dim + i];
      if (!isfinite(v))
        return demfem_error_set(err, DEMFEM_ERR_MESH, "element %d: node %d has a non-finite coordinate",
                                (int)e, (int)c[a]);
      x[a * m->dim + i] = v;
      if (v < lo[i]) lo[i] = v;
      if (v > hi[i]) hi[i] = v;
    }
  }
  double diag2 = 0;
  for (int i = 0; i < m->dim; ++i) diag2 += (hi[i] - lo[i]) * (hi[i] - lo[i]);
  double scale = pow(sqrt(diag2), m->dim);
  int ncorner = (m->type == DEMFEM_Q4 || m->type == DEMFEM_H8) ? m->npe : 1;
  for (int k = 0; k < ncorner; ++k) {
    double dj = corner_detj(m->type, x, k);
    /* relative threshold: a sliver with |J| below 1e-12 of its box is degenerate */
    if (!(dj > 1e-12 * scale)) {
      return demfem_error_set(err, DEMFEM_ERR_MESH,
                              "element %d (%s): %s, Jacobian determinant %.6g at corner %d "
                              "(nodes must be ordered counter-clockwise / right-handed)",
                              (int)e, demfem_elem_name(m->type),
                              dj < -1e-12 * scale ? "inverted" : "degenerate", dj, k);
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_mesh_create(demfem_elem_type type, int32_t num_nodes, const double *coords,
                               int32_t num_elems, const int32_t *conn, demfem_mesh **mesh,
                               demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create: mesh is NULL");
  *mesh = NULL;
  if (!valid_type(type))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create: invalid element type %d",
                            (int)type);
  if (num_nodes <= 0 || num_elems <= 0 || !coords || !conn)
    return demfem_error_set(err, DEMFEM_ERR_ARG,
                            "demfem_mesh_create: need num_nodes > 0, num_elems > 0 and arrays "
                            "(got %d nodes, %d elements)",
                            (int)num_nodes, (int)num_elems);
  demfem_mesh *m = calloc(1, sizeof *m);
  if (!m) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_create: out of memory");
  m->type = type;
  m->dim = demfem_elem_dim(type);
  m->npe = demfem_elem_num_nodes(type);
  m->npf = demfem_elem_face_num_nodes(type);
  m->num_nodes = num_nodes;
  m->num_elems = num_elems;
  m->coords = malloc((size_t)num_nodes * m->dim * sizeof *m->coords);
  m->conn = malloc((size_t)num_elems * m->npe * sizeof *m->conn);
  if (!m->coords || !m->conn) {
    demfem_mesh_destroy(m);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_create: out of memory");
  }
  memcpy(m->coords, coords, (size_t)num_nodes * m->dim * sizeof *m->coords);
  memcpy(m->conn, conn, (size_t)num_elems * m->npe * sizeof *m->conn);
  for (int32_t e = 0; e < num_elems; ++e) {
    demfem_code rc = check_element(m, e, err);
    if (rc) {
      demfem_mesh_destroy(m);
      return rc;
    }
  }
  *mesh = m;
  return DEMFEM_OK;
}

static void free_sets(set_list *l)
{
  for (int i = 0; i < l->count; ++i) {
    free(l->sets[i].name);
    free(l->sets[i].ids);
    free(l->sets[i].elems);
  }
  free(l->sets);
  l->sets = NULL;
  l->count = l->cap = 0;
}

void demfem_mesh_destroy(demfem_mesh *mesh)
{
  if (!mesh) return;
  free(mesh->coords);
  free(mesh->conn);
  free_sets(&mesh->node_sets);
  free_sets(&mesh->elem_sets);
  free_sets(&mesh->face_sets);
  free(mesh->n2e_ptr);
  free(mesh->n2e);
  free(mesh);
}

int demfem_mesh_dim(const demfem_mesh *mesh) { return mesh->dim; }
demfem_elem_type demfem_mesh_elem_type(const demfem_mesh *mesh) { return mesh->type; }
int32_t demfem_mesh_num_nodes(const demfem_mesh *mesh) { return mesh->num_nodes; }
int32_t demfem_mesh_num_elems(const demfem_mesh *mesh) { return mesh->num_elems; }
const double *demfem_mesh_coords(const demfem_mesh *mesh) { return mesh->coords; }
const int32_t *demfem_mesh_connectivity(const demfem_mesh *mesh) { return mesh->conn; }

/* ---------------------------------------------------------------- sets */

static named_set *find_set(const set_list *l, const char *name)
{
  for (int i = 0; i < l->count; ++i)
    if (strcmp(l->sets[i].name, name) == 0) return &l->sets[i];
  return NULL;
}

static demfem_code not_found(const set_list *l, const char *kind, const char *name,
                             demfem_error *err)
{
  char list[400];
  size_t len = 0;
  list[0] = '\0';
  for (int i = 0; i < l->count && len + 4 < sizeof list; ++i) {
    int w = snprintf(list + len, sizeof list - len, "%s\"%s\"", i ? ", " : "", l->sets[i].name);
    if (w < 0) break;
    len += (size_t)w;
    if (len >= sizeof list) len = sizeof list - 1;
  }
  return demfem_error_set(err, DEMFEM_ERR_NOT_FOUND, "unknown %s set \"%s\"; existing: %s", kind,
                          name, l->count ? list : "(none)");
}

static demfem_code add_set(set_list *l, const char *kind, const char *name, int32_t n,
                           const int32_t *ids, int width, named_set **out, demfem_error *err)
{
  if (!name || !name[0])
    return demfem_error_set(err, DEMFEM_ERR_ARG, "%s set: empty name", kind);
  if (n < 0 || (n > 0 && !ids))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "%s set \"%s\": invalid size %d", kind, name,
                            (int)n);
  if (find_set(l, name))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "%s set \"%s\" already exists", kind, name);
  if (l->count == l->cap) {
    int cap = l->cap ? 2 * l->cap : 8;
    named_set *s = realloc(l->sets, (size_t)cap * sizeof *s);
    if (!s) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
    l->sets = s;
    l->cap = cap;
  }
  named_set *s = &l->sets[l->count];
  memset(s, 0, sizeof *s);
  size_t len = strlen(name);
  s->name = malloc(len + 1);
  s->ids = malloc(((size_t)n * width + 1) * sizeof *s->ids);
  if (!s->name || !s->ids) {
    free(s->name);
    free(s->ids);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  memcpy(s->name, name, len + 1);
  if (n) memcpy(s->ids, ids, (size_t)n * width * sizeof *s->ids);
  s->n = n;
  *out = s;
  return DEMFEM_OK;
}

static void drop_last(set_list *l)
{
  named_set *s = &l->sets[--l->count];
  free(s->name);
  free(s->ids);
  free(s->elems);
}

demfem_code demfem_mesh_add_node_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *nodes, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  for (int32_t i = 0; i < n && nodes; ++i)
    if (nodes[i] < 0 || nodes[i] >= mesh->num_nodes)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "node set \"%s\": entry %d: node %d out of range",
                              name ? name : "", (int)i, (int)nodes[i]);
  named_set *s;
  demfem_code rc = add_set(&mesh->node_sets, "node", name, n, nodes, 1, &s, err);
  if (rc) return rc;
  mesh->node_sets.count++;
  return DEMFEM_OK;
}

demfem_code demfem_mesh_add_elem_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *elems, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  for (int32_t i = 0; i < n && elems; ++i)
    if (elems[i] < 0 || elems[i] >= mesh->num_elems)
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "element set \"%s\": entry %d: element %d out of range",
                              name ? name : "", (int)i, (int)elems[i]);
  named_set *s;
  demfem_code rc = add_set(&mesh->elem_sets, "element", name, n, elems, 1, &s, err);
  if (rc) return rc;
  mesh->elem_sets.count++;
  return DEMFEM_OK;
}

static demfem_code build_n2e(demfem_mesh *m, demfem_error *err)
{
  if (m->n2e_ptr) return DEMFEM_OK;
  m->n2e_ptr = calloc((size_t)m->num_nodes + 1, sizeof *m->n2e_ptr);
  m->n2e = malloc((size_t)m->num_elems * m->npe * sizeof *m->n2e);
  if (!m->n2e_ptr || !m->n2e) {
    free(m->n2e_ptr);
    free(m->n2e);
    m->n2e_ptr = m->n2e = NULL;
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  size_t tot = (size_t)m->num_elems * m->npe;
  for (size_t k = 0; k < tot; ++k) m->n2e_ptr[m->conn[k] + 1]++;
  for (int32_t i = 0; i < m->num_nodes; ++i) m->n2e_ptr[i + 1] += m->n2e_ptr[i];
  int32_t *fill = malloc((size_t)m->num_nodes * sizeof *fill);
  if (!fill) {
    free(m->n2e_ptr);
    free(m->n2e);
    m->n2e_ptr = m->n2e = NULL;
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  memcpy(fill, m->n2e_ptr, (size_t)m->num_nodes * sizeof *fill);
  for (int32_t e = 0; e < m->num_elems; ++e)
    for (int a = 0; a < m->npe; ++a) m->n2e[fill[m->conn[(size_t)e * m->npe + a]]++] = e;
  free(fill);
  return DEMFEM_OK;
}

/* Find an element whose local face has exactly the given node set; rewrite
 * face[] in that local face's (outward) order.  Returns element or -1. */
static int32_t orient_face(const demfem_mesh *m, int32_t *face)
{
  int32_t n0 = face[0];
  for (int32_t k = m->n2e_ptr[n0]; k < m->n2e_ptr[n0 + 1]; ++k) {
    int32_t e = m->n2e[k];
    const int32_t *c = m->conn + (size_t)e * m->npe;
    for (int f = 0; f < num_local_faces(m->type); ++f) {
      const int *lf = local_face(m->type, f);
      int match = 1;
      for (int i = 0; i < m->npf && match; ++i) {
        int found = 0;
        for (int j = 0; j < m->npf; ++j)
          if (c[lf[j]] == face[i]) found = 1;
        match = found;
      }
      if (match) {
        for (int j = 0; j < m->npf; ++j) face[j] = c[lf[j]];
        return e;
      }
    }
  }
  return -1;
}

demfem_code demfem_mesh_add_face_set(demfem_mesh *mesh, const char *name, int32_t n,
                                     const int32_t *faces, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  int npf = mesh->npf;
  for (int32_t i = 0; i < (int32_t)n * npf && faces; ++i)
    if (faces[i] < 0 || faces[i] >= mesh->num_nodes)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "face set \"%s\": face %d: node %d out of range",
                              name ? name : "", (int)(i / npf), (int)faces[i]);
  demfem_code rc = build_n2e(mesh, err);
  if (rc) return rc;
  named_set *s;
  rc = add_set(&mesh->face_sets, "face", name, n, faces, npf, &s, err);
  if (rc) return rc;
  mesh->face_sets.count++;
  s->elems = malloc(((size_t)n + 1) * sizeof *s->elems);
  if (!s->elems) {
    drop_last(&mesh->face_sets);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  for (int32_t i = 0; i < n; ++i) {
    int32_t e = orient_face(mesh, s->ids + (size_t)i * npf);
    if (e < 0) {
      drop_last(&mesh->face_sets);
      return demfem_error_set(err, DEMFEM_ERR_MESH,
                              "face set \"%s\": face %d (nodes starting %d) is not a face of any "
                              "element",
                              name, (int)i, (int)faces[(size_t)i * npf]);
    }
    s->elems[i] = e;
  }
  return DEMFEM_OK;
}

static demfem_code get_set(const set_list *l, const char *kind, const char *name, int32_t *n,
                           const int32_t **ids, demfem_error *err)
{
  if (!name || !n || !ids) return demfem_error_set(err, DEMFEM_ERR_ARG, "%s set lookup: NULL argument", kind);
  named_set *s = find_set(l, name);
  if (!s) return not_found(l, kind, name, err);
  *n = s->n;
  *ids = s->ids;
  return DEMFEM_OK;
}

demfem_code demfem_mesh_node_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **nodes, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  return get_set(&mesh->node_sets, "node", name, n, nodes, err);
}

demfem_code demfem_mesh_elem_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **elems, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  return get_set(&mesh->elem_sets, "element", name, n, elems, err);
}

demfem_code demfem_mesh_face_set(const demfem_mesh *mesh, const char *name, int32_t *n,
                                 const int32_t **faces, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  return get_set(&mesh->face_sets, "face", name, n, faces, err);
}

demfem_code demfem_mesh_face_set_elems(const demfem_mesh *mesh, const char *name, int32_t *n,
                                       const int32_t **elems, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "mesh is NULL");
  if (!name || !n || !elems) return demfem_error_set(err, DEMFEM_ERR_ARG, "face set lookup: NULL argument");
  named_set *s = find_set(&mesh->face_sets, name);
  if (!s) return not_found(&mesh->face_sets, "face", name, err);
  *n = s->n;
  *elems = s->elems;
  return DEMFEM_OK;
}

static const set_list *sets_of(const demfem_mesh *mesh, demfem_set_kind kind)
{
  return kind == DEMFEM_SET_NODE ? &mesh->node_sets
         : kind == DEMFEM_SET_ELEM ? &mesh->elem_sets
                                   : &mesh->face_sets;
}

int demfem_mesh_num_sets(const demfem_mesh *mesh, demfem_set_kind kind)
{
  return sets_of(mesh, kind)->count;
}

const char *demfem_mesh_set_name(const demfem_mesh *mesh, demfem_set_kind kind, int i)
{
  const set_list *l = sets_of(mesh, kind);
  return (i >= 0 && i < l->count) ? l->sets[i].name : NULL;
}

/* ---------------------------------------------------------------- pack */

/* Layout (native byte order, no padding; every field copied with memcpy, so
 * the buffer needs no alignment):
 *   int32 magic, type, num_nodes, num_elems, number of node, elem, face sets
 *   double coords[num_nodes][dim]; int32 conn[num_elems][npe]
 *   per set, node sets first, then element sets, then face sets:
 *     int32 name length L, int32 n; char name[L] (no NUL);
 *     int32 ids[n][width] (width npf for faces, else 1); faces: int32 elems[n] */
#define PACK_MAGIC 0x48534d44 /* "DMSH" read little-endian */
#define PACK_HEAD 7

static const demfem_set_kind SET_KINDS[3] = {DEMFEM_SET_NODE, DEMFEM_SET_ELEM, DEMFEM_SET_FACE};

static int set_width(const demfem_mesh *mesh, demfem_set_kind kind)
{
  return kind == DEMFEM_SET_FACE ? mesh->npf : 1;
}

static size_t packed_set_size(const demfem_mesh *mesh, demfem_set_kind kind, const named_set *s)
{
  size_t ids = (size_t)s->n * set_width(mesh, kind) + (kind == DEMFEM_SET_FACE ? (size_t)s->n : 0);
  return 2 * sizeof(int32_t) + strlen(s->name) + ids * sizeof(int32_t);
}

size_t demfem_mesh_packed_size(const demfem_mesh *mesh)
{
  size_t size = PACK_HEAD * sizeof(int32_t) + (size_t)mesh->num_nodes * mesh->dim * sizeof(double) +
                (size_t)mesh->num_elems * mesh->npe * sizeof(int32_t);
  for (int k = 0; k < 3; ++k) {
    const set_list *l = sets_of(mesh, SET_KINDS[k]);
    for (int i = 0; i < l->count; ++i) size += packed_set_size(mesh, SET_KINDS[k], &l->sets[i]);
  }
  return size;
}

static unsigned char *put(unsigned char *p, const void *src, size_t n)
{
  if (n) memcpy(p, src, n);
  return p + n;
}

demfem_code demfem_mesh_pack(const demfem_mesh *mesh, void *buf, size_t size, demfem_error *err)
{
  if (!mesh || !buf) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_pack: NULL argument");
  size_t need = demfem_mesh_packed_size(mesh);
  if (size < need)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_pack: buffer of %zu bytes, need %zu",
                            size, need);
  const int32_t head[PACK_HEAD] = {PACK_MAGIC, (int32_t)mesh->type, mesh->num_nodes,
                                   mesh->num_elems, mesh->node_sets.count, mesh->elem_sets.count,
                                   mesh->face_sets.count};
  unsigned char *p = put(buf, head, sizeof head);
  p = put(p, mesh->coords, (size_t)mesh->num_nodes * mesh->dim * sizeof *mesh->coords);
  p = put(p, mesh->conn, (size_t)mesh->num_elems * mesh->npe * sizeof *mesh->conn);
  for (int k = 0; k < 3; ++k) {
    const set_list *l = sets_of(mesh, SET_KINDS[k]);
    for (int i = 0; i < l->count; ++i) {
      const named_set *s = &l->sets[i];
      const int32_t sh[2] = {(int32_t)strlen(s->name), s->n};
      p = put(p, sh, sizeof sh);
      p = put(p, s->name, (size_t)sh[0]);
      p = put(p, s->ids, (size_t)s->n * set_width(mesh, SET_KINDS[k]) * sizeof *s->ids);
      if (SET_KINDS[k] == DEMFEM_SET_FACE) p = put(p, s->elems, (size_t)s->n * sizeof *s->elems);
    }
  }
  return DEMFEM_OK;
}

typedef struct reader {
  const unsigned char *p;
  size_t left;
} reader;

/* copy n bytes to dst; 0 if fewer are left */
static int take(reader *r, void *dst, size_t n)
{
  if (n > r->left) return 0;
  if (n) memcpy(dst, r->p, n);
  r->p += n;
  r->left -= n;
  return 1;
}

static demfem_code truncated(demfem_error *err)
{
  return demfem_error_set(err, DEMFEM_ERR_PARSE, "demfem_mesh_unpack: truncated buffer");
}

/* 1 if every ids[i] is in [0, bound) */
static int in_range(const int32_t *ids, size_t n, int32_t bound)
{
  for (size_t i = 0; i < n; ++i)
    if (ids[i] < 0 || ids[i] >= bound) return 0;
  return 1;
}

/* read the next set of `kind` from r into m */
static demfem_code unpack_set(demfem_mesh *m, demfem_set_kind kind, reader *r, demfem_error *err)
{
  const char *what = kind == DEMFEM_SET_NODE ? "node" : kind == DEMFEM_SET_ELEM ? "element" : "face";
  int32_t sh[2];
  if (!take(r, sh, sizeof sh)) return truncated(err);
  if (sh[0] <= 0 || sh[1] < 0)
    return demfem_error_set(err, DEMFEM_ERR_PARSE,
                            "demfem_mesh_unpack: %s set of name length %d and size %d",
                            what, (int)sh[0], (int)sh[1]);
  const int face = kind == DEMFEM_SET_FACE;
  const size_t nids = (size_t)sh[1] * set_width(m, kind), nel = face ? (size_t)sh[1] : 0;
  if (r->left < (size_t)sh[0] + (nids + nel) * sizeof(int32_t)) return truncated(err);
  char *name = malloc((size_t)sh[0] + 1);
  int32_t *ids = malloc((nids + nel + 1) * sizeof *ids);
  demfem_code rc = DEMFEM_OK;
  if (!name || !ids) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_unpack: out of memory");
    goto done;
  }
  take(r, name, (size_t)sh[0]);
  name[sh[0]] = '\0';
  take(r, ids, (nids + nel) * sizeof *ids);
  if (memchr(name, '\0', (size_t)sh[0])) {
    rc = demfem_error_set(err, DEMFEM_ERR_PARSE, "demfem_mesh_unpack: %s set name holds a NUL",
                          what);
    goto done;
  }
  const int32_t bound = kind == DEMFEM_SET_ELEM ? m->num_elems : m->num_nodes;
  if (!in_range(ids, nids, bound) || !in_range(ids + nids, nel, m->num_elems)) {
    rc = demfem_error_set(err, DEMFEM_ERR_PARSE, "demfem_mesh_unpack: %s set \"%s\": id out of range",
                          what, name);
    goto done;
  }
  set_list *l = (set_list *)sets_of(m, kind); /* (m is ours to change) */
  named_set *s;
  rc = add_set(l, what, name, sh[1], ids, set_width(m, kind), &s, err);
  if (rc) goto done;
  l->count++;
  if (face) {
    /* the stored orientation and adjacent elements as packed, not searched again */
    s->elems = malloc((nel + 1) * sizeof *s->elems);
    if (!s->elems) {
      drop_last(l);
      rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_unpack: out of memory");
      goto done;
    }
    memcpy(s->elems, ids + nids, nel * sizeof *s->elems);
  }
done:
  free(name);
  free(ids);
  return rc;
}

demfem_code demfem_mesh_unpack(const void *buf, size_t size, demfem_mesh **mesh, demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_unpack: mesh is NULL");
  *mesh = NULL;
  if (!buf) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_unpack: buffer is NULL");
  reader r = {buf, size};
  int32_t head[PACK_HEAD];
  if (!take(&r, head, sizeof head)) return truncated(err);
  if (head[0] != PACK_MAGIC)
    return demfem_error_set(err, DEMFEM_ERR_PARSE,
                            "demfem_mesh_unpack: not a packed mesh (or of the other byte order)");
  if (head[1] < DEMFEM_T3 || head[1] > DEMFEM_H8 || head[2] <= 0 || head[3] <= 0 || head[4] < 0 ||
      head[5] < 0 || head[6] < 0)
    return demfem_error_set(err, DEMFEM_ERR_PARSE,
                            "demfem_mesh_unpack: bad header (type %d, %d nodes, %d elements, "
                            "%d, %d, %d sets)",
                            (int)head[1], (int)head[2], (int)head[3], (int)head[4], (int)head[5],
                            (int)head[6]);
  const demfem_elem_type type = (demfem_elem_type)head[1];
  const size_t nc = (size_t)head[2] * demfem_elem_dim(type);
  const size_t ne = (size_t)head[3] * demfem_elem_num_nodes(type);
  if (r.left < nc * sizeof(double) + ne * sizeof(int32_t)) return truncated(err);
  double *coords = malloc(nc * sizeof *coords);
  int32_t *conn = malloc(ne * sizeof *conn);
  demfem_mesh *m = NULL;
  demfem_code rc;
  if (!coords || !conn)
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_unpack: out of memory");
  else {
    take(&r, coords, nc * sizeof *coords);
    take(&r, conn, ne * sizeof *conn);
    rc = demfem_mesh_create(type, head[2], coords, head[3], conn, &m, err);
  }
  free(coords);
  free(conn);
  for (int k = 0; k < 3 && !rc; ++k)
    for (int32_t i = 0; i < head[4 + k] && !rc; ++i) rc = unpack_set(m, SET_KINDS[k], &r, err);
  if (!rc && r.left)
    rc = demfem_error_set(err, DEMFEM_ERR_PARSE, "demfem_mesh_unpack: %zu bytes after the mesh",
                          r.left);
  if (rc) {
    demfem_mesh_destroy(m);
    return rc;
  }
  *mesh = m;
  return DEMFEM_OK;
}

/* ---------------------------------------------------------------- box */

/* Node positions x[0..n] along one axis (see demfem_grade in the header).
 * The nodes up to `half` are partial sums from lo, the others from hi, so
 * that x[0] = lo, x[n] = hi exactly and BOTH is symmetric to rounding. */
static void axis_coords(int n, double lo, double hi, demfem_grade g, double *x)
{
  if (g.ratio == 1.0) {
    for (int i = 0; i <= n; ++i) x[i] = lo + (hi - lo) * i / n;
    x[n] = hi;
    return;
  }
  int both = g.side == DEMFEM_GRADE_BOTH, m = both ? (n - 1) / 2 : n - 1;
  double s = pow(g.ratio, 1.0 / m), total = 0;
  for (int i = 0; i < n; ++i) { /* x[i] = h_i for now */
    int k = g.side == DEMFEM_GRADE_LO ? i : g.side == DEMFEM_GRADE_HI ? n - 1 - i
            : (i < n - 1 - i ? i : n - 1 - i);
    x[i] = pow(s, k);
    total += x[i];
  }
  int half = g.side == DEMFEM_GRADE_LO ? n : g.side == DEMFEM_GRADE_HI ? 0 : n / 2;
  double L = (hi - lo) / total, run = 0;
  for (int i = n - 1; i >= half; --i) { /* x[i] = h_i + ... + h_(n-1) */
    run += x[i];
    x[i] = run;
  }
  run = 0;
  for (int i = 0; i < half; ++i) {
    double h = x[i];
    x[i] = lo + L * run;
    run += h;
  }
  for (int i = half; i < n; ++i) x[i] = hi - L * x[i];
  x[n] = hi;
}

demfem_code demfem_mesh_create_box(demfem_elem_type type, const int32_t *n, const double *lo,
                                   const double *hi, const double *grading, demfem_mesh **mesh,
                                   demfem_error *err)
{
  if (!grading || !n || !valid_type(type))
    return demfem_mesh_create_box_graded(type, n, lo, hi, NULL, mesh, err);
  demfem_grade g[3];
  for (int d = 0; d < demfem_elem_dim(type); ++d) {
    if (!(grading[d] > 0)) {
      if (mesh) *mesh = NULL;
      return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: grading[%d] = %g <= 0",
                              d, grading[d]);
    }
    g[d] = n[d] == 1             ? (demfem_grade){1.0, DEMFEM_GRADE_LO}
           : grading[d] >= 1.0 ? (demfem_grade){grading[d], DEMFEM_GRADE_LO}
                               : (demfem_grade){1.0 / grading[d], DEMFEM_GRADE_HI};
  }
  return demfem_mesh_create_box_graded(type, n, lo, hi, g, mesh, err);
}

demfem_code demfem_mesh_create_box_graded(demfem_elem_type type, const int32_t *n,
                                          const double *lo, const double *hi,
                                          const demfem_grade *grade, demfem_mesh **mesh,
                                          demfem_error *err)
{
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: mesh is NULL");
  *mesh = NULL;
  if (!valid_type(type) || !n || !lo || !hi)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: invalid arguments");
  int dim = demfem_elem_dim(type);
  int32_t nn[3] = {n[0], n[1], dim == 3 ? n[2] : 1};
  for (int d = 0; d < dim; ++d) {
    if (nn[d] < 1)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: n[%d] = %d < 1", d,
                              (int)nn[d]);
    if (!(hi[d] > lo[d]))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: hi[%d] <= lo[%d]", d,
                              d);
    if (grade && (!(grade[d].ratio >= 1.0) || grade[d].ratio == HUGE_VAL))
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "demfem_mesh_create_box: grade ratio[%d] = %g, not a finite number >= 1", d,
                              grade[d].ratio);
    if (grade && (grade[d].side < DEMFEM_GRADE_LO || grade[d].side > DEMFEM_GRADE_BOTH))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: grade side[%d] = %d unknown",
                              d, (int)grade[d].side);
    if (grade && grade[d].ratio != 1.0 && nn[d] < (grade[d].side == DEMFEM_GRADE_BOTH ? 3 : 2))
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "demfem_mesh_create_box: grade ratio %g along axis %d needs at least %d elements, not %d",
                              grade[d].ratio, d, grade[d].side == DEMFEM_GRADE_BOTH ? 3 : 2, (int)nn[d]);
  }
  int64_t nnode = (int64_t)(nn[0] + 1) * (nn[1] + 1) * (dim == 3 ? nn[2] + 1 : 1);
  int64_t ncell = (int64_t)nn[0] * nn[1] * nn[2];
  int per = type == DEMFEM_T3 ? 2 : type == DEMFEM_T4 ? 6 : 1;
  int npe = demfem_elem_num_nodes(type);
  if (nnode > INT32_MAX || ncell * per > INT32_MAX)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_create_box: too many elements");
  double *ax[3] = {NULL, NULL, NULL};
  double *coords = malloc((size_t)nnode * dim * sizeof *coords);
  int32_t *conn = malloc((size_t)ncell * per * npe * sizeof *conn);
  for (int d = 0; d < dim; ++d) ax[d] = malloc((size_t)(nn[d] + 1) * sizeof(double));
  demfem_code rc = DEMFEM_OK;
  if (!coords || !conn || !ax[0] || !ax[1] || (dim == 3 && !ax[2])) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_create_box: out of memory");
    goto done;
  }
  for (int d = 0; d < dim; ++d)
    axis_coords(nn[d], lo[d], hi[d], grade ? grade[d] : (demfem_grade){1.0, DEMFEM_GRADE_LO}, ax[d]);
  const int32_t sx = 1, sy = nn[0] + 1, sz = (nn[0] + 1) * (nn[1] + 1);
  for (int32_t k = 0; k < (dim == 3 ? nn[2] + 1 : 1); ++k)
    for (int32_t j = 0; j <= nn[1]; ++j)
      for (int32_t i = 0; i <= nn[0]; ++i) {
        size_t id = (size_t)i * sx + (size_t)j * sy + (size_t)k * sz;
        coords[id * dim + 0] = ax[0][i];
        coords[id * dim + 1] = ax[1][j];
        if (dim == 3) coords[id * dim + 2] = ax[2][k];
      }
  size_t ne = 0;
  for (int32_t k = 0; k < nn[2]; ++k)
    for (int32_t j = 0; j < nn[1]; ++j)
      for (int32_t i = 0; i < nn[0]; ++i) {
        int32_t b = i * sx + j * sy + k * sz;
        int32_t q[8] = {b, b + sx, b + sx + sy, b + sy, b + sz, b + sx + sz, b + sx + sy + sz, b + sy + sz};
        int32_t *c = conn + ne * npe;
        switch (type) {
          case DEMFEM_Q4:
          case DEMFEM_H8:
            for (int a = 0; a < npe; ++a) c[a] = q[a];
            ne++;
            break;
          case DEMFEM_T3: {
            const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
            for (int t = 0; t < 2; ++t)
              for (int a = 0; a < 3; ++a) c[3 * t + a] = q[tri[t][a]];
            ne += 2;
            break;
          }
          case DEMFEM_T4: {
            /* Kuhn split along the 0-6 diagonal: conforming across cells */
            const int tet[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                   {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
            for (int t = 0; t < 6; ++t) {
              int32_t *ct = c + 4 * t;
              for (int a = 0; a < 4; ++a) ct[a] = q[tet[t][a]];
              /* make right-handed */
              double xt[12];
              for (int a = 0; a < 4; ++a)
                for (int d = 0; d < 3; ++d) xt[3 * a + d] = coords[(size_t)ct[a] * 3 + d];
              if (corner_detj(DEMFEM_T4, xt, 0) < 0) {
                int32_t tmp = ct[1];
                ct[1] = ct[2];
                ct[2] = tmp;
              }
            }
            ne += 6;
            break;
          }
        }
      }
  rc = demfem_mesh_create(type, (int32_t)nnode, coords, (int32_t)ne, conn, mesh, err);
  if (rc) goto done;
  {
    demfem_mesh *m = *mesh;
    static const char *names[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};
    int32_t *ids = malloc((size_t)nnode * sizeof *ids);
    int32_t *fids = malloc(((size_t)ne * num_local_faces(type) * m->npf + 1) * sizeof *fids);
    int32_t *all = malloc((size_t)ne * sizeof *all);
    unsigned char *on = malloc((size_t)nnode);
    if (!ids || !fids || !all || !on) {
      rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_mesh_create_box: out of memory");
    }
    for (int side = 0; side < 2 * dim && !rc; ++side) {
      int d = side / 2;
      int32_t want = (side % 2) ? nn[d] : 0;
      int32_t cnt = 0;
      for (int32_t id = 0; id < (int32_t)nnode; ++id) {
        int32_t idx = d == 0 ? id % sy : d == 1 ? (id / sy) % (nn[1] + 1) : id / sz;
        on[id] = (idx == want);
        if (on[id]) ids[cnt++] = id;
      }
      rc = demfem_mesh_add_node_set(m, names[side], cnt, ids, err);
      if (rc) break;
      /* boundary faces: local faces whose nodes all lie on this side */
      int32_t nf = 0;
      for (size_t e = 0; e < ne; ++e) {
        const int32_t *c = m->conn + e * npe;
        for (int f = 0; f < num_local_faces(type); ++f) {
          const int *lf = local_face(type, f);
          int all_on = 1;
          for (int a = 0; a < m->npf; ++a) all_on &= on[c[lf[a]]];
          if (all_on) {
            for (int a = 0; a < m->npf; ++a) fids[(size_t)nf * m->npf + a] = c[lf[a]];
            nf++;
          }
        }
      }
      rc = demfem_mesh_add_face_set(m, names[side], nf, fids, err);
    }
    if (!rc) {
      for (size_t e = 0; e < ne; ++e) all[e] = (int32_t)e;
      rc = demfem_mesh_add_elem_set(m, "all", (int32_t)ne, all, err);
    }
    free(ids);
    free(fids);
    free(all);
    free(on);
    if (rc) {
      demfem_mesh_destroy(m);
      *mesh = NULL;
    }
  }
done:
  free(coords);
  free(conn);
  for (int d = 0; d < 3; ++d) free(ax[d]);
  return rc;
}

/* ---------------------------------------------------------------- subsets */

demfem_code demfem_mesh_add_subset(demfem_mesh *mesh, const char *name, const char *parent,
                                   const double *lo, const double *hi, int32_t *num_nodes,
                                   int32_t *num_faces, demfem_error *err)
{
  if (!mesh || !name || !parent || !lo || !hi)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_add_subset: NULL argument");
  named_set *ns = find_set(&mesh->node_sets, parent), *fs = find_set(&mesh->face_sets, parent);
  if (!ns && !fs)
    return demfem_error_set(err, DEMFEM_ERR_NOT_FOUND, "subset \"%s\": no node or face set \"%s\"", name,
                            parent);
  int dim = mesh->dim;
  /* tolerance: 1e-10 of the bounding-box diagonal */
  double bmin[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, bmax[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, diag = 0;
  for (int32_t a = 0; a < mesh->num_nodes; ++a)
    for (int d = 0; d < dim; ++d) {
      double x = mesh->coords[(size_t)a * dim + d];
      bmin[d] = x < bmin[d] ? x : bmin[d];
      bmax[d] = x > bmax[d] ? x : bmax[d];
    }
  for (int d = 0; d < dim; ++d) diag += (bmax[d] - bmin[d]) * (bmax[d] - bmin[d]);
  double tol = 1e-10 * sqrt(diag);
  unsigned char *in = malloc((size_t)mesh->num_nodes + 1);
  int32_t *ids = malloc(((size_t)(ns ? ns->n : 0) + (size_t)(fs ? fs->n : 0) * mesh->npf + 1) * sizeof *ids);
  if (!in || !ids) {
    free(in);
    free(ids);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  }
  for (int32_t a = 0; a < mesh->num_nodes; ++a) {
    in[a] = 1;
    for (int d = 0; d < dim; ++d) {
      double x = mesh->coords[(size_t)a * dim + d];
      if (x < lo[d] - tol || x > hi[d] + tol) in[a] = 0;
    }
  }
  int32_t nn = 0, nf = 0;
  demfem_code rc = DEMFEM_OK;
  for (int32_t i = 0; ns && i < ns->n; ++i)
    if (in[ns->ids[i]]) ids[nn++] = ns->ids[i];
  if (nn) rc = demfem_mesh_add_node_set(mesh, name, nn, ids, err);
  for (int32_t i = 0; fs && !rc && i < fs->n; ++i) {
    int all = 1;
    for (int a = 0; a < mesh->npf; ++a) all &= in[fs->ids[(size_t)i * mesh->npf + a]];
    if (all) memcpy(ids + (size_t)nf++ * mesh->npf, fs->ids + (size_t)i * mesh->npf, mesh->npf * sizeof *ids);
  }
  if (!rc && nf) rc = demfem_mesh_add_face_set(mesh, name, nf, ids, err);
  if (!rc && !nn && !nf)
    rc = demfem_error_set(err, DEMFEM_ERR_ARG, "subset \"%s\" of \"%s\": no node or face in the box", name,
                          parent);
  free(in);
  free(ids);
  if (!rc && num_nodes) *num_nodes = nn;
  if (!rc && num_faces) *num_faces = nf;
  return rc;
}

demfem_code demfem_mesh_face_set_measure(const demfem_mesh *mesh, const char *name, double *measure,
                                         demfem_error *err)
{
  if (!mesh || !measure) return demfem_error_set(err, DEMFEM_ERR_ARG, "face_set_measure: NULL argument");
  named_set *s = find_set(&mesh->face_sets, name ? name : "");
  if (!s) return not_found(&mesh->face_sets, "face", name ? name : "", err);
  double total = 0;
  for (int32_t i = 0; i < s->n; ++i) {
    const double *p[4];
    for (int a = 0; a < mesh->npf; ++a) p[a] = mesh->coords + (size_t)s->ids[(size_t)i * mesh->npf + a] * mesh->dim;
    if (mesh->dim == 2) {
      total += hypot(p[1][0] - p[0][0], p[1][1] - p[0][1]);
      continue;
    }
    for (int t = 0; t + 2 < mesh->npf; ++t) {
      double u[3], v[3];
      for (int d = 0; d < 3; ++d) u[d] = p[t + 1][d] - p[0][d], v[d] = p[t + 2][d] - p[0][d];
      double c0 = u[1] * v[2] - u[2] * v[1], c1 = u[2] * v[0] - u[0] * v[2], c2 = u[0] * v[1] - u[1] * v[0];
      total += 0.5 * sqrt(c0 * c0 + c1 * c1 + c2 * c2);
    }
  }
  *measure = total;
  return DEMFEM_OK;
}

/* ---------------------------------------------------------------- boundary */

typedef struct face_key {
  int32_t v[4]; /* sorted node ids, unused entries -1 */
} face_key;

static int cmp_face_key(const void *a, const void *b)
{
  const face_key *p = a, *q = b;
  for (int i = 0; i < 4; ++i)
    if (p->v[i] != q->v[i]) return p->v[i] < q->v[i] ? -1 : 1;
  return 0;
}

demfem_code demfem_mesh_boundary_nodes(const demfem_mesh *mesh, unsigned char *on, demfem_error *err)
{
  if (!mesh || !on) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_mesh_boundary_nodes: NULL argument");
  int nlf = num_local_faces(mesh->type), npf = mesh->npf;
  size_t nk = (size_t)mesh->num_elems * nlf;
  face_key *k = malloc((nk + 1) * sizeof *k);
  if (!k) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "out of memory");
  for (int32_t e = 0; e < mesh->num_elems; ++e)
    for (int f = 0; f < nlf; ++f) {
      const int *lf = local_face(mesh->type, f);
      face_key *p = &k[(size_t)e * nlf + f];
      for (int i = 0; i < 4; ++i) p->v[i] = i < npf ? mesh->conn[(size_t)e * mesh->npe + lf[i]] : -1;
      for (int i = 1; i < npf; ++i) /* insertion sort of <= 4 ids */
        for (int j = i; j > 0 && p->v[j - 1] > p->v[j]; --j) {
          int32_t t = p->v[j];
          p->v[j] = p->v[j - 1];
          p->v[j - 1] = t;
        }
    }
  qsort(k, nk, sizeof *k, cmp_face_key);
  memset(on, 0, (size_t)mesh->num_nodes);
  for (size_t i = 0, j; i < nk; i = j) {
    for (j = i + 1; j < nk && !cmp_face_key(&k[i], &k[j]); ++j) {
    }
    if (j - i == 1)
      for (int a = 0; a < npf; ++a) on[k[i].v[a]] = 1;
  }
  free(k);
  return DEMFEM_OK;
}
